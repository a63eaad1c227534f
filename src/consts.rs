//! Constants shared by every backend. The GPU shaders receive these through one generated
//! WGSL prelude, so there is exactly one place to change them.

/// Outcome codes as stored in arrays and shader buffers (DESIGN.md §1).
pub const OUTCOME_CONVERGED: u32 = 0;
pub const OUTCOME_OBSTACLE: u32 = 1;
pub const OUTCOME_BOUNDARY: u32 = 2;
pub const OUTCOME_STEP_LIMIT: u32 = 3;
pub const OUTCOME_STALLED: u32 = 4;
pub const OUTCOME_INVALID_START: u32 = 5;

/// The paper's step size (eq. `discrete_new`).
pub const DEFAULT_ETA: f64 = 0.01;
/// The paper's normalization constant.
pub const DEFAULT_EPS: f64 = 1e-4;
/// The paper's step budget in the Monte Carlo study.
pub const DEFAULT_MAX_STEPS: u32 = 50_000;

/// Stall detection looks at the position once every this many steps.
pub const STALL_WINDOW: u32 = 1_000;
/// An agent that stays within this many step sizes of an anchor point ...
pub const STALL_RADIUS_ETAS: f64 = 4.0;
/// ... for this many consecutive windows is trapped at a spurious equilibrium.
pub const STALL_WINDOWS: u32 = 5;

/// The running product of barrier factors is kept within `[2^-SCALE_EXP, 2^SCALE_EXP]` by
/// exact power-of-two rescaling, so it neither overflows nor underflows (f32 on the GPU
/// included) and `eps / P` is recovered exactly from mantissa and exponent.
pub const SCALE_EXP: i32 = 64;
