#!/usr/bin/env python3
"""The paper's discrete flow in numba (parallel over agents), for a side-by-side speed
comparison with `navfield bench` on the same basin job: the same world, the same grid of
starts (pixel centres over the workspace's bounding square, row-major), the same field in
factored form, the same outcome order, stall detection and power-of-two scaled product as
src/flow.rs.

    python3 -m venv /tmp/numba-venv && /tmp/numba-venv/bin/pip install numba
    /tmp/numba-venv/bin/python scripts/numba_flow.py worlds/eight.toml --res 256 --field corrected --k 15

It prints agent-steps per second after JIT warm-up (the best of --repeat timed runs). The
obstacle matrices are rebuilt here from semi-axes and rotation with numpy, so they may differ
from navfield's in the last bit; outcome counts and total steps are printed for comparison.
"""

import argparse
import math
import time
import tomllib

import numba
import numpy as np
from numba import njit, prange

CONVERGED, OBSTACLE, BOUNDARY, STEP_LIMIT, STALLED, INVALID = range(6)
NAMES = ["converged", "obstacle", "boundary", "step-limit", "stalled", "invalid-start"]
SCALE_EXP = 64
SCALE_UP = 2.0**64
SCALE_DOWN = 2.0**-64
STALL_WINDOW = 1000
STALL_RADIUS_ETAS = 4.0
STALL_WINDOWS = 5


def load_world(path):
    with open(path, "rb") as f:
        w = tomllib.load(f)
    c0 = np.array(w["workspace"]["center"], dtype=np.float64)
    dim = len(c0)
    if dim != 2:
        raise SystemExit("this script handles 2-D worlds")
    target = np.array(w["potential"]["target"], dtype=np.float64)
    q = np.array(w["potential"].get("Q", np.eye(2)), dtype=np.float64)
    centers, mats, r2 = [], [], []
    for o in w.get("obstacles", []):
        centers.append(o["center"])
        if "A" in o:
            mats.append(np.array(o["A"], dtype=np.float64))
            r2.append(o["r"] * o["r"])
        else:
            axes = np.array(o["semi_axes"], dtype=np.float64)
            r = axes.max()
            th = math.radians(o.get("rotation_deg", 0.0))
            s, c = math.sin(th), math.cos(th)
            rot = np.array([[c, s], [-s, c]])
            a = rot.T @ np.diag((r / axes) * (r / axes)) @ rot
            mats.append((a + a.T) * 0.5)
            r2.append(r * r)
    radius = float(w["workspace"]["radius"])
    return (c0, radius, target, q, np.array(centers, dtype=np.float64), np.array(mats), np.array(r2))


@njit(inline="always")
def beta_i(x, y, cx, cy, a, r2):
    dx, dy = x - cx, y - cy
    adx = 0.0 + a[0, 0] * dx + a[0, 1] * dy
    ady = 0.0 + a[1, 0] * dx + a[1, 1] * dy
    return 0.5 * ((0.0 + dx * adx + dy * ady) - r2)


