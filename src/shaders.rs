//! The WGSL sources, composed into modules: the generated constants, one dimension's vector
//! type and records, the pure field functions, the scene bindings, then one entry module.
//! Kept apart from the GPU backend so that tests can validate them with naga on any machine.

use crate::consts::wgsl_prelude;

pub const FIELD: &str = include_str!("../shaders/field.wgsl");
pub const DIM2: &str = include_str!("../shaders/dim2.wgsl");
pub const DIM3: &str = include_str!("../shaders/dim3.wgsl");
pub const SCENE: &str = include_str!("../shaders/scene.wgsl");
pub const ADVANCE: &str = include_str!("../shaders/advance.wgsl");
pub const RASTER: &str = include_str!("../shaders/raster.wgsl");

/// The dimension a module is built for: which of dim2.wgsl and dim3.wgsl it takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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

/// The module with the `advance` entry point, for worlds of dimension `dim`.
pub fn advance_module(dim: Dimension) -> String {
    format!("{}\n{}\n{FIELD}\n{SCENE}\n{ADVANCE}", wgsl_prelude(), dim.source())
}

/// The module with the `raster` and `sample` entry points: 3-D records, which hold 2-D
/// worlds too.
pub fn raster_module() -> String {
    format!("{}\n{DIM3}\n{FIELD}\n{SCENE}\n{RASTER}", wgsl_prelude())
}
