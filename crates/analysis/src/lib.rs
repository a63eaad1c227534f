//! navfield's analyses: what the flow does over many starts and many values of k, computed
//! on any [`Backend`](navfield_engine::Backend). Basin maps (exact, refined, in tiles) and
//! the stopping rules they use, the equilibria of a field and their types, continuation of
//! the equilibria in k, field evaluation at points, and the paper's Monte Carlo sweeps.
//!
//! Everything here computes in memory; writing the results to files and figures is
//! `navfield-files`' job. The analyses' failures are the engine's kinds (bad input, no GPU, a
//! GPU failure, an interrupt, an internal error), so they share its error type.

#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod attractors;
pub mod basin;
pub mod continuation;
pub mod curves;
pub mod ends;
pub mod entropy;
pub mod equilibria;
pub mod eval;
pub mod refine;
pub mod refinement;
pub mod stops;
pub mod sweep;
pub mod tiles;

pub use navfield_engine::{Error, Result};
