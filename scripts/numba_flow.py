#!/usr/bin/env python3
"""The paper's discrete flow in numba (parallel over agents), for a side-by-side speed
comparison with `navfield bench` on the same basin job: the same world, the same grid of
starts (pixel centres over the workspace's bounding square, row-major), the same field in
factored form with the reciprocals of the obstacle factors taken in pairs, the same outcome
order, stall detection and normalized product 1/P as src/field.rs and src/flow.rs, so that
it takes the same steps.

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
STALL_WINDOW = 1000
STALL_RADIUS_ETAS = 4.0
STALL_WINDOWS = 5
PAIR_MIN = 2.0**-200
PAIR_MAX = 2.0**200
PAIR_GROUP = 4
EXPONENT_CLAMP = 2000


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
def normalize(pm, pe):
    # field::normalize: the mantissa into [1, 2), its exponent into pe (equal for the
    # positive normal mantissas that products of sensible factors have).
    f, e = math.frexp(pm)
    return 2.0 * f, pe + e - 1


@njit(inline="always")
def scaled_mul(pm, pe, factor):
    return normalize(pm * factor, pe)


@njit(inline="always")
def eps_over_p(eps, pm, pe):
    # field::eps_over_p: the exponent clamped and applied in two exact halves.
    e = min(max(pe, -EXPONENT_CLAMP), EXPONENT_CLAMP)
    half = e >> 1
    return math.ldexp(math.ldexp(eps * pm, half), e - half)


@njit(inline="always")
def scaled_mul_steps(pm, pe, factor):
    # --variant divide carries P itself (not 1/P), with one rescaling step of 2^+-64 per
    # factor (no libm call).
    pm *= factor
    if pm > 2.0**64:
        return pm * 2.0**-64, pe + 64
    if pm < 2.0**-64:
        return pm * 2.0**64, pe - 64
    return pm, pe


@njit(inline="always")
def obstacle_terms(x, y, cx, cy, a, r2):
    # d = x - c, A d and beta_i, as field::beta_i computes them.
    dx, dy = x - cx, y - cy
    adx = 0.0 + a[0, 0] * dx + a[0, 1] * dy
    ady = 0.0 + a[1, 0] * dx + a[1, 1] * dy
    return dx, dy, adx, ady, 0.5 * ((0.0 + dx * adx + dy * ady) - r2)


def make_run(**jit):
    @njit(parallel=True, error_model="numpy", **jit)
    def run(starts, c0, radius0_sq, target, q, centers, mats, r2, nav, outer, k, eta, eps, tol, max_steps,
            stall, divide):
        n = starts.shape[0]
        m = centers.shape[0]
        inv_k = 1.0 / k
        tol2 = tol * tol
        outcome = np.empty(n, np.int32)
        steps = np.empty(n, np.int64)
        for i in prange(n):
            x, y = starts[i, 0], starts[i, 1]
            free = radius0_sq - ((0.0 + (x - c0[0]) ** 2) + (y - c0[1]) ** 2) > 0.0
            for j in range(m):
                if not obstacle_terms(x, y, centers[j, 0], centers[j, 1], mats[j], r2[j])[4] > 0.0:
                    free = False
            if not free:
                outcome[i] = INVALID
                steps[i] = 0
                continue
            ax, ay, quiet = x, y, 0
            t = 0
            while True:
                # The outcome test in the order of docs/guide/src/math.md; each beta_i is computed once, for
                # the test and the field alike.
                vx, vy = x - target[0], y - target[1]
                if 0.0 + vx * vx + vy * vy < tol2:
                    outcome[i] = CONVERGED
                    break
                d0x, d0y = x - c0[0], y - c0[1]
                b0 = radius0_sq - (0.0 + d0x * d0x + d0y * d0y)
                if b0 <= 0.0:
                    outcome[i] = BOUNDARY
                    break
                # The factored field h and 1/P, the reciprocals of the obstacles' factors
                # taken in pairs (field::reciprocal_pair).
                hit = False
                pm, pe = 1.0, 0
                rx, ry = 0.0, 0.0
                if divide:
                    for j in range(m):
                        dx, dy, adx, ady, b = obstacle_terms(x, y, centers[j, 0], centers[j, 1], mats[j],
                                                             r2[j])
                        hit = hit or b <= 0.0
                        if nav:
                            rx += adx / b
                            ry += ady / b
                        else:
                            rx += dx / b
                            ry += dy / b
                        pm, pe = scaled_mul_steps(pm, pe, b)
                else:
                    for jp in range(m // 2):
                        j = 2 * jp
                        dx, dy, adx, ady, b = obstacle_terms(x, y, centers[j, 0], centers[j, 1], mats[j], r2[j])
                        ex, ey, aex, aey, c = obstacle_terms(x, y, centers[j + 1, 0], centers[j + 1, 1],
                                                             mats[j + 1], r2[j + 1])
                        hit = hit or b <= 0.0 or c <= 0.0
                        p = b * c
                        if PAIR_MIN <= p <= PAIR_MAX:
                            r = 1.0 / p
                            qb, qc = c * r, b * r
                            pm *= r
                        else:
                            qb, qc = 1.0 / b, 1.0 / c
                            pm, pe = normalize(pm, pe)
                            pm, pe = scaled_mul(pm, pe, qb)
                            pm, pe = scaled_mul(pm, pe, qc)
                        if jp % PAIR_GROUP == PAIR_GROUP - 1 or jp + 1 == m // 2:
                            pm, pe = normalize(pm, pe)
                        if nav:
                            rx += adx * qb
                            ry += ady * qb
                            rx += aex * qc
                            ry += aey * qc
                        else:
                            rx += dx * qb
                            ry += dy * qb
                            rx += ex * qc
                            ry += ey * qc
                    if m % 2 == 1:
                        j = m - 1
                        dx, dy, adx, ady, b = obstacle_terms(x, y, centers[j, 0], centers[j, 1], mats[j], r2[j])
                        hit = hit or b <= 0.0
                        qb = 1.0 / b
                        pm, pe = scaled_mul(pm, pe, qb)
                        if nav:
                            rx += adx * qb
                            ry += ady * qb
                        else:
                            rx += dx * qb
                            ry += dy * qb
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
                if outer:
                    q0 = 1.0 / b0
                    if nav:
                        rx += -2.0 * d0x * q0
                        ry += -2.0 * d0y * q0
                    else:
                        rx -= d0x * q0
                        ry -= d0y * q0
                    if divide:
                        pm, pe = scaled_mul_steps(pm, pe, b0)
                    else:
                        pm, pe = scaled_mul(pm, pe, q0)
                qdx = 0.0 + q[0, 0] * vx + q[0, 1] * vy
                qdy = 0.0 + q[1, 0] * vx + q[1, 1] * vy
                f = 0.0 + vx * qdx + vy * qdy
                if nav:
                    hx, hy = -2.0 * qdx, -2.0 * qdy
                else:
                    hx, hy = -vx, -vy
                coef = f * inv_k
                hx += coef * rx
                hy += coef * ry
                # eps / P from 1/P, then the normalized step.
                if divide:
                    v = math.ldexp(eps / pm, -pe)
                else:
                    v = eps_over_p(eps, pm, pe)
                s = eta / (math.sqrt(0.0 + hx * hx + hy * hy) + v)
                x = x + s * hx
                y = y + s * hy
                t += 1
            steps[i] = t
        return outcome, steps

    return run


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
    p.add_argument("--variant", choices=["navfield", "divide"], default="navfield",
                   help="navfield: navfield's operations in navfield's order (the same steps); "
                        "divide: one division per obstacle factor and a cheaper rescaling, the "
                        "fastest form of the same flow found for numba (results differ in the last bits)")
    p.add_argument("--fastmath", action="store_true",
                   help="let LLVM reassociate and contract (results then differ from navfield's)")
    a = p.parse_args()
    if a.threads:
        numba.set_num_threads(a.threads)
    c0, radius, target, q, centers, mats, r2 = load_world(a.world)
    nav = a.field == "navigation"
    outer = nav if a.outer_barrier is None else a.outer_barrier == "on"
    args = (c0, radius * radius, target, q, centers, mats, r2, nav, outer, a.k, a.eta, a.eps, a.eta,
            a.max_steps, not a.no_stall, a.variant == "divide")
    starts = grid(radius, a.res)
    run = make_run(fastmath=a.fastmath)
    run(grid(radius, 4), *args)  # JIT warm-up
    best = math.inf
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        outcome, steps = run(starts, *args)
        best = min(best, time.perf_counter() - t0)
    total = int(steps.sum())
    counts = {NAMES[c]: int((outcome == c).sum()) for c in range(6)}
    print(f"numba {numba.__version__}, {numba.get_num_threads()} threads, field {a.field}, "
          f"outer barrier {'on' if outer else 'off'}, k {a.k}, {a.res}x{a.res} starts"
          f", variant {a.variant}{', fastmath' if a.fastmath else ''}")
    print(f"agents {len(starts)}  wall s {best:.3f} (best of {a.repeat})  agent-steps {total}  "
          f"agent-steps/s {total / best:.4e}")
    print("outcomes", counts)


if __name__ == "__main__":
    main()
