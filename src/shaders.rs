//! The WGSL sources, composed into modules: the generated constants, one precision's scalar
//! type, one dimension's vector type and records, the pure field functions, the scene
//! bindings, then one entry module.
//! Kept apart from the GPU backend so that tests can validate them with naga on any machine.

use crate::consts::wgsl_prelude;

pub const F32: &str = include_str!("../shaders/f32.wgsl");
pub const F64: &str = include_str!("../shaders/f64.wgsl");
pub const FIELD: &str = include_str!("../shaders/field.wgsl");
pub const DIM2: &str = include_str!("../shaders/dim2.wgsl");
pub const DIM3: &str = include_str!("../shaders/dim3.wgsl");
pub const SCENE: &str = include_str!("../shaders/scene.wgsl");
pub const ADVANCE: &str = include_str!("../shaders/advance.wgsl");
pub const RASTER: &str = include_str!("../shaders/raster.wgsl");

/// The dimension a module is built for: which of dim2.wgsl and dim3.wgsl it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dimension {
    Two,
    Three,
}

impl Dimension {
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
    #[default]
    F32,
    F64,
}

impl Precision {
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
    Storage,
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
