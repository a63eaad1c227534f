// The two navigation fields in f32 or f64: pure functions only, mirroring crates/math/src/field.rs and
// crates/math/src/flow.rs function for function (same names, same argument order, same factored form,
// docs/guide/src/math.md). Constants (OUTCOME_*, PAIR_*, EXPONENT_CLAMP, STALL_*) come from the
// generated prelude.
//
// Written once for both dimensions and both precisions: the vector type `Vec`, the records
// `Sym`, `Obstacle`, `World` and `mat_vec` come from dim2.wgsl or dim3.wgsl, as Rust's `N`
// does, and the scalar type `Real`, `normalize` and `tolerance` from f32.wgsl or f64.wgsl
// (crates/engine/src/shaders.rs).
//
// Every position is relative to the world's target, x - x* (crates/engine/src/gpu converts in
// f64), so x* = 0 here: f32 then resolves a step as finely at |x| = 1e4 as near the origin.
//
// The obstacle data is read from `obstacles`, the array<Obstacle> that scene.wgsl binds:
// WGSL cannot pass a storage array to a function.

// A field with the flow's parameters.
struct Job {
    k: Real,
    eta: Real,
    eps: Real,
    tol: Real,
    max_steps: u32,
    kind: u32,
    outer_barrier: u32,
    stall: u32,
}

// A job's known equilibria to stop at: stop_points[start .. start + count].
struct StopRange {
    start: u32,
    count: u32,
}

struct Tolerance {
    scale: Real,
    scaled_sq: Real,
}

struct ScaledProduct {
    mantissa: Real,
    exponent: i32,
}

// h and 1/P, and what the outcome test reads at the same point: beta0 and the first obstacle
// with beta_i <= 0 (NO_OBSTACLE if none), so that every beta_i is evaluated once per step.
struct FactoredField {
    h: Vec,
    inv_p: ScaledProduct,
    beta0: Real,
    hit: u32,
}

struct ObstacleTerms {
    d: Vec,
    half_ad: Vec,
    beta: Real,
}

struct StallState {
    anchor: Vec,
    quiet_windows: u32,
}

fn beta0(x: Vec, w: World) -> Real {
    let d = x - w.center0;
    return w.radius0_sq - dot(d, d);
}

// With the 1/2 folded into the obstacle's record (dim2.wgsl, dim3.wgsl).
fn beta_i(x: Vec, ob: Obstacle) -> Real {
    return obstacle_terms(x, ob).beta;
}

// x - c_i, A_i (x - c_i) / 2 and beta_i of one obstacle: what its term of the field needs.
fn obstacle_terms(x: Vec, ob: Obstacle) -> ObstacleTerms {
    let d = x - ob.center;
    let half_ad = mat_vec(ob.a, d);
    return ObstacleTerms(d, half_ad, dot(d, half_ad) - ob.r2);
}

fn f0(x: Vec, w: World) -> Real {
    return dot(x, mat_vec(w.q, x));
}

fn scaled_mul(p: ScaledProduct, factor: Real) -> ScaledProduct {
    return normalize(ScaledProduct(p.mantissa * factor, p.exponent));
}

// 1 / (a b) when a b lies within 2^±PAIR_EXP (then 1/a = b / (a b), 1/b = a / (a b)), else 0:
// the pair is divided factor by factor.
fn pair_reciprocal(a: Real, b: Real) -> Real {
    let p = a * b;
    if p >= ldexp(Real(1.0), -PAIR_EXP) && p <= ldexp(Real(1.0), PAIR_EXP) {
        return 1.0 / p;
    }
    return 0.0;
}

// eps / P from 1/P = mantissa 2^exponent, the exponent clamped and applied in two halves
// that are normal exponents of Real.
fn eps_over_p(eps: Real, inv_p: ScaledProduct) -> Real {
    let e = clamp(inv_p.exponent, -EXPONENT_CLAMP, EXPONENT_CLAMP);
    let half = e >> 1u;
    return ldexp(ldexp(eps * inv_p.mantissa, half), e - half);
}

