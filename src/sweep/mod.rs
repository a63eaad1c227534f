//! The paper's random worlds, and (later) Monte Carlo sweeps over them.

pub mod generator;

pub use generator::{PaperWorld, paper_world};
