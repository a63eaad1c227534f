//! navfield's files and figures: reading inputs (worlds, starts, `.npy`), writing outputs
//! atomically, the provenance every output records, the manifests of sweeps and tiles and
//! their merging, and the one drawing layer that renders every figure as PNG, SVG or PDF.
//!
//! Its [`Error`] adds what only files can fail with (a world file that does not parse, a
//! read or write that fails) to the engine's error kinds.

#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod input;
pub mod maps;
pub mod npy;
pub mod output;
pub mod provenance;
pub mod render;
pub mod starts;
pub mod sweep;
pub mod tiles;
pub mod view;

pub use error::{Error, Result};
