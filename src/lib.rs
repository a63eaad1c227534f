//! navfield evaluates navigation vector fields for many point agents at once: the
//! Rimon–Koditschek navigation field and the curvature-corrected field of Kumar, Paternain
//! and Ribeiro, "Navigation of a Quadratic Potential with Ellipsoidal Obstacles".
//!
//! This crate is the front end (the `navfield` binary) and re-exports the layers, each a
//! crate of its own, under one name (ARCHITECTURE.md):
//! - [`navfield_math`]: worlds, geometry, the fields, the flow, the Jacobians;
//! - [`navfield_engine`]: the `Backend` trait, the scalar, SIMD and GPU backends, the shaders;
//! - [`navfield_analysis`]: basin maps, equilibria, continuation, eval, sweeps;
//! - [`navfield_files`]: input, output, provenance, manifests, figures.
//!
//! The f64 CPU path (`field`, `flow`, `engine::cpu`) is the reference every faster path is
//! tested against.

pub use navfield_analysis::{
    attractors, basin, continuation, ends, entropy, equilibria, eval, refine, refinement, stops,
};
pub use navfield_engine as engine;
pub use navfield_engine::shaders;
pub use navfield_files::{error, input, maps, npy, output, provenance, render, starts, view};
pub use navfield_math::{consts, field, flow, geometry, jacobian, numbers, run_range, text, world};

/// The paper's random worlds and Monte Carlo sweeps: the computations
/// (`navfield_analysis::sweep`) and their files (`navfield_files::sweep`).
pub mod sweep {
    pub use navfield_analysis::sweep::*;
    pub use navfield_files::sweep::*;
}

/// Basin maps in tiles: a band's computation (`navfield_analysis::tiles`) and its files and
/// merge (`navfield_files::tiles`).
pub mod tiles {
    pub use navfield_analysis::tiles::*;
    pub use navfield_files::tiles::*;
}

pub use engine::{
    Agent, Backend, BackendChoice, Batch, Grid, Job, cpu::CpuBackend, cpu::CpuKernel, select_backend,
};
pub use error::{Error, Result};
pub use field::{Field, FieldKind, Scene};
pub use flow::{AgentResult, FlowParams, Outcome};
pub use shaders::Precision;
pub use world::{World, WorldError, WorldSpec};
