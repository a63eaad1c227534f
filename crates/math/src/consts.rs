//! Constants shared by every backend. The GPU shaders receive these through one generated
//! WGSL prelude, so there is exactly one place to change them.

// Outcome codes as stored in arrays and shader buffers (docs/guide/src/math.md, "Outcomes").
// They are fixed: files written by earlier runs store them.

/// Code of `Outcome::Converged`: the agent came within `tol` of the target.
pub const OUTCOME_CONVERGED: u32 = 0;
/// Code of `Outcome::Obstacle`: the agent entered an obstacle (`beta_i <= 0`).
pub const OUTCOME_OBSTACLE: u32 = 1;
/// Code of `Outcome::Boundary`: the agent left the workspace (`beta0 <= 0`).
pub const OUTCOME_BOUNDARY: u32 = 2;
/// Code of `Outcome::StepLimit`: still moving after `max_steps` steps.
pub const OUTCOME_STEP_LIMIT: u32 = 3;
/// Code of `Outcome::Stalled`: trapped at a spurious equilibrium (stall detector or a known
/// equilibrium to stop at).
pub const OUTCOME_STALLED: u32 = 4;
/// Code of `Outcome::InvalidStart`: the start is not in free space (0 steps taken).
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

/// Two obstacle factors `a`, `b` share one division, `1/a = b / (a b)`, when `a b` lies
/// within `[2^-PAIR_EXP, 2^PAIR_EXP]` (f64), about 1e-60 to 1e60: every pair in worlds of
/// sensible size does. Other pairs are divided factor by factor.
pub const PAIR_EXP: i32 = 200;
/// That many pair reciprocals multiply into `1/P` (its mantissa normalized into `[1, 2)`)
/// before it is normalized again: `2^(1 + PAIR_GROUP * PAIR_EXP)` and its inverse stay
/// within f64's normal range.
pub const PAIR_GROUP: usize = 4;
/// `eps_over_p` clamps the exponent of `1/P` to `±EXPONENT_CLAMP` (f64) and applies it in two
/// halves, each a normal exponent; beyond it `eps / P` overflows, or is far too small to
/// change a step, for any `eps` within `2^±900` (f64) or `2^±120` (f32).
pub const EXPONENT_CLAMP: i32 = 2000;

/// `field::scaled_norm` scales a vector whose largest component lies beyond `2^±NORM_EXP`
/// (f64) by `2^∓NORM_SHIFT`: its squares, and the sum of three, then stay within f64's normal
/// range, from the smallest subnormal component to the largest finite one.
pub const NORM_EXP: i32 = 500;
/// See `NORM_EXP`.
pub const NORM_SHIFT: i32 = 600;

/// The range rule for `k` (`run_range::k_problem`): the repulsion's weight `f0 / k` must stay
/// below `2^K_WEIGHT_EXP` (about 6.7e240) over the workspace, so that `h` has `2^223` of
/// f64's range left for the repulsion before it overflows.
pub const K_WEIGHT_EXP: i32 = 800;
/// The range rule for a step (`run_range::step_problem`): `eta` must be at least this many
/// spacings of f64 at the workspace's largest coordinate, and `tol` at the target's, so that
/// a step's largest component is resolved to about 1.5%.
pub const MIN_STEP_ULPS: f64 = 64.0;

/// A picture's pixel spacing must be at least this many ulps of its box's largest coordinate
/// magnitude: below it neighbouring pixel centres round to the same f64 or nearly, and the
/// picture shows rounding, not the field.
pub const MIN_PIXEL_SPACING_ULPS: f64 = 4.0;
