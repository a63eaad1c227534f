// One invocation per given point: h and grad h, what an equilibrium search's
// Levenberg–Marquardt steps evaluate (crates/analysis/src/equilibria.rs). Mirrors
// crates/math/src/jacobian.rs `h_jacobian` (its `factored` without log P) function for
// function, in Real (f32 here: crates/engine/src/shaders.rs `jacobian_module`), with the
// 3-D records, which hold 2-D worlds too (z = 0; only the first two rows and columns count).
// Positions are relative to the target (field.wgsl), so x* = 0; the obstacle records carry
// A / 2 (dim3.wgsl), doubled here where A itself is needed.

// h, then the rows of grad h (row i the gradient of h_i); `free` is 1 in free space, 0
// outside it (the other members are then not read).
struct HJacobian {
    h: Vec,
    free: u32,
    r0: Vec,
    _pad0: u32,
    r1: Vec,
    _pad1: u32,
    r2: Vec,
    _pad2: u32,
}

// A dispatch covers `count` points; `row_width` as in raster.wgsl.
struct JacobianParams {
    count: u32,
    row_width: u32,
    world: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: JacobianParams;
@group(0) @binding(4) var<storage, read> points: array<vec4<Real>>;
@group(0) @binding(5) var<storage, read_write> values: array<HJacobian>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn jacobian(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + gid.y * params.row_width;
    if i >= params.count {
        return;
    }
    values[i] = h_jacobian(points[i].xyz, worlds[params.world], jobs[0]);
}

// The repulsion in brackets `r` (the factor of f0 / k) and its Jacobian `jr` by rows.
struct Repulsion {
    r: Vec,
    j0: Vec,
    j1: Vec,
    j2: Vec,
}

// One obstacle's terms of r and jr, q = 1 / beta_i: v q and grad v q - v (A d)^T q^2, v
// being A d (navigation, grad v = A) or d (corrected, grad v = I).
fn repulsion_terms(acc: Repulsion, t: ObstacleTerms, ob: Obstacle, kind: u32) -> Repulsion {
    let q = 1.0 / t.beta;
    let ad = 2.0 * t.half_ad;
    var v = t.d;
    var g0 = Vec(1.0, 0.0, 0.0);
    var g1 = Vec(0.0, 1.0, 0.0);
    var g2 = Vec(0.0, 0.0, 1.0);
    if kind == FIELD_NAVIGATION {
        v = ad;
        g0 = 2.0 * ob.a.r0;
        g1 = 2.0 * ob.a.r1;
        g2 = 2.0 * ob.a.r2;
    }
    let adq2 = ad * (q * q);
    return Repulsion(
        acc.r + v * q,
        acc.j0 + (g0 * q - v.x * adq2),
        acc.j1 + (g1 * q - v.y * adq2),
        acc.j2 + (g2 * q - v.z * adq2),
    );
}

// h (field_h's) and grad h = grad a + (r (grad f0)^T + f0 grad r) / k at a point of free
// space; `free` 0 outside it.
fn h_jacobian(x: Vec, w: World, job: Job) -> HJacobian {
    if !in_free_space(x, w) {
        return HJacobian(Vec(0.0), 0u, Vec(0.0), 0u, Vec(0.0), 0u, Vec(0.0), 0u);
    }
    let kind = field_kind(job);
    var rj = Repulsion(Vec(0.0), Vec(0.0), Vec(0.0), Vec(0.0));
    let range = obstacle_range(w);
    for (var i = 0u; i < range.y; i++) {
        let ob = obstacles[range.x + i];
        rj = repulsion_terms(rj, obstacle_terms(x, ob), ob, kind);
    }
    if has_outer_barrier(job) {
        // The workspace term c d0 / beta0, c = -2 (navigation) or -1 (corrected):
        // grad = c I / beta0 + 2 c d0 d0^T / beta0^2.
        let q0 = 1.0 / beta0(x, w);
        let d0 = x - w.center0;
        var c = Real(-1.0);
        if kind == FIELD_NAVIGATION {
            c = -2.0;
        }
        let outer = 2.0 * c * d0 * (q0 * q0);
        rj.r = rj.r + c * d0 * q0;
        rj.j0 = rj.j0 + (Vec(c * q0, 0.0, 0.0) + d0.x * outer);
        rj.j1 = rj.j1 + (Vec(0.0, c * q0, 0.0) + d0.y * outer);
        rj.j2 = rj.j2 + (Vec(0.0, 0.0, c * q0) + d0.z * outer);
    }
    let f = f0(x, w);
    let grad_f0 = 2.0 * mat_vec(w.q, x);
    var a0 = Vec(-1.0, 0.0, 0.0);
    var a1 = Vec(0.0, -1.0, 0.0);
    var a2 = Vec(0.0, 0.0, -1.0);
    if kind == FIELD_NAVIGATION {
        a0 = -2.0 * w.q.r0;
        a1 = -2.0 * w.q.r1;
        a2 = -2.0 * w.q.r2;
    }
    let inv_k = 1.0 / job.k;
    return HJacobian(
        field_h(x, w, job).h,
        1u,
        a0 + (rj.r.x * grad_f0 + f * rj.j0) * inv_k,
        0u,
        a1 + (rj.r.y * grad_f0 + f * rj.j1) * inv_k,
        0u,
        a2 + (rj.r.z * grad_f0 + f * rj.j2) * inv_k,
        0u,
    );
}
