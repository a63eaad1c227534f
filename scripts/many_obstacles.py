#!/usr/bin/env python3
"""A valid world with many obstacles, for timing `navfield check` (BENCHMARKS.md).

    python3 scripts/many_obstacles.py 10000 > many.toml

Obstacles sit on a jittered square grid of spacing 2, each an ellipse of largest semi-axis
at most 0.9 at a random angle (half by semi_axes, half by A and r), so neighbours come close
but never overlap; the workspace holds the grid with room to spare; the target is at a cell
corner, between four obstacles.
"""
import math
import random
import sys

n = int(sys.argv[1]) if len(sys.argv) > 1 else 10000
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
rng = random.Random(seed)
side = math.ceil(math.sqrt(n))
radius = side * 2.0
out = [f'name = "many-{n}"', "[workspace]", "center = [0.0, 0.0]", f"radius = {radius!r}",
       "[potential]", f"target = [{1.0 - side!r}, {1.0 - side!r}]", ""]
for i in range(n):
    cx = (i % side - side / 2) * 2.0 + rng.uniform(-0.05, 0.05)
    cy = (i // side - side / 2) * 2.0 + rng.uniform(-0.05, 0.05)
    a = rng.uniform(0.3, 0.9)
    b = a * rng.uniform(0.1, 1.0)
    theta = rng.uniform(-90.0, 90.0)
    out.append("[[obstacles]]")
    out.append(f"center = [{cx!r}, {cy!r}]")
    if i % 2 == 0:
        out += [f"semi_axes = [{a!r}, {b!r}]", f"rotation_deg = {theta!r}"]
    else:
        c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
        # A = R^T diag(1, a^2/b^2) R with rows of R the axis directions, r = a.
        mu = (a / b) ** 2
        a11, a12, a22 = c * c + mu * s * s, c * s * (1 - mu), s * s + mu * c * c
        out += [f"A = [[{a11!r}, {a12!r}], [{a12!r}, {a22!r}]]", f"r = {a!r}"]
    out.append("")
print("\n".join(out))
