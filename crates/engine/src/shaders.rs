//! The WGSL sources, composed into modules: the generated constants, one precision's scalar
//! type, one dimension's vector type and records, the pure field functions, the scene
//! bindings, then one entry module.
//! Kept apart from the GPU backend so that tests can validate them with naga on any machine.

use navfield_math::consts::*;
use navfield_math::field::pow2;

/// `shaders/f32.wgsl`: `Real = f32`, with its `normalize` and `tolerance`.
pub const F32: &str = include_str!("../../../shaders/f32.wgsl");
/// `shaders/f64.wgsl`: `Real = f64` (needs SHADER_F64 and SHADER_INT64), with its `normalize`
/// and `tolerance`.
pub const F64: &str = include_str!("../../../shaders/f64.wgsl");
/// `shaders/field.wgsl`: the field and flow functions, mirroring `navfield_math::field` and
/// `navfield_math::flow`.
pub const FIELD: &str = include_str!("../../../shaders/field.wgsl");
/// `shaders/dim2.wgsl`: `Vec = vec2<Real>` and the compact 2-D records.
pub const DIM2: &str = include_str!("../../../shaders/dim2.wgsl");
/// `shaders/dim3.wgsl`: `Vec = vec3<Real>` and the 3-D records.
pub const DIM3: &str = include_str!("../../../shaders/dim3.wgsl");
/// `shaders/scene.wgsl`: the bindings of the worlds, jobs and stop points, and the
/// pipeline's specialization.
pub const SCENE: &str = include_str!("../../../shaders/scene.wgsl");
/// `shaders/advance.wgsl`: the `advance` entry point, up to K steps per agent per dispatch
/// with compaction of the moving agents.
pub const ADVANCE: &str = include_str!("../../../shaders/advance.wgsl");
/// `shaders/raster.wgsl`: the `raster` and `sample` entry points, field values in f32.
pub const RASTER: &str = include_str!("../../../shaders/raster.wgsl");
/// `shaders/jacobian.wgsl`: the `jacobian` entry point, `h` and `grad h` at given points
/// (`navfield_math::jacobian::h_jacobian`) for the batched equilibrium search.
pub const JACOBIAN: &str = include_str!("../../../shaders/jacobian.wgsl");

// The constants the shaders share with the engine; the math's own (outcome codes, stall
// detection, the f64 pair constants) come from `navfield_math::consts`.

/// `PAIR_EXP` for the GPU's f32, whose normal range ends at `2^±126`: a pair of factors
/// shares one division when its product lies within `2^±60`.
pub const PAIR_EXP_F32: i32 = 60;
/// `PAIR_GROUP` for f32: pair reciprocals multiplied into `1/P` between normalizations,
/// so that `2^(1 + 2 * 60)` stays within f32's normal range.
pub const PAIR_GROUP_F32: u32 = 2;
/// `EXPONENT_CLAMP` for f32.
pub const EXPONENT_CLAMP_F32: i32 = 250;
/// `K_WEIGHT_EXP` for f32 (`run_range::k_problem_in`): the repulsion's weight `f0 / k` stays
/// below `2^90`, leaving `2^38` of f32's range for the repulsion's terms.
pub const K_WEIGHT_EXP_F32: i32 = 90;
/// `NORM_EXP` for f32: `scaled_norm` scales vectors whose largest component lies beyond
/// `2^±30` ...
pub const NORM_EXP_F32: i32 = 30;
/// ... by `2^∓86`, which keeps every square within f32's normal range `2^±126`.
pub const NORM_SHIFT_F32: i32 = 86;

/// The outcome of an agent that is still moving (GPU state buffers only).
pub const OUTCOME_LIVE: u32 = u32::MAX;
/// The obstacle index of an agent that entered none.
pub const NO_OBSTACLE: u32 = u32::MAX;

/// `FieldKind::Navigation` as the shaders see it (a job's `kind`).
pub const FIELD_NAVIGATION: u32 = 0;
/// `FieldKind::Corrected` as the shaders see it.
pub const FIELD_CORRECTED: u32 = 1;

/// Compute shaders run in workgroups of this many invocations (ARCHITECTURE.md, "The GPU path").
pub const WORKGROUP_SIZE: u32 = 64;

/// The value of an advance pipeline's `SPECIAL_*` overrides that leaves it general: each
/// job's field kind, outer barrier and stall detection read from the job, and the obstacles
/// from the agent's world (shaders/scene.wgsl).
pub const SPECIAL_ANY: u32 = u32::MAX;
/// The override that fixes every job's field kind (`FIELD_*`), by name, as the pipeline sets
/// it.
pub const SPECIAL_KIND: &str = "SPECIAL_KIND";
/// The override that fixes the outer barrier on (1) or off (0) for every job.
pub const SPECIAL_OUTER_BARRIER: &str = "SPECIAL_OUTER_BARRIER";
/// The override that fixes stall detection on (1) or off (0) for every job.
pub const SPECIAL_STALL: &str = "SPECIAL_STALL";
/// The override that fixes the obstacle count, for a batch of one world.
pub const SPECIAL_OBSTACLES: &str = "SPECIAL_OBSTACLES";