// rep with the repulsive term of one obstacle added, q = 1 / beta_i: A_i (x - c_i) q for the
// navigation field (carried as half of it, doubled once in field_h), (x - c_i) q for the
// corrected one.
fn add_repulsion(rep: Vec, t: ObstacleTerms, q: Real, kind: u32) -> Vec {
    if kind == FIELD_NAVIGATION {
        return rep + t.half_ad * q;
    }
    return rep + t.d * q;
}

// h and 1/P; the reciprocals in pairs of obstacles, 1/P normalized after every PAIR_GROUP
// pairs, as crates/math/src/field.rs takes them. Also the barrier values the outcome test needs (the
// crates/math/src/flow.rs oracle evaluates those apart, in outcome_at); outside the free space h and
// 1/P are meaningless, and the flow stops there before using them.
fn field_h(x: Vec, w: World, job: Job) -> FactoredField {
    let f = f0(x, w);
    let kind = field_kind(job);
    var inv_p = ScaledProduct(1.0, 0);
    var rep = Vec(0.0);
    var hit = NO_OBSTACLE;
    let range = obstacle_range(w);
    let count = range.y / 2u;
    for (var n = 0u; n < count; n++) {
        let ta = obstacle_terms(x, obstacles[range.x + 2u * n]);
        let tb = obstacle_terms(x, obstacles[range.x + 2u * n + 1u]);
        let a = ta.beta;
        let b = tb.beta;
        if hit == NO_OBSTACLE {
            hit = select(select(NO_OBSTACLE, 2u * n + 1u, b <= 0.0), 2u * n, a <= 0.0);
        }
        let r = pair_reciprocal(a, b);
        var qa: Real;
        var qb: Real;
        if r != 0.0 {
            inv_p.mantissa = inv_p.mantissa * r;
            qa = b * r;
            qb = a * r;
        } else {
            qa = 1.0 / a;
            qb = 1.0 / b;
            inv_p = scaled_mul(scaled_mul(normalize(inv_p), qa), qb);
        }
        if n % PAIR_GROUP == PAIR_GROUP - 1u || n + 1u == count {
            inv_p = normalize(inv_p);
        }
        rep = add_repulsion(rep, ta, qa, kind);
        rep = add_repulsion(rep, tb, qb, kind);
    }
    if range.y % 2u == 1u {
        let tl = obstacle_terms(x, obstacles[range.x + range.y - 1u]);
        if hit == NO_OBSTACLE && tl.beta <= 0.0 {
            hit = range.y - 1u;
        }
        let q = 1.0 / tl.beta;
        inv_p = scaled_mul(inv_p, q);
        rep = add_repulsion(rep, tl, q, kind);
    }
    let b0 = beta0(x, w);
    if has_outer_barrier(job) {
        // grad beta0 / beta0 = -2 (x - c0) / beta0 for the navigation field (its half in
        // rep), -(x - c0) / beta0 for the corrected one: the same vector.
        let q0 = 1.0 / b0;
        rep = rep - (x - w.center0) * q0;
        inv_p = scaled_mul(inv_p, q0);
    }
    var h: Vec;
    var coef = f * (1.0 / job.k);
    if kind == FIELD_NAVIGATION {
        // -grad f0 = -2 Q (x - x*); rep held half of the repulsive sum.
        h = -2.0 * mat_vec(w.q, x);
        coef = 2.0 * coef;
    } else {
        h = -x;
    }
    return FactoredField(h + coef * rep, inv_p, b0, hit);
}

// |v| as crates/math/src/field.rs takes it: sqrt(v . v) wherever that sum is a normal Real,
// else scaled_norm.
fn norm(v: Vec) -> Real {
    let ss = dot(v, v);
    if ss >= NORM_SQ_MIN && ss <= NORM_SQ_MAX {
        return sqrt(ss);
    }
    return scaled_norm(v);
}

