// 3-D worlds: the vector type and the records of field.wgsl for n = 3. Each module takes
// one dimension file (crates/engine/src/shaders.rs), so these names are shared with dim2.wgsl. 2-D worlds
// also use this layout for pictures (z = 0, zero third rows and columns). The records hold
// `Real`s (f32.wgsl or f64.wgsl) and are laid out so that neither precision leaves a gap
// between members (a vec3 is aligned as a vec4): the explicit `_pad` members fill each
// record to its alignment, which crates/engine/src/gpu/layout.rs mirrors.
alias Vec = vec3<Real>;

// A symmetric matrix by rows.
struct Sym {
    r0: vec3<Real>,
    _pad0: Real,
    r1: vec3<Real>,
    _pad1: Real,
    r2: vec3<Real>,
    _pad2: Real,
}

// An obstacle with the 1/2 of beta_i folded in (crates/engine/src/gpu/layout.rs): `a` is A / 2 and
// `r2` is r^2 / 2, so beta_i = d^T a d - r2 and A d = 2 a d. Halving is exact in binary.
// Laid out for a uniform buffer as well as a storage one (crates/engine/src/shaders.rs `ObstacleBinding`).
struct Obstacle {
    center: vec3<Real>,
    r2: Real,
    a: Sym,
}

// One world: workspace, potential, and its obstacles as a range of `obstacles`; the target
// is the origin (field.wgsl).
struct World {
    center0: vec3<Real>,
    radius0_sq: Real,
    q: Sym,
    obstacle_start: u32,
    obstacle_count: u32,
    _pad: array<u32, 6>,
}

struct AgentState {
    pos: vec3<Real>,
    _pad0: Real,
    anchor: vec3<Real>,
    _pad1: Real,
    steps: u32,
    quiet_windows: u32,
    world: u32,
    job: u32,
    outcome: u32,
    obstacle: u32,
    _pad2: u32,
    _pad3: u32,
}

fn mat_vec(m: Sym, v: Vec) -> Vec {
    return Vec(dot(m.r0, v), dot(m.r1, v), dot(m.r2, v));
}

// The largest component of a vector of non-negative entries (`scaled_norm` in field.wgsl).
fn largest(v: Vec) -> Real {
    return max(v.x, max(v.y, v.z));
}
