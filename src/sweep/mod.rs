//! The paper's random worlds and Monte Carlo sweeps over them: plans, trials run as one
//! batch of many worlds, the journal that makes them resumable, the manifests that say what
//! made each file, merging shards, the critical k per world, per-cell statistics and the success plot.

pub mod critical;
pub mod files;
pub mod generator;
pub mod journal;
pub mod manifest;
pub mod merge;
pub mod plan;
pub mod plot;
pub mod summary;
pub mod trials;

pub use generator::{PaperWorld, paper_world};
