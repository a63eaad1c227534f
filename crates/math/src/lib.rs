//! navfield's math: worlds (their format, validation and the paper's conditions), the
//! geometry of ellipsoids, the navigation and curvature-corrected fields in their factored,
//! overflow-free form, the paper's discrete flow, and the Jacobians of the fields.
//!
//! This is the floor every other navfield crate stands on. It does no I/O and starts no
//! threads: a world comes in as TOML text, and everything here is a pure function of its
//! inputs. The f64 flow in [`flow`] is the oracle that every faster path is tested against.

// The math is written as index loops over components on purpose: they spell out the order
// of operations, which the shaders and the fast CPU kernel reproduce.
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod consts;
pub mod error;
pub mod field;
pub mod flow;
pub mod geometry;
pub mod jacobian;
pub mod numbers;
pub mod run_range;
pub mod text;
pub mod world;

pub use error::InputError;
pub use field::{Field, FieldKind, Scene};
pub use flow::{AgentResult, FlowParams, Outcome};
pub use world::{World, WorldError, WorldSpec};
