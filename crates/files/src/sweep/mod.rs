//! The files of a sweep: the manifests that say what made each file, the journal that makes
//! a sweep resumable, reading and writing trials and summaries, merging shards, and the
//! success plot.

pub mod files;
pub mod journal;
pub mod manifest;
pub mod merge;
pub mod plot;
