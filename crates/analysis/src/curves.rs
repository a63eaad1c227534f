//! The equilibria of a 2-D field over every k at once, traced as curves in the plane: what
//! `continue` and `sweep --critical-k` read births, deaths and the critical k from, instead of
//! a full search at every scanned k.
//!
//! `h = a + (f0 / k) r` (`jacobian::KParts`): the attraction `a` and the repulsion `r` do not
//! depend on k. A free point `x` other than the target is an equilibrium for some positive k
//! exactly where `a` and `r` are antiparallel, that is where the scalar `c(x) = a x r` (the
//! cross product) vanishes with `a . r < 0`, and then for the one k `-f0 |r|^2 / (a . r)`
//! (`KParts::k_zero`). The zero set of `c` is a union of smooth curves, each carrying its k
//! along it; every equilibrium branch of every k is a piece of one. Along a curve k is
//! continuous; it tends to 0 at the target and where `r` vanishes, and to infinity only at an
//! obstacle's surface (and the workspace boundary, with the outer barrier), where `r` does.
//!
//! So the whole bifurcation diagram over k comes from tracing the curves once:
//! * **Seeds**: the equilibrium search's grid and rings (`equilibria::seeds`), and the zeros of
//!   full searches at the first and the last scanned k, each projected onto `c = 0` by
//!   minimum-norm Newton steps. A curve is a much larger target than the isolated zero a
//!   search at one k must hit, and one seed anywhere on a curve yields all of it, including
//!   pieces that live only between two scanned values of k.
//! * **Tracing**: predictor–corrector steps along the tangent of `c = 0`, in both directions
//!   from the seed, until |k| passes `K_END` times the largest scanned k (an obstacle's
//!   surface), the curve leaves the workspace, or it closes.
//! * **Branches**: the pieces where k is positive, split where k turns (a fold: a
//!   saddle-node birth at a minimum of k, a death at a maximum, located by golden-section
//!   search along the curve) and where the number of unstable directions `u` changes without
//!   a fold (a Hopf point of the corrected field, located by bisection). Each piece is one
//!   branch, with its k interval.
//!
//! Nothing here is trusted blindly: every equilibrium that the full searches at the first and
//! last k find must lie on a traced branch, and every branch's point at a scanned k is
//! polished by the same Newton's method on `h` as `continue_zero`'s and must keep the branch's
//! `u`. Where a check fails, or a curve cannot be followed (a crossing of two curves, which
//! random worlds do not have but symmetric ones may), `trace_branches` says so and the caller
//! falls back to the scan at every k.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::equilibria::{Kind, SearchOptions, classify, eigenvalues, seeds};
use navfield_math::field::{Field, Scene, norm};
use navfield_math::flow::in_free_space;
use navfield_math::jacobian::{KParts, k_parts};
use navfield_math::world::World;

/// A trace ends where |k| passes this times the largest scanned k: the curve runs into an
/// obstacle's surface there (k is large only where `r` is), and the branch lives past the
/// range.
const K_END: f64 = 1e4;
/// The longest step along a curve, as a fraction of the workspace radius.
const STEP_MAX: f64 = 0.01;
/// Steps shorter than this fraction of the workspace radius give up: the curve cannot be
/// followed there.
const STEP_MIN: f64 = 1e-10;
/// The corrector's Newton iterations, at most.
const CORRECTOR_ITERATIONS: usize = 8;
/// A corrector step below this fraction of the workspace radius ends it.
const CORRECTOR_TOL: f64 = 1e-13;
/// A step is refused when the tangent turns by more than this (radians): it would cut a
/// corner or jump to a nearby curve.
const MAX_TURN: f64 = 0.2;
/// A step is refused when the corrector moves the predicted point by more than this
/// fraction of the step: on the curve the correction is of the order of the step times the
/// turn, and a larger one means the corrector is pulling it onto another curve nearby.
const MAX_CORRECTION: f64 = 0.1;
/// Points per curve, at most, in each direction from its seed.
const MAX_POINTS: usize = 50_000;
/// A seed's projection within this fraction of the workspace radius of a traced chord lies
/// on its curve.
const SAME_CURVE: f64 = 1e-7;
/// Newton iterations that project a seed onto `c = 0`, at most, and the longest move per
/// iteration (fraction of the workspace radius).
const PROJECTION_ITERATIONS: usize = 30;
const PROJECTION_MOVE: f64 = 0.05;
/// Golden-section and bisection steps along a curve: far below the 1e-3 that k is reported to.
const REFINE_STEPS: usize = 48;
/// Two turns of k closer than this, relative, are rounding, not a fold pair.
const FOLD_NOISE: f64 = 1e-9;

