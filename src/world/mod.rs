//! Worlds: a spherical workspace, a quadratic potential and ellipsoidal obstacles, read from
//! and written to TOML (DESIGN.md §2) and validated in full before anything runs.

pub mod embedded;
mod parse;
mod run;
mod spec;
mod validate;

pub(crate) use validate::obstacle as obstacle_from_spec;

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

pub use parse::parse_spec;
pub use spec::{ObstacleSpec, PotentialSpec, RunSpec, WorkspaceSpec, WorldSpec};

use crate::error::{Error, Result};
use crate::geometry::{Ellipsoid, symmetric_eigenvalues};

/// Why a world was refused. `what` names the offending item, e.g. `obstacle 2: A`.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum WorldError {
    /// The file does not parse as a world; `table` names where, e.g. `[[obstacles]] 2`.
    #[error("line {line}, column {column}: {}{message}", table.as_ref().map(|t| format!("{t}: ")).unwrap_or_default())]
    Syntax { line: usize, column: usize, table: Option<String>, message: String },
    #[error("{what}: the dimension must be 2 or 3, found {found}")]
    BadDimension { what: String, found: usize },
    #[error("{what}: expected {expected} numbers, found {found}")]
    DimensionMismatch { what: String, expected: usize, found: usize },
    #[error("{what}: {value} is not a finite number")]
    NonFinite { what: String, value: f64 },
    #[error("{what} is not symmetric")]
    NotSymmetric { what: String },
    #[error("{what} is not positive definite (smallest eigenvalue {min_eigenvalue:?})")]
    NotPositiveDefinite { what: String, min_eigenvalue: f64 },
    #[error("{what} must be positive, found {value}")]
    NotPositive { what: String, value: f64 },
    #[error("{what}: {message}")]
    BadShape { what: String, message: String },
    #[error(
        "obstacles {first} and {second} overlap (Perram-Wertheim contact value {contact:.9} is not above 1)"
    )]
    Overlap { first: usize, second: usize, contact: f64 },
    #[error(
        "obstacle {index}: reaches {reach} from the workspace centre, not inside the workspace radius {radius}"
    )]
    OutsideWorkspace { index: usize, reach: f64, radius: f64 },
    #[error("potential.target is not in free space: {reason}")]
    TargetNotFree { reason: String },
    /// A quantity derived from the written numbers is out of f64's useful range (README,
    /// "World files"); `rule` says what it must be.
    #[error("{what}: {quantity} is {value:e}, not {rule}")]
    Extreme { what: String, quantity: String, value: f64, rule: &'static str },
    #[error("[run] {what}: {message}")]
    Run { what: String, message: String },
}

/// A validated world. Its spec is kept as written, so writing it back loses nothing.
#[derive(Clone, Debug)]
pub struct World {
    spec: WorldSpec,
    pub dim: usize,
    pub center0: DVector<f64>,
    pub radius0: f64,
    pub target: DVector<f64>,
    pub q: DMatrix<f64>,
    pub obstacles: Vec<Obstacle>,
}

/// One obstacle `beta(x) = 1/2 (x - c)^T A (x - c) - 1/2 r^2`, whatever form it was given in.
#[derive(Clone, Debug)]
pub struct Obstacle {
    pub center: DVector<f64>,
    pub a: DMatrix<f64>,
    pub r: f64,
}

impl Obstacle {
    /// The obstacle as the ellipsoid `(x - c)^T (A / r^2) (x - c) <= 1`.
    pub fn ellipsoid(&self) -> Ellipsoid {
        Ellipsoid::new(self.center.clone(), &self.a / (self.r * self.r))
    }

    pub fn beta(&self, x: &DVector<f64>) -> f64 {
        let d = x - &self.center;
        0.5 * d.dot(&(&self.a * &d)) - 0.5 * self.r * self.r
    }
}

impl World {
    /// Validates a spec; `Err` says what is wrong, naming the obstacle.
    pub fn from_spec(spec: WorldSpec) -> Result<World, WorldError> {
        validate::validate(spec)
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str) -> Result<World, WorldError> {
        World::from_spec(parse_spec(text)?)
    }

    /// Reads, parses and validates a world file; errors name the file.
    pub fn load(path: &Path) -> Result<World> {
        let file = path.display().to_string();
        let text = crate::input::read_text(path)?;
        World::from_toml(&text).map_err(|error| Error::World { file, error })
    }

    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    pub fn name(&self) -> &str {
        self.spec.name.as_deref().unwrap_or("unnamed")
    }

    pub fn run_defaults(&self) -> RunSpec {
        self.spec.run.clone().unwrap_or_default()
    }

    pub fn to_toml(&self) -> String {
        spec_to_toml(&self.spec)
    }

    pub fn beta0(&self, x: &DVector<f64>) -> f64 {
        self.radius0 * self.radius0 - (x - &self.center0).norm_squared()
    }

    /// Why `x` is not in free space, or `None` when it is.
    pub fn not_free_reason(&self, x: &DVector<f64>) -> Option<String> {
        if self.beta0(x) <= 0.0 {
            return Some("outside the workspace".into());
        }
        self.obstacles.iter().position(|o| o.beta(x) <= 0.0).map(|i| format!("inside obstacle {i}"))
    }

    pub fn is_free(&self, x: &DVector<f64>) -> bool {
        self.not_free_reason(x).is_none()
    }

    /// The paper's sufficient condition (eq. `condition`, from Paternain et al., Theorem 3)
    /// for the navigation function, at obstacle `i`.
    pub fn condition(&self, i: usize) -> Condition {
        let o = &self.obstacles[i];
        let lam = symmetric_eigenvalues(&self.q);
        let mu = symmetric_eigenvalues(&o.a);
        let (mu_min, mu_max) = (mu[0], mu[mu.len() - 1]);
        let distance = (&o.center - &self.target).norm();
        let lhs = (lam[lam.len() - 1] / lam[0]) * (mu_max / mu_min);
        let rhs = 1.0 + distance / (o.r * mu_max);
        Condition { mu_min, mu_max, distance, lhs, rhs, holds: lhs < rhs }
    }
}

/// Both sides of `(lambda_max / lambda_min)(mu_max / mu_min) < 1 + d_i / (r_i mu_max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Condition {
    pub mu_min: f64,
    pub mu_max: f64,
    /// `d_i`, the distance from the obstacle's centre to the target.
    pub distance: f64,
    pub lhs: f64,
    pub rhs: f64,
    pub holds: bool,
}

pub fn spec_to_toml(spec: &WorldSpec) -> String {
    toml::to_string(spec).expect("a world spec always serializes")
}
