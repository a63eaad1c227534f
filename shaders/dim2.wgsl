// 2-D worlds: the vector type and the records of field.wgsl for n = 2, compact (no zero
// padding to 3-D). Each module takes one dimension file (crates/engine/src/shaders.rs), so these names are
// shared with dim3.wgsl. The records hold `Real`s (f32.wgsl or f64.wgsl) and are laid out so
// that neither precision leaves a gap between members: the explicit `_pad` members fill
// each record to its alignment, which crates/engine/src/gpu/layout.rs mirrors.
alias Vec = vec2<Real>;

// A symmetric matrix by its three distinct entries, padded to four: a member of struct type
// in a uniform buffer takes a multiple of 16 bytes.
struct Sym {
    xx: Real,
    xy: Real,
    yy: Real,
    _pad: Real,
}

// An obstacle with the 1/2 of beta_i folded in (crates/engine/src/gpu/layout.rs): `a` is A / 2 and
// `r2` is r^2 / 2, so beta_i = d^T a d - r2 and A d = 2 a d. Halving is exact in binary.
// Laid out for a uniform buffer as well as a storage one (crates/engine/src/shaders.rs
// `ObstacleBinding`): `a` starts at a multiple of 16 bytes, the record is a multiple of 16.
struct Obstacle {
    center: vec2<Real>,
    r2: Real,
    _pad0: Real,
    a: Sym,
}

// One world: workspace, potential, and its obstacles as a range of `obstacles`; the target
// is the origin (field.wgsl).
struct World {
    center0: vec2<Real>,
    q: Sym,
    radius0_sq: Real,
    _pad0: Real,
    obstacle_start: u32,
    obstacle_count: u32,
    _pad1: u32,
    _pad2: u32,
}

struct AgentState {
    pos: vec2<Real>,
    anchor: vec2<Real>,
    steps: u32,
    quiet_windows: u32,
    world: u32,
    job: u32,
    outcome: u32,
    obstacle: u32,
    _pad0: u32,
    _pad1: u32,
}

fn mat_vec(m: Sym, v: Vec) -> Vec {
    return Vec(m.xx * v.x + m.xy * v.y, m.xy * v.x + m.yy * v.y);
}

// The largest component of a vector of non-negative entries (`scaled_norm` in field.wgsl).
fn largest(v: Vec) -> Real {
    return max(v.x, v.y);
}
