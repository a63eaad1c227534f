//! navfield's tests in one binary: the library's reference math and the command line.

mod cli;
mod common;
mod determinism;
mod field;
mod flow;
mod geometry;
#[cfg(feature = "gpu")]
mod gpu;
mod lanes;
mod pictures;
mod shaders;
mod sweep;
mod trust;
mod worlds;
