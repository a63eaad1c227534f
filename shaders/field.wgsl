// The two navigation fields in f32: pure functions only, mirroring src/field.rs and
// src/flow.rs function for function (same names, same argument order, same factored form,
// DESIGN.md §1). Constants (OUTCOME_*, SCALE_EXP, STALL_*) come from the generated prelude.
//
// The obstacle data is read from `obstacles`, an array<Obstacle> that the entry module
// declares: WGSL cannot pass a storage array to a function.

// beta_i(x) = 1/2 (x - c)^T A (x - c) - 1/2 r^2, A by rows (A is symmetric).
struct Obstacle {
    center: vec3<f32>,
    r2: f32,
    a0: vec3<f32>,
    _pad0: f32,
    a1: vec3<f32>,
    _pad1: f32,
    a2: vec3<f32>,
    _pad2: f32,
}

// One world: workspace, potential, and its obstacles as a range of `obstacles`. 2-D worlds
// have z = 0 and zero third rows and columns, so 3-vector arithmetic adds only exact zeros.
struct World {
    center0: vec3<f32>,
    radius0_sq: f32,
    target_pos: vec3<f32>,
    obstacle_start: u32,
    q0: vec3<f32>,
    obstacle_count: u32,
    q1: vec3<f32>,
    _pad0: u32,
    q2: vec3<f32>,
    _pad1: u32,
}

// A field with the flow's parameters.
struct Job {
    k: f32,
    eta: f32,
    eps: f32,
    tol: f32,
    max_steps: u32,
    kind: u32,
    outer_barrier: u32,
    stall: u32,
}

struct ScaledProduct {
    mantissa: f32,
    exponent: i32,
}

struct FactoredField {
    h: vec3<f32>,
    p: ScaledProduct,
}

struct StallState {
    anchor: vec3<f32>,
    quiet_windows: u32,
}

struct FieldSample {
    direction: vec3<f32>,
    log_norm: f32,
    log_phi: f32,
    free: u32,
    _pad0: u32,
    _pad1: u32,
}

fn mat_vec(r0: vec3<f32>, r1: vec3<f32>, r2: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(r0, v), dot(r1, v), dot(r2, v));
}

fn beta0(x: vec3<f32>, w: World) -> f32 {
    let d = x - w.center0;
    return w.radius0_sq - dot(d, d);
}

fn beta_i(x: vec3<f32>, ob: Obstacle) -> f32 {
    let d = x - ob.center;
    return 0.5 * (dot(d, mat_vec(ob.a0, ob.a1, ob.a2, d)) - ob.r2);
}

fn f0(x: vec3<f32>, w: World) -> f32 {
    let d = x - w.target_pos;
    return dot(d, mat_vec(w.q0, w.q1, w.q2, d));
}

fn scaled_mul(p: ScaledProduct, factor: f32) -> ScaledProduct {
    let up = ldexp(1.0, SCALE_EXP);
    let down = ldexp(1.0, -SCALE_EXP);
    var m = p.mantissa * factor;
    var e = p.exponent;
    if m > up {
        m = m * down;
        e = e + SCALE_EXP;
    } else if m < down {
        m = m * up;
        e = e - SCALE_EXP;
    }
    return ScaledProduct(m, e);
}

fn eps_over_p(eps: f32, p: ScaledProduct) -> f32 {
    return ldexp(eps / p.mantissa, -p.exponent);
}

fn field_h(x: vec3<f32>, w: World, job: Job) -> FactoredField {
    let f = f0(x, w);
    var p = ScaledProduct(1.0, 0);
    var rep = vec3<f32>(0.0);
    var h: vec3<f32>;
    if job.kind == FIELD_NAVIGATION {
        // -grad f0 = -2 Q (x - x*)
        h = -2.0 * mat_vec(w.q0, w.q1, w.q2, x - w.target_pos);
        for (var i = 0u; i < w.obstacle_count; i++) {
            let ob = obstacles[w.obstacle_start + i];
            let b = beta_i(x, ob);
            rep = rep + mat_vec(ob.a0, ob.a1, ob.a2, x - ob.center) / b;
            p = scaled_mul(p, b);
        }
        if job.outer_barrier != 0u {
            let b0 = beta0(x, w);
            rep = rep + (-2.0 * (x - w.center0)) / b0;
            p = scaled_mul(p, b0);
        }
    } else {
        h = -(x - w.target_pos);
        for (var i = 0u; i < w.obstacle_count; i++) {
            let ob = obstacles[w.obstacle_start + i];
            let b = beta_i(x, ob);
            rep = rep + (x - ob.center) / b;
            p = scaled_mul(p, b);
        }
        if job.outer_barrier != 0u {
            let b0 = beta0(x, w);
            rep = rep - (x - w.center0) / b0;
            p = scaled_mul(p, b0);
        }
    }
    let coef = f / job.k;
    return FactoredField(h + coef * rep, p);
}

fn normalized_step(x: vec3<f32>, h: vec3<f32>, eps_p: f32, eta: f32) -> vec3<f32> {
    let s = eta / (length(h) + eps_p);
    return x + s * h;
}

fn log_phi(x: vec3<f32>, w: World, job: Job) -> f32 {
    let lf = log(f0(x, w));
    var lb = 0.0;
    for (var i = 0u; i < w.obstacle_count; i++) {
        lb = lb + log(beta_i(x, obstacles[w.obstacle_start + i]));
    }
    if job.outer_barrier != 0u {
        lb = lb + log(beta0(x, w));
    }
    let z = lb - job.k * lf;
    var softplus: f32;
    if z > 0.0 {
        softplus = z + log(1.0 + exp(-z));
    } else {
        softplus = log(1.0 + exp(z));
    }
    return -softplus / job.k;
}

fn in_free_space(x: vec3<f32>, w: World) -> bool {
    if beta0(x, w) <= 0.0 {
        return false;
    }
    for (var i = 0u; i < w.obstacle_count; i++) {
        if beta_i(x, obstacles[w.obstacle_start + i]) <= 0.0 {
            return false;
        }
    }
    return true;
}

// The outcome test in DESIGN.md's order: (outcome, obstacle), OUTCOME_LIVE while moving.
fn outcome_at(x: vec3<f32>, w: World, tol: f32) -> vec2<u32> {
    let d = x - w.target_pos;
    if sqrt(dot(d, d)) < tol {
        return vec2<u32>(OUTCOME_CONVERGED, NO_OBSTACLE);
    }
    if beta0(x, w) <= 0.0 {
        return vec2<u32>(OUTCOME_BOUNDARY, NO_OBSTACLE);
    }
    for (var i = 0u; i < w.obstacle_count; i++) {
        if beta_i(x, obstacles[w.obstacle_start + i]) <= 0.0 {
            return vec2<u32>(OUTCOME_OBSTACLE, i);
        }
    }
    return vec2<u32>(OUTCOME_LIVE, NO_OBSTACLE);
}

// Returns the updated state; `quiet_windows >= STALL_WINDOWS` means stalled.
fn stall_update(s: StallState, t: u32, x: vec3<f32>, eta: f32) -> StallState {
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

fn field_sample(x: vec3<f32>, w: World, job: Job) -> FieldSample {
    if !in_free_space(x, w) {
        return FieldSample(vec3<f32>(0.0), 0.0, 0.0, 0u, 0u, 0u);
    }
    let f = field_h(x, w, job);
    let n = length(f.h);
    let log_norm = log(n) + log(f.p.mantissa) + f32(f.p.exponent) * 0.6931471805599453;
    return FieldSample(f.h / n, log_norm, log_phi(x, w, job), 1u, 0u, 0u);
}