@njit(parallel=True)
def run(starts, c0, radius0_sq, target, q, centers, mats, r2, nav, outer, k, eta, eps, tol, max_steps, stall):
    n = starts.shape[0]
    m = centers.shape[0]
    outcome = np.empty(n, np.int32)
    steps = np.empty(n, np.int64)
    for i in prange(n):
        x, y = starts[i, 0], starts[i, 1]
        free = radius0_sq - ((0.0 + (x - c0[0]) ** 2) + (y - c0[1]) ** 2) > 0.0
        for j in range(m):
            if not beta_i(x, y, centers[j, 0], centers[j, 1], mats[j], r2[j]) > 0.0:
                free = False
        if not free:
            outcome[i] = INVALID
            steps[i] = 0
            continue
        ax, ay, quiet = x, y, 0
        t = 0
        while True:
            # The outcome test, in DESIGN.md's order.
            vx, vy = x - target[0], y - target[1]
            if math.sqrt(0.0 + vx * vx + vy * vy) < tol:
                outcome[i] = CONVERGED
                break
            d0x, d0y = x - c0[0], y - c0[1]
            b0 = radius0_sq - (0.0 + d0x * d0x + d0y * d0y)
            if b0 <= 0.0:
                outcome[i] = BOUNDARY
                break
            hit = False
            for j in range(m):
                if beta_i(x, y, centers[j, 0], centers[j, 1], mats[j], r2[j]) <= 0.0:
                    hit = True
                    break
            if hit:
                outcome[i] = OBSTACLE
                break
            if t == max_steps:
                outcome[i] = STEP_LIMIT
                break
            if stall and t != 0 and t % STALL_WINDOW == 0:
                ddx, ddy = x - ax, y - ay
                rad = STALL_RADIUS_ETAS * eta
                if 0.0 + ddx * ddx + ddy * ddy < rad * rad:
                    quiet += 1
                else:
                    ax, ay, quiet = x, y, 0
                if quiet >= STALL_WINDOWS:
                    outcome[i] = STALLED
                    break
            # The factored field h and the scaled product P.
            qdx = 0.0 + q[0, 0] * vx + q[0, 1] * vy
            qdy = 0.0 + q[1, 0] * vx + q[1, 1] * vy
            f = 0.0 + vx * qdx + vy * qdy
            pm, pe = 1.0, 0
            rx, ry = 0.0, 0.0
            for j in range(m):
                a = mats[j]
                dx, dy = x - centers[j, 0], y - centers[j, 1]
                adx = 0.0 + a[0, 0] * dx + a[0, 1] * dy
                ady = 0.0 + a[1, 0] * dx + a[1, 1] * dy
                b = 0.5 * ((0.0 + dx * adx + dy * ady) - r2[j])
                if nav:
                    rx += adx / b
                    ry += ady / b
                else:
                    rx += dx / b
                    ry += dy / b
                pm *= b
                if pm > SCALE_UP:
                    pm *= SCALE_DOWN
                    pe += SCALE_EXP
                elif pm < SCALE_DOWN:
                    pm *= SCALE_UP
                    pe -= SCALE_EXP
            if outer:
                if nav:
                    rx += -2.0 * d0x / b0
                    ry += -2.0 * d0y / b0
                else:
                    rx -= d0x / b0
                    ry -= d0y / b0
                pm *= b0
                if pm > SCALE_UP:
                    pm *= SCALE_DOWN
                    pe += SCALE_EXP
                elif pm < SCALE_DOWN:
                    pm *= SCALE_UP
                    pe -= SCALE_EXP
            if nav:
                hx, hy = -2.0 * qdx, -2.0 * qdy
            else:
                hx, hy = -vx, -vy
            coef = f / k
            hx += coef * rx
            hy += coef * ry
            # eps / P without forming P, then the normalized step.
            v = eps / pm
            while pe > 0:
                v *= SCALE_DOWN
                pe -= SCALE_EXP
            while pe < 0:
                v *= SCALE_UP
                pe += SCALE_EXP
            s = eta / (math.sqrt(0.0 + hx * hx + hy * hy) + v)
            x = x + s * hx
            y = y + s * hy
            t += 1
        steps[i] = t
    return outcome, steps


def grid(radius, res):
    # Grid::planar(-r, r, -r, r, res, res).pixel_centre, row-major.
    idx = np.arange(res * res)
    col, row = (idx % res).astype(np.float64), (idx // res).astype(np.float64)
    x = -radius + (col + 0.5) * (2 * radius) / res
    y = radius - (row + 0.5) * (2 * radius) / res
    return np.stack([x, y], axis=1)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("world")
    p.add_argument("--res", type=int, default=256)
    p.add_argument("--field", choices=["corrected", "navigation"], default="corrected")
    p.add_argument("--outer-barrier", choices=["on", "off"], default=None)
    p.add_argument("--k", type=float, default=15.0)
    p.add_argument("--eta", type=float, default=0.01)
    p.add_argument("--eps", type=float, default=1e-4)
    p.add_argument("--max-steps", type=int, default=50_000)
    p.add_argument("--no-stall", action="store_true")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    if a.threads:
        numba.set_num_threads(a.threads)
    c0, radius, target, q, centers, mats, r2 = load_world(a.world)
    nav = a.field == "navigation"
    outer = nav if a.outer_barrier is None else a.outer_barrier == "on"
    args = (c0, radius * radius, target, q, centers, mats, r2, nav, outer, a.k, a.eta, a.eps, a.eta,
            a.max_steps, not a.no_stall)
    starts = grid(radius, a.res)
    run(grid(radius, 4), *args)  # JIT warm-up
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        outcome, steps = run(starts, *args)
        best = min(best, time.perf_counter() - t0)
    total = int(steps.sum())
    counts = {NAMES[c]: int((outcome == c).sum()) for c in range(6)}
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads, field {a.field}, "
          f"outer barrier {'on' if outer else 'off'}, k {a.k}, {a.res}x{a.res} starts")
    print(f"agents {len(starts)}  wall s {best:.3f} (best of {a.repeat})  agent-steps {total}  "
          f"agent-steps/s {total / best:.4e}")
    print("outcomes", counts)


if __name__ == "__main__":
    main()
