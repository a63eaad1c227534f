//! The paper's random worlds and Monte Carlo sweeps over them: plans, trials run as one
//! batch of many worlds, per-cell statistics and the success plot.

pub mod generator;
pub mod plan;
pub mod plot;
pub mod summary;
pub mod trials;

pub use generator::{PaperWorld, paper_world};