/// One branch: a piece of an equilibrium curve over which k is monotone and `u` constant.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveBranch {
    /// The number of unstable directions along it.
    pub unstable: usize,
    /// The smallest k it exists at: 0 where it reaches the target or a zero of `r`, else a
    /// fold's or a stability change's k, or where it enters the workspace.
    pub k_lo: f64,
    /// The largest: infinite where it runs into a surface, else a fold's, a stability
    /// change's, or where it leaves the workspace.
    pub k_hi: f64,
    /// Points along it with their k, k increasing.
    pub points: Vec<([f64; 2], f64)>,
}

impl CurveBranch {
    /// The branch's point at `k` (inside its interval): on the traced segment whose ends'
    /// k bracket it, by regula falsi (Illinois) along the curve to 1e-10 relative in k.
    pub fn at(&self, k: f64, scene: &Scene, field: &Field) -> Option<[f64; 2]> {
        let j = self.points.windows(2).position(|w| w[0].1 <= k && k <= w[1].1)?;
        let ((p, kp), (q, kq)) = (self.points[j], self.points[j + 1]);
        let value = |s: f64| -> Option<([f64; 2], f64)> {
            let x = between(p, q, s, scene, field)?;
            Some((x, parts(x, scene, field)?.k_zero() - k))
        };
        let (mut a, mut fa, mut b, mut fb) = (0.0, kp - k, 1.0, kq - k);
        let mut best = if fa.abs() < fb.abs() { (p, fa) } else { (q, fb) };
        let mut side = 0;
        for _ in 0..REFINE_STEPS {
            if best.1.abs() <= 1e-10 * k {
                break;
            }
            let s = if fb != fa { (a * fb - b * fa) / (fb - fa) } else { 0.5 * (a + b) };
            let (x, fs) = value(s.clamp(0.0, 1.0))?;
            if fs.abs() < best.1.abs() {
                best = (x, fs);
            }
            if (fs < 0.0) == (fa < 0.0) {
                (a, fa) = (s, fs);
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                (b, fb) = (s, fs);
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        Some(best.0)
    }
}

/// Why the curves could not be trusted: the caller scans every k instead.
#[derive(Clone, Debug, PartialEq)]
pub struct Untraceable(pub String);

/// The parts of `h` at `x`, in free space.
fn parts(x: [f64; 2], scene: &Scene, field: &Field) -> Option<KParts<2>> {
    k_parts(&x, scene, field)
}

/// `c = a x r` and its gradient.
fn cross(p: &KParts<2>) -> (f64, [f64; 2]) {
    let c = p.a[0] * p.r[1] - p.a[1] * p.r[0];
    let g =
        [0, 1].map(|k| p.ja[0][k] * p.r[1] + p.a[0] * p.jr[1][k] - p.ja[1][k] * p.r[0] - p.a[1] * p.jr[0][k]);
    (c, g)
}

/// The unit tangent of `c = 0` at `x` (the gradient turned a quarter to the left).
fn tangent(x: [f64; 2], scene: &Scene, field: &Field) -> Option<[f64; 2]> {
    let (_, g) = cross(&parts(x, scene, field)?);
    let n = norm(&g);
    (n.is_finite() && n > 0.0).then(|| [-g[1] / n, g[0] / n])
}

/// Minimum-norm Newton steps on `c` from `x`: a point of `c = 0` near it, each move at most
/// `max_move`; `None` where it leaves free space or does not converge.
fn project(x: [f64; 2], scene: &Scene, field: &Field, max_move: f64, iterations: usize) -> Option<[f64; 2]> {
    let radius = scene.radius0_sq.sqrt().max(1.0);
    let mut x = x;
    for _ in 0..iterations {
        let (c, g) = cross(&parts(x, scene, field)?);
        let n = norm(&g);
        if !(n.is_finite() && n > 0.0 && c.is_finite()) {
            return None;
        }
        // -c g / |g|^2, as (c / |g|) (g / |g|) so that neither square overflows.
        let len = c / n;
        let step = if len.abs() > max_move { max_move * len.signum() } else { len };
        x = [x[0] - step * g[0] / n, x[1] - step * g[1] / n];
        if len.abs() < CORRECTOR_TOL * radius {
            return in_free_space(&x, scene).then_some(x);
        }
    }
    None
}

/// k and the number of unstable directions at a point of a curve (`None` for `u` where k is
/// no positive number or the point is degenerate).
fn k_and_u(x: [f64; 2], scene: &Scene, field: &Field) -> (f64, Option<usize>) {
    let Some(p) = parts(x, scene, field) else { return (f64::NAN, None) };
    let k = p.k_zero();
    if !(k.is_finite() && k > 0.0) {
        return (k, None);
    }
    let jh = p.jh(k);
    let (kind, u) = classify(&eigenvalues(&DMatrix::from_fn(2, 2, |i, j| jh[i][j])));
    (k, (kind != Kind::Degenerate).then_some(u))
}

/// How a walk along a curve ended.
#[derive(Clone, Copy, Debug, PartialEq)]
enum WalkEnd {
    /// |k| passed `K_END` times the largest k: an obstacle's surface (or the boundary, with the
    /// outer barrier).
    Beyond,
    /// The next point would be outside the workspace.
    Exit,
    /// Back at the start: a closed curve.
    Closed,
}

/// Follows the curve through `start` in direction `dir` (a unit tangent there).
fn walk(
    start: [f64; 2],
    dir: [f64; 2],
    scene: &Scene,
    field: &Field,
    k_end: f64,
) -> Result<(Vec<[f64; 2]>, WalkEnd), Untraceable> {
    let radius = scene.radius0_sq.sqrt().max(1.0);
    let (step_max, step_min) = (STEP_MAX * radius, STEP_MIN * radius);
    let mut points = vec![start];
    let (mut x, mut t) = (start, dir);
    let mut step = 0.1 * step_max;
    let mut travelled = 0.0;
    loop {
        if points.len() > MAX_POINTS {
            return Err(Untraceable(format!("a curve of more than {MAX_POINTS} points")));
        }
        let predicted = [x[0] + step * t[0], x[1] + step * t[1]];
        let next = project(predicted, scene, field, step, CORRECTOR_ITERATIONS).and_then(|y| {
            let t1 = tangent(y, scene, field)?;
            // Keep the orientation; a turn past MAX_TURN means the step was too long.
            let t1 = if t1[0] * t[0] + t1[1] * t[1] < 0.0 { [-t1[0], -t1[1]] } else { t1 };
            let turn = (t1[0] * t[0] + t1[1] * t[1]).clamp(-1.0, 1.0).acos();
            let moved = norm(&[y[0] - predicted[0], y[1] - predicted[1]]);
            (turn < MAX_TURN && moved < MAX_CORRECTION * step).then_some((y, t1))
        });
        match next {
            Some((y, t1)) => {
                travelled += norm(&[y[0] - x[0], y[1] - x[1]]);
                (x, t) = (y, t1);
                points.push(x);
                let k = parts(x, scene, field).map_or(f64::NAN, |p| p.k_zero());
                if k.abs() > k_end {
                    return Ok((points, WalkEnd::Beyond));
                }
                let back = norm(&[x[0] - start[0], x[1] - start[1]]);
                if travelled > 4.0 * step && back < step && t[0] * dir[0] + t[1] * dir[1] > 0.0 {
                    // The last steps may have passed the start: without them the closing chord,
                    // from the last point to the start, runs on along the curve rather than
                    // back, and adds no false turn of k.
                    while let [.., p, q] = points[..] {
                        let ahead = (start[0] - q[0]) * (q[0] - p[0]) + (start[1] - q[1]) * (q[1] - p[1]);
                        if points.len() <= 3 || ahead >= 0.0 {
                            break;
                        }
                        points.pop();
                    }
                    return Ok((points, WalkEnd::Closed));
                }
                step = (step * 1.5).min(step_max);
            }
            None => {
                step *= 0.5;
                if step < step_min {
                    let ahead = [x[0] + 1e3 * step_min * t[0], x[1] + 1e3 * step_min * t[1]];
                    if navfield_math::field::beta0(&ahead, scene) <= 0.0 {
                        return Ok((points, WalkEnd::Exit));
                    }
                    return Err(Untraceable(format!(
                        "an equilibrium curve could not be followed past ({:.6e}, {:.6e})",
                        x[0], x[1]
                    )));
                }
            }
        }
    }
}

/// One traced curve: its points in order, and whether it closes.
struct Curve {
    points: Vec<[f64; 2]>,
    closed: bool,
    /// How each end ended (the first point's, the last's).
    ends: [WalkEnd; 2],
}

/// Traces the whole curve through the point `start` of `c = 0`.
fn trace(start: [f64; 2], scene: &Scene, field: &Field, k_end: f64) -> Result<Curve, Untraceable> {
    let t = tangent(start, scene, field).ok_or_else(|| Untraceable("a seed with no tangent".into()))?;
    let (forward, end_f) = walk(start, t, scene, field, k_end)?;
    if end_f == WalkEnd::Closed {
        return Ok(Curve { points: forward, closed: true, ends: [WalkEnd::Closed; 2] });
    }
    let (mut backward, end_b) = walk(start, [-t[0], -t[1]], scene, field, k_end)?;
    backward.reverse();
    backward.pop();
    backward.extend(forward);
    Ok(Curve { points: backward, closed: false, ends: [end_b, end_f] })
}

/// The point of the segment `p`–`q` nearest `x`, with its fraction of the way from `p`.
fn nearest_on_segment(x: [f64; 2], p: [f64; 2], q: [f64; 2]) -> ([f64; 2], f64) {
    let d = [q[0] - p[0], q[1] - p[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    let t = if dd > 0.0 { (((x[0] - p[0]) * d[0] + (x[1] - p[1]) * d[1]) / dd).clamp(0.0, 1.0) } else { 0.0 };
    ([p[0] + t * d[0], p[1] + t * d[1]], t)
}

/// A segment between two consecutive points of a traced curve.
type Chord = ([f64; 2], [f64; 2]);

/// Traced curves' segments, bucketed on a grid for the test of whether a point lies on one.
struct Traced {
    cell: f64,
    buckets: std::collections::HashMap<(i64, i64), Vec<Chord>>,
}

impl Traced {
    fn key(&self, x: [f64; 2]) -> (i64, i64) {
        ((x[0] / self.cell).floor() as i64, (x[1] / self.cell).floor() as i64)
    }

    fn add(&mut self, points: &[[f64; 2]]) {
        for w in points.windows(2) {
            let key = self.key(w[0]);
            self.buckets.entry(key).or_default().push((w[0], w[1]));
        }
    }

    /// Whether `x`, a point of `c = 0`, lies on a traced curve. Near a chord, the chord's
    /// point nearest `x` is projected onto the curve: `x` lies on that curve where it is on
    /// the curve's tangent line there (to second order in their distance), and off it by
    /// about their distance where it lies on another curve beside it.
    fn covers(&self, x: [f64; 2], scene: &Scene, field: &Field) -> bool {
        let radius = scene.radius0_sq.sqrt().max(1.0);
        let (i, j) = self.key(x);
        let mut near: Vec<(f64, f64, [f64; 2], [f64; 2])> = Vec::new();
        for di in -1..=1 {
            for dj in -1..=1 {
                for (p, q) in self.buckets.get(&(i + di, j + dj)).into_iter().flatten() {
                    let (y, s) = nearest_on_segment(x, *p, *q);
                    let d = norm(&[y[0] - x[0], y[1] - x[1]]);
                    if d <= SAME_CURVE * radius {
                        return true;
                    }
                    if d <= 0.5 * norm(&[q[0] - p[0], q[1] - p[1]]) {
                        near.push((d, s, *p, *q));
                    }
                }
            }
        }
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.into_iter().take(4).any(|(d, s, p, q)| {
            let Some(z) = between(p, q, s, scene, field) else { return false };
            let Some(t) = tangent(z, scene, field) else { return false };
            let (dx, dy) = (x[0] - z[0], x[1] - z[1]);
            let off = (dx * t[1] - dy * t[0]).abs();
            off <= 0.05 * d + SAME_CURVE * radius && norm(&[dx, dy]) <= 2.0 * d + SAME_CURVE * radius
        })
    }
}

/// A point of the curve between curve points `p` and `q`, at fraction `s` of the chord,
/// projected onto the curve.
fn between(p: [f64; 2], q: [f64; 2], s: f64, scene: &Scene, field: &Field) -> Option<[f64; 2]> {
    let y = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
    let chord = norm(&[q[0] - p[0], q[1] - p[1]]);
    project(y, scene, field, chord, CORRECTOR_ITERATIONS)
}

/// The extreme k of the curve between curve points `p` and `q` (around a turn of k), by
/// golden-section search along the chord: `max` for a maximum.
fn fold_k(p: [f64; 2], q: [f64; 2], max: bool, scene: &Scene, field: &Field) -> Option<([f64; 2], f64)> {
    let sign = if max { -1.0 } else { 1.0 };
    let value = |s: f64| -> Option<([f64; 2], f64)> {
        let x = between(p, q, s, scene, field)?;
        Some((x, parts(x, scene, field)?.k_zero()))
    };
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (0.0, 1.0);
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fa, mut fb) = (value(a)?, value(b)?);
    for _ in 0..REFINE_STEPS {
        if sign * fa.1 < sign * fb.1 {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - g * (hi - lo);
            fa = value(a)?;
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + g * (hi - lo);
            fb = value(b)?;
        }
    }
    let ends = [value(0.0)?, value(1.0)?, fa, fb];
    ends.into_iter().filter(|(_, k)| k.is_finite()).min_by(|x, y| (sign * x.1).total_cmp(&(sign * y.1)))
}

/// Where along the curve from `p` (where `inside(p)`) to `q` (where not) `inside` turns false,
/// by bisection: the last point where it holds, with its k.
fn boundary_between(
    p: [f64; 2],
    q: [f64; 2],
    inside: &dyn Fn([f64; 2]) -> bool,
    scene: &Scene,
    field: &Field,
) -> ([f64; 2], f64) {
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut last = p;
    for _ in 0..REFINE_STEPS {
        let mid = 0.5 * (lo + hi);
        match between(p, q, mid, scene, field).filter(|y| inside(*y)) {
            Some(y) => {
                lo = mid;
                last = y;
            }
            None => hi = mid,
        }
    }
    (last, parts(last, scene, field).map_or(f64::NAN, |p| p.k_zero()))
}

/// The branches of one traced curve.
fn branches_of(curve: &Curve, scene: &Scene, field: &Field) -> Result<Vec<CurveBranch>, Untraceable> {
    let mut pts = curve.points.clone();
    let k_of = |x: [f64; 2]| parts(x, scene, field).map_or(f64::NAN, |p| p.k_zero());
    let positive = |k: f64| k.is_finite() && k > 0.0;
    // A closed curve's seam: its smallest k, refined, where k is positive all round.
    let mut seam = None;
    if curve.closed {
        // Start it at its smallest k (or at a point where k is no positive number), so that no
        // branch wraps around the seam.
        let key = |x: &[f64; 2]| {
            let k = k_of(*x);
            if positive(k) { k } else { f64::NEG_INFINITY }
        };
        let first = (0..pts.len()).min_by(|&i, &j| key(&pts[i]).total_cmp(&key(&pts[j]))).unwrap_or(0);
        pts.rotate_left(first);
        let n = pts.len();
        if positive(key(&pts[0])) && n > 2 {
            seam = fold_k(pts[n - 1], pts[1], false, scene, field);
        }
        pts.push(pts[0]);
    }
    let info: Vec<(f64, Option<usize>)> = pts.iter().map(|x| k_and_u(*x, scene, field)).collect();
    let inside = |y: [f64; 2]| positive(k_of(y));
    let mut out = Vec::new();
    let mut i = 0;
    while i < pts.len() {
        if !positive(info[i].0) {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < pts.len() && positive(info[i + 1].0) {
            i += 1;
        }
        let end = i;
        i += 1;
        // The run's ends: where k passes through 0 (it changes sign nowhere else), the point
        // where it does; at the curve's own ends, where it ran into a surface or out of the
        // workspace; at a closed curve's seam, the refined smallest k.
        let mut run: Vec<[f64; 2]> = pts[start..=end].to_vec();
        let mut run_info: Vec<(f64, Option<usize>)> = info[start..=end].to_vec();
        let lo = if start > 0 {
            let (x, _) = boundary_between(pts[start], pts[start - 1], &inside, scene, field);
            run.insert(0, x);
            run_info.insert(0, k_and_u(x, scene, field));
            0.0
        } else if curve.closed {
            seam.map_or(info[0].0, |s| s.1)
        } else {
            end_k(curve, 0, &pts, scene, field, &mut run, &mut run_info)
        };
        let hi = if end + 1 < pts.len() {
            let (x, _) = boundary_between(pts[end], pts[end + 1], &inside, scene, field);
            run.push(x);
            run_info.push(k_and_u(x, scene, field));
            0.0
        } else if curve.closed {
            seam.map_or(info[end].0, |s| s.1)
        } else {
            end_k(curve, 1, &pts, scene, field, &mut run, &mut run_info)
        };
        split_run(&run, &run_info, lo, hi, scene, field, &mut out)?;
    }
    Ok(out)
}

/// The k at an end of an open curve (`which` 0 for the first point, 1 for the last):
/// infinite where it ran into a surface; where it leaves the workspace, the k there, whose
/// point (bisected) joins the run.
fn end_k(
    curve: &Curve,
    which: usize,
    pts: &[[f64; 2]],
    scene: &Scene,
    field: &Field,
    run: &mut Vec<[f64; 2]>,
    run_info: &mut Vec<(f64, Option<usize>)>,
) -> f64 {
    match curve.ends[which] {
        WalkEnd::Beyond | WalkEnd::Closed => f64::INFINITY,
        WalkEnd::Exit => {
            let n = pts.len();
            let (last, prev) =
                if which == 0 { (pts[0], pts[1.min(n - 1)]) } else { (pts[n - 1], pts[n.saturating_sub(2)]) };
            let t = tangent(last, scene, field).unwrap_or([0.0, 0.0]);
            // Outwards: away from the previous point.
            let out = if (last[0] - prev[0]) * t[0] + (last[1] - prev[1]) * t[1] >= 0.0 {
                t
            } else {
                [-t[0], -t[1]]
            };
            let radius = scene.radius0_sq.sqrt();
            let q = [last[0] + STEP_MAX * radius * out[0], last[1] + STEP_MAX * radius * out[1]];
            let (x, k) = boundary_between(last, q, &|y| in_free_space(&y, scene), scene, field);
            if which == 0 {
                run.insert(0, x);
                run_info.insert(0, k_and_u(x, scene, field));
            } else {
                run.push(x);
                run_info.push(k_and_u(x, scene, field));
            }
            k
        }
    }
}

/// Splits a run of points where k is positive into branches at the turns of k and at changes
/// of `u`. `lo_end` and `hi_end`: the k where the run begins and ends (0, infinite, an exit,
/// a closed curve's smallest k).
fn split_run(
    pts: &[[f64; 2]],
    info: &[(f64, Option<usize>)],
    lo_end: f64,
    hi_end: f64,
    scene: &Scene,
    field: &Field,
    out: &mut Vec<CurveBranch>,
) -> Result<(), Untraceable> {
    let n = pts.len();
    let k: Vec<f64> = info.iter().map(|v| v.0).collect();
    // Cuts: (index of the point where a piece ends and the next begins, the k there). A turn of
    // k at point j is refined between j - 1 and j + 1.
    let mut cuts: Vec<(usize, f64, [f64; 2])> = Vec::new();
    for j in 1..n.saturating_sub(1) {
        let (d0, d1) = (k[j] - k[j - 1], k[j + 1] - k[j]);
        if d0 * d1 < 0.0 || (d0 == 0.0 && d1 != 0.0) {
            let max = d0 > 0.0 || (d0 == 0.0 && d1 < 0.0);
            // The turn lies on one of the two chords beside point j.
            let sign = if max { 1.0 } else { -1.0 };
            let (xf, kf) = [(pts[j - 1], pts[j]), (pts[j], pts[j + 1])]
                .into_iter()
                .filter_map(|(p, q)| fold_k(p, q, max, scene, field))
                .max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))
                .ok_or_else(|| Untraceable("a fold that could not be located".into()))?;
            cuts.push((j, kf, xf));
        }
    }
    // Rounding makes a flat stretch of k turn twice within FOLD_NOISE: no fold pair.
    let mut merged: Vec<(usize, f64, [f64; 2])> = Vec::new();
    for c in cuts {
        match merged.last() {
            Some(&(_, kp, _)) if (c.1 - kp).abs() <= FOLD_NOISE * c.1.abs() => {
                merged.pop();
            }
            _ => merged.push(c),
        }
    }
    // Pieces between consecutive cuts (and the run's ends), each with the points where it
    // ends: a fold's refined point belongs to both pieces that meet there.
    let mut bounds: Vec<(usize, f64, Option<[f64; 2]>)> = Vec::new();
    bounds.push((0, lo_end, None));
    bounds.extend(merged.into_iter().map(|(j, kf, xf)| (j, kf, Some(xf))));
    bounds.push((n - 1, hi_end, None));
    for w in bounds.windows(2) {
        let ((a, ka, xa), (b, kb, xb)) = (w[0], w[1]);
        // u over the piece's inner points; a fold's own point is on both pieces, and the
        // eigenvalue that crosses zero there makes its u either.
        let us: Vec<(usize, usize)> = ((a + 1)..b).filter_map(|j| info[j].1.map(|u| (j, u))).collect();
        let u_first = match us.first() {
            Some(&(_, u)) => u,
            None => {
                let mid = between(pts[a], pts[b], 0.5, scene, field)
                    .ok_or_else(|| Untraceable("a short piece of curve could not be sampled".into()))?;
                k_and_u(mid, scene, field)
                    .1
                    .ok_or_else(|| Untraceable("a degenerate piece of curve".into()))?
            }
        };
        // The piece's points: its inner points, with a fold's refined point at either end in
        // place of the sample nearest it.
        let mut piece: Vec<([f64; 2], f64)> = Vec::new();
        piece.push(xa.map_or((pts[a], k[a]), |x| (x, ka)));
        piece.extend(((a + 1)..b).map(|j| (pts[j], k[j])));
        piece.push(xb.map_or((pts[b], k[b]), |x| (x, kb)));
        // Changes of u inside the piece, without a turn of k: split there too, at the point
        // bisected between the two samples.
        let mut cut_at: Vec<(usize, f64, [f64; 2])> = Vec::new();
        let mut units = vec![u_first];
        for pair in us.windows(2) {
            let ((j0, u0), (j1, u1)) = (pair[0], pair[1]);
            if u1 != u0 {
                let same_u = |y: [f64; 2]| k_and_u(y, scene, field).1 == Some(u0);
                let (xe, ke) = boundary_between(pts[j0], pts[j1], &same_u, scene, field);
                cut_at.push((j0 - a, ke, xe));
                units.push(u1);
            }
        }
        let mut start = (0usize, ka);
        let mut first_point = None;
        for (s, u) in units.iter().enumerate() {
            let (end_index, end_k, end_point) = match cut_at.get(s) {
                Some(&(j, ke, xe)) => (j, ke, Some(xe)),
                None => (piece.len() - 1, kb, None),
            };
            let mut points: Vec<([f64; 2], f64)> = first_point.into_iter().collect();
            points.extend_from_slice(&piece[start.0..=end_index]);
            if let Some(xe) = end_point {
                points.push((xe, end_k));
            }
            let (k_lo, k_hi) = if start.1 <= end_k { (start.1, end_k) } else { (end_k, start.1) };
            if points.first().map(|p| p.1) > points.last().map(|p| p.1) {
                points.reverse();
            }
            out.push(CurveBranch { unstable: *u, k_lo, k_hi, points });
            start = (end_index + 1, end_k);
            first_point = end_point.map(|x| (x, end_k));
        }
    }
    Ok(())
}

/// Every branch of the equilibria of `field` (2-D, its k ignored) over k up to `k_max`,
/// except the target's; `extra` are zeros found by searches (points of the curves), traced
/// first. `Err` where a curve could not be followed.
pub fn trace_branches(
    world: &World,
    field: &Field,
    k_max: f64,
    extra: &[[f64; 2]],
) -> Result<Vec<CurveBranch>, Untraceable> {
    if world.dim != 2 {
        return Err(Untraceable("curves are traced in 2-D only".into()));
    }
    let scene = Scene::from_world(world);
    let radius = scene.radius0_sq.sqrt().max(1.0);
    let (grid, rings) = seeds(world, &scene, &SearchOptions::for_dim(2));
    let raw: Vec<[f64; 2]> = grid.into_iter().chain(rings).map(|x| [x[0], x[1]]).collect();
    let projected: Vec<Option<[f64; 2]>> = raw
        .par_iter()
        .map(|x| project(*x, &scene, field, PROJECTION_MOVE * radius, PROJECTION_ITERATIONS))
        .collect();
    let target = [world.target[0], world.target[1]];
    let mut traced = Traced { cell: 2.0 * STEP_MAX * radius, buckets: Default::default() };
    let mut branches = Vec::new();
    let k_end = K_END * k_max;
    for x in extra.iter().copied().map(Some).chain(projected) {
        let Some(x) = x else { continue };
        // The target is a point of c = 0 (a = 0 there), on the curve of the small-k saddle;
        // a seed there would start on a point with no k.
        if norm(&[x[0] - target[0], x[1] - target[1]]) < 1e-9 * radius || traced.covers(x, &scene, field) {
            continue;
        }
        let curve = trace(x, &scene, field, k_end)?;
        traced.add(&curve.points);
        if curve.closed {
            traced.add(&[curve.points[curve.points.len() - 1], curve.points[0]]);
        }
        branches.extend(branches_of(&curve, &scene, field)?);
    }
    Ok(branches)
}
