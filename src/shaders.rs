//! The WGSL sources, composed into modules: the generated constants, the pure field
//! functions, the scene bindings, then one entry module. Kept apart from the GPU backend so
//! that tests can validate them with naga on any machine.

use crate::consts::wgsl_prelude;

pub const FIELD: &str = include_str!("../shaders/field.wgsl");
pub const SCENE: &str = include_str!("../shaders/scene.wgsl");
pub const ADVANCE: &str = include_str!("../shaders/advance.wgsl");
pub const RASTER: &str = include_str!("../shaders/raster.wgsl");

/// The module with the `advance` entry point.
pub fn advance_module() -> String {
    format!("{}\n{FIELD}\n{SCENE}\n{ADVANCE}", wgsl_prelude())
}

/// The module with the `raster` and `sample` entry points.
pub fn raster_module() -> String {
    format!("{}\n{FIELD}\n{SCENE}\n{RASTER}", wgsl_prelude())
}