/// The constants above as WGSL declarations, prepended to every shader so that both sides
/// read the same numbers; those of `1/P` for the module's precision (the f64 ones are the
/// CPU path's own).
pub fn wgsl_prelude(precision: Precision) -> String {
    let (pair_exp, pair_group, exponent_clamp) = match precision {
        Precision::F32 => (PAIR_EXP_F32, PAIR_GROUP_F32, EXPONENT_CLAMP_F32),
        Precision::F64 => (PAIR_EXP, PAIR_GROUP as u32, EXPONENT_CLAMP),
    };
    // The normal range of the module's precision, and scaled_norm's powers of two.
    let (norm_exp, norm_shift, sq_min, sq_max) = match precision {
        Precision::F32 => (NORM_EXP_F32, NORM_SHIFT_F32, f32::MIN_POSITIVE as f64, f32::MAX as f64),
        Precision::F64 => (NORM_EXP, NORM_SHIFT, f64::MIN_POSITIVE, f64::MAX),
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
    let mut s = String::from("// Generated from navfield_math::consts and navfield_engine::shaders.\n");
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
    // Abstract floats, written to round-trip: each is a power of two or a bound of the
    // precision's normal range, held exactly by the type it meets.
    s += &format!("const NORM_SQ_MIN = {sq_min:e};\n");
    s += &format!("const NORM_SQ_MAX = {sq_max:e};\n");
    s += &format!("const NORM_BIG = {:e};\n", pow2(norm_exp));
    s += &format!("const NORM_SMALL = {:e};\n", pow2(-norm_exp));
    s += &format!("const NORM_BIG_SCALE = {:e};\n", pow2(-norm_shift));
    s += &format!("const NORM_SMALL_SCALE = {:e};\n", pow2(norm_shift));
    s
}

/// The dimension a module is built for: which of dim2.wgsl and dim3.wgsl it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// 2-D worlds: `vec2` positions and compact records.
    Two,
    /// 3-D worlds (and, in the raster module, 2-D ones padded to 3-D).
    Three,
}

impl Dimension {
    /// Both dimensions, 2-D first.
    pub const ALL: [Dimension; 2] = [Dimension::Two, Dimension::Three];

    /// The f32s an element of an `array<Vec>` takes: a vec3 is aligned to 16 bytes.
    pub fn point_stride(self) -> usize {
        match self {
            Dimension::Two => 2,
            Dimension::Three => 4,
        }
    }

    fn source(self) -> &'static str {
        match self {
            Dimension::Two => DIM2,
            Dimension::Three => DIM3,
        }
    }
}

/// The arithmetic of the GPU's flow kernels: f32, or f64 (`--precision f64`) on adapters
/// with SHADER_F64, where the kernel does the f64 CPU path's operations in its order. The
/// CPU path is always f64.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// f32, the default: every adapter has it; a world whose numbers f32 cannot hold is
    /// refused with a pointer to the CPU path.
    #[default]
    F32,
    /// f64, on adapters with SHADER_F64 (and SHADER_INT64); field samples then come from the
    /// CPU path.
    F64,
}

impl Precision {
    /// Both precisions, f32 first.
    pub const ALL: [Precision; 2] = [Precision::F32, Precision::F64];

    fn source(self) -> &'static str {
        match self {
            Precision::F32 => F32,
            Precision::F64 => F64,
        }
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(Precision::F32),
            "f64" => Ok(Precision::F64),
            _ => Err(format!("unknown precision '{s}' (expected f32 or f64)")),
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        })
    }
}

/// How a module reads the obstacles (shaders/scene.wgsl, binding 2): from a storage array of
/// any length, or from a uniform array of this many records, for batches of one world, where
/// every lane reads the same obstacle: a GPU reads that through its constant cache, and
/// llvmpipe with one load where it reads a storage buffer one lane at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObstacleBinding {
    /// `var<storage, read> obstacles: array<Obstacle>`, any number of them: the general case.
    Storage,
    /// `var<uniform> obstacles: array<Obstacle, n>`, the one world's obstacles padded to `n`
    /// records (one uniform binding's worth, `GpuContext::uniform_elems`).
    Uniform(u32),
}

impl ObstacleBinding {
    fn declaration(self) -> String {
        match self {
            ObstacleBinding::Storage => {
                "@group(0) @binding(2) var<storage, read> obstacles: array<Obstacle>;\n".into()
            }
            ObstacleBinding::Uniform(n) => {
                format!("@group(0) @binding(2) var<uniform> obstacles: array<Obstacle, {n}>;\n")
            }
        }
    }
}

/// The module with the `advance` entry point, for worlds of dimension `dim` in `precision`,
/// its obstacles bound as `obstacles`.
pub fn advance_module(dim: Dimension, precision: Precision, obstacles: ObstacleBinding) -> String {
    format!(
        "{}\n{}\n{}\n{FIELD}\n{}{SCENE}\n{ADVANCE}",
        wgsl_prelude(precision),
        precision.source(),
        dim.source(),
        obstacles.declaration()
    )
}

/// The module with the `raster` and `sample` entry points: f32 (Vulkan has no f64 log or
/// exp) and 3-D records, which hold 2-D worlds too; obstacles from storage.
pub fn raster_module() -> String {
    format!(
        "{}\n{F32}\n{DIM3}\n{FIELD}\n{}{SCENE}\n{RASTER}",
        wgsl_prelude(Precision::F32),
        ObstacleBinding::Storage.declaration()
    )
}

/// The module with the `jacobian` entry point, in `precision` (f64 needs no log or exp
/// there), with the 3-D records, which hold 2-D worlds too; obstacles from storage.
pub fn jacobian_module(precision: Precision) -> String {
    format!(
        "{}\n{}\n{DIM3}\n{FIELD}\n{}{SCENE}\n{JACOBIAN}",
        wgsl_prelude(precision),
        precision.source(),
        ObstacleBinding::Storage.declaration()
    )
}
