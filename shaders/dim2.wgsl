// 2-D worlds: the vector type and the records of field.wgsl for n = 2, compact (no zero
// padding to 3-D). Each module takes one dimension file (src/shaders.rs), so these names are
// shared with dim3.wgsl.
alias Vec = vec2<f32>;

// A symmetric matrix by its three distinct entries.
struct Sym {
    xx: f32,
    xy: f32,
    yy: f32,
}

// An obstacle with the 1/2 of beta_i folded in (src/engine/gpu/layout.rs): `a` is A / 2 and
// `r2` is r^2 / 2, so beta_i = d^T a d - r2 and A d = 2 a d. Halving is exact in binary.
struct Obstacle {
    center: vec2<f32>,
    a: Sym,
    r2: f32,
}

// One world: workspace, potential, and its obstacles as a range of `obstacles`; the target
// is the origin (field.wgsl).
struct World {
    center0: vec2<f32>,
    q: Sym,
    radius0_sq: f32,
    obstacle_start: u32,
    obstacle_count: u32,
}

struct AgentState {
    pos: vec2<f32>,
    anchor: vec2<f32>,
    steps: u32,
    quiet_windows: u32,
    world: u32,
    job: u32,
    outcome: u32,
    obstacle: u32,
}

fn mat_vec(m: Sym, v: Vec) -> Vec {
    return Vec(m.xx * v.x + m.xy * v.y, m.xy * v.x + m.yy * v.y);
}