// |v| with v scaled exactly by a power of two chosen from its largest component (the
// precision's NORM_* constants), so that its squares stay normal.
fn scaled_norm(v: Vec) -> Real {
    let m = largest(abs(v));
    if m == 0.0 {
        return m;
    }
    var scale = Real(1.0);
    if m > NORM_BIG {
        scale = Real(NORM_BIG_SCALE);
    } else if m < NORM_SMALL {
        scale = Real(NORM_SMALL_SCALE);
    }
    let u = v * scale;
    return sqrt(dot(u, u)) / scale;
}

// Unlike the Rust twin, no branch for an infinite |h|: WGSL lets an implementation assume
// that no infinity arises, and the f32 worlds the GPU takes keep h finite in free space.
fn normalized_step(x: Vec, h: Vec, eps_p: Real, eta: Real) -> Vec {
    let s = eta / (norm(h) + eps_p);
    return x + s * h;
}

fn in_free_space(x: Vec, w: World) -> bool {
    if beta0(x, w) <= 0.0 {
        return false;
    }
    let range = obstacle_range(w);
    for (var i = 0u; i < range.y; i++) {
        if beta_i(x, obstacles[range.x + i]) <= 0.0 {
            return false;
        }
    }
    return true;
}

// The outcome test in the order of docs/guide/src/math.md: (outcome, obstacle), OUTCOME_LIVE while moving.
// The barriers come from field_h at the same x (`f`), evaluated there once for both.
fn outcome_at(x: Vec, w: World, tol: Tolerance, f: FactoredField) -> vec2<u32> {
    let d = x * tol.scale;
    if dot(d, d) < tol.scaled_sq {
        return vec2<u32>(OUTCOME_CONVERGED, NO_OBSTACLE);
    }
    if f.beta0 <= 0.0 {
        return vec2<u32>(OUTCOME_BOUNDARY, NO_OBSTACLE);
    }
    if f.hit != NO_OBSTACLE {
        return vec2<u32>(OUTCOME_OBSTACLE, f.hit);
    }
    return vec2<u32>(OUTCOME_LIVE, NO_OBSTACLE);
}

// Whether x lies within the radius `tol` of one of a job's known stable spurious
// equilibria (`range`, its stop_ranges entry, of stop_points): the target's test of
// outcome_at for each. Asked only where may_stop allows, with stop_tolerance's radius.
fn at_known_equilibrium(x: Vec, range: StopRange, tol: Tolerance) -> bool {
    for (var i = 0u; i < range.count; i++) {
        let d = (x - stop_points[range.start + i]) * tol.scale;
        if dot(d, d) < tol.scaled_sq {
            return true;
        }
    }
    return false;
}

// The radius of a stop at a known equilibrium: tol, never beyond the stall detector's.
fn stop_tolerance(job: Job) -> Tolerance {
    return tolerance(min(job.tol, STALL_RADIUS_ETAS * job.eta));
}

// Whether a stop at a known equilibrium may end an agent at step t (crates/math/src/flow.rs
// says why): at a stall checkpoint, after a whole quiet window, where the stall detector
// would say stalled before the step limit.
fn may_stop(quiet_windows: u32, t: u32, max_steps: u32) -> bool {
    let wait = (STALL_WINDOWS - min(quiet_windows, STALL_WINDOWS)) * STALL_WINDOW;
    return t > 0u && t % STALL_WINDOW == 0u && quiet_windows >= 1u && t < max_steps && max_steps - t > wait;
}

// Returns the updated state; `quiet_windows >= STALL_WINDOWS` means stalled.
fn stall_update(s: StallState, t: u32, x: Vec, eta: Real) -> StallState {
    if t == 0u || t % STALL_WINDOW != 0u {
        return s;
    }
    let d = x - s.anchor;
    let radius = STALL_RADIUS_ETAS * eta;
    if dot(d, d) < radius * radius {
        return StallState(s.anchor, s.quiet_windows + 1u);
    }
    return StallState(x, 0u);
}
