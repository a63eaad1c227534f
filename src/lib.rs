//! navfield evaluates navigation vector fields for many point agents at once: the
//! Rimon–Koditschek navigation field and the curvature-corrected field of Kumar, Paternain
//! and Ribeiro, "Navigation of a Quadratic Potential with Ellipsoidal Obstacles".
//!
//! The f64 CPU path (`field`, `flow`, `engine::cpu`) is the reference every faster path is
//! tested against.

// The math is written as index loops over components on purpose: they spell out the order
// of operations, which the shaders and the fast CPU kernel reproduce.
#![allow(clippy::needless_range_loop)]

pub mod basin;
pub mod consts;
pub mod continuation;
pub mod engine;
pub mod equilibria;
pub mod error;
pub mod eval;
pub mod field;
pub mod flow;
pub mod geometry;
pub mod input;
pub mod jacobian;
pub mod output;
pub mod provenance;
pub mod refine;
pub mod render;
pub mod shaders;
pub mod starts;
pub mod stops;
pub mod sweep;
pub mod tiles;
pub mod view;
pub mod world;

pub use engine::{
    Agent, Backend, BackendChoice, Batch, Job, cpu::CpuBackend, cpu::CpuKernel, select_backend,
};
pub use error::{Error, Result};
pub use field::{Field, FieldKind, Scene};
pub use flow::{AgentResult, FlowParams, Outcome};
pub use shaders::Precision;
pub use world::{World, WorldError, WorldSpec};
