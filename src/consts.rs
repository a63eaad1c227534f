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

/// Two obstacle factors `a`, `b` share one division, `1/a = b / (a b)`, when `a b` lies
/// within `[2^-PAIR_EXP, 2^PAIR_EXP]` (f64), about 1e-60 to 1e60: every pair in worlds of
/// sensible size does. Other pairs are divided factor by factor.
pub const PAIR_EXP: i32 = 200;
/// That many pair reciprocals multiply into `1/P` (its mantissa normalized into `[1, 2)`)
/// before it is normalized again: `2^(1 + PAIR_GROUP * PAIR_EXP)` and its inverse stay
/// within f64's normal range.
pub const PAIR_GROUP: usize = 4;
/// The same two for the GPU's f32, whose normal range ends at `2^±126`.
pub const PAIR_EXP_F32: i32 = 60;
pub const PAIR_GROUP_F32: u32 = 2;
/// `eps_over_p` clamps the exponent of `1/P` to `±EXPONENT_CLAMP` (f64) and applies it in two
/// halves, each a normal exponent; beyond it `eps / P` overflows, or is far too small to
/// change a step, for any `eps` within `2^±900` (f64) or `2^±120` (f32).
pub const EXPONENT_CLAMP: i32 = 2000;
pub const EXPONENT_CLAMP_F32: i32 = 250;

/// A picture's pixel spacing must be at least this many ulps of its box's largest coordinate
/// magnitude: below it neighbouring pixel centres round to the same f64 or nearly, and the
/// picture shows rounding, not the field.
pub const MIN_PIXEL_SPACING_ULPS: f64 = 4.0;

/// The outcome of an agent that is still moving (GPU state buffers only).
pub const OUTCOME_LIVE: u32 = u32::MAX;
/// The obstacle index of an agent that entered none.
pub const NO_OBSTACLE: u32 = u32::MAX;

/// Field kinds as the shaders see them.
pub const FIELD_NAVIGATION: u32 = 0;
pub const FIELD_CORRECTED: u32 = 1;

/// Compute shaders run in workgroups of this many invocations (DESIGN.md §3).
pub const WORKGROUP_SIZE: u32 = 64;

/// The value of an advance pipeline's `SPECIAL_*` overrides that leaves it general: each
/// job's field kind, outer barrier and stall detection read from the job, and the obstacles
/// from the agent's world (shaders/scene.wgsl).
pub const SPECIAL_ANY: u32 = u32::MAX;
/// The overrides by name, as the pipeline sets them.
pub const SPECIAL_KIND: &str = "SPECIAL_KIND";
pub const SPECIAL_OUTER_BARRIER: &str = "SPECIAL_OUTER_BARRIER";
pub const SPECIAL_STALL: &str = "SPECIAL_STALL";
pub const SPECIAL_OBSTACLES: &str = "SPECIAL_OBSTACLES";

/// The constants above as WGSL declarations, prepended to every shader so that both sides
/// read the same numbers; those of `1/P` for the module's precision (the f64 ones are the
/// CPU path's own).
pub fn wgsl_prelude(precision: crate::shaders::Precision) -> String {
    use crate::shaders::Precision;
    let (pair_exp, pair_group, exponent_clamp) = match precision {
        Precision::F32 => (PAIR_EXP_F32, PAIR_GROUP_F32, EXPONENT_CLAMP_F32),
        Precision::F64 => (PAIR_EXP, PAIR_GROUP as u32, EXPONENT_CLAMP),
    };
    let u = [
        ("OUTCOME_CONVERGED", OUTCOME_CONVERGED),
        ("OUTCOME_OBSTACLE", OUTCOME_OBSTACLE),
        ("OUTCOME_BOUNDARY", OUTCOME_BOUNDARY),
        ("OUTCOME_STEP_LIMIT", OUTCOME_STEP_LIMIT),
        ("OUTCOME_STALLED", OUTCOME_STALLED),
        ("OUTCOME_INVALID_START", OUTCOME_INVALID_START),
        ("OUTCOME_LIVE", OUTCOME_LIVE),
        ("NO_OBSTACLE", NO_OBSTACLE),
        ("FIELD_NAVIGATION", FIELD_NAVIGATION),
        ("FIELD_CORRECTED", FIELD_CORRECTED),
        ("STALL_WINDOW", STALL_WINDOW),
        ("STALL_WINDOWS", STALL_WINDOWS),
        ("WORKGROUP_SIZE", WORKGROUP_SIZE),
        ("PAIR_GROUP", pair_group),
    ];
    let mut s = String::from("// Generated from src/consts.rs.\n");
    for (name, v) in u {
        s += &format!("const {name}: u32 = {v}u;\n");
    }
    s += &format!("const SPECIAL_ANY: u32 = {SPECIAL_ANY}u;\n");
    for name in [SPECIAL_KIND, SPECIAL_OUTER_BARRIER, SPECIAL_STALL, SPECIAL_OBSTACLES] {
        s += &format!("override {name}: u32 = {SPECIAL_ANY}u;\n");
    }
    // An abstract float, which takes the module's precision where it is used.
    s += &format!("const STALL_RADIUS_ETAS = {STALL_RADIUS_ETAS:?};\n");
    s += &format!("const PAIR_EXP: i32 = {pair_exp}i;\n");
    s += &format!("const EXPONENT_CLAMP: i32 = {exponent_clamp}i;\n");
    s
}
