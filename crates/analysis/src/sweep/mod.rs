//! The paper's random worlds and Monte Carlo sweeps over them: plans, trials run as one
//! batch of many worlds, the critical k per world and per-cell statistics. Their files
//! (manifests, journal, merging, the plot) are `navfield_files::sweep`.

pub mod critical;
pub mod generator;
pub mod plan;
pub mod summary;
pub mod trials;

pub use generator::{PaperWorld, paper_world};
