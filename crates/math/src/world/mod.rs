//! Worlds: a spherical workspace, a quadratic potential and ellipsoidal obstacles, read from
//! and written to TOML (docs/guide/src/world-format.md) and validated in full before anything runs.

pub mod embedded;
mod parse;
mod run;
mod spec;
mod validate;

pub use validate::obstacle as obstacle_from_spec;

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

pub use parse::parse_spec;
pub use spec::{ObstacleSpec, PotentialSpec, RunSpec, WorkspaceSpec, WorldSpec};

use crate::geometry::{Ellipsoid, symmetric_eigenvalues};

/// Why a world was refused. `what` names the offending item, e.g. `obstacle 2: A`.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum WorldError {
    /// The file does not parse as a world; `table` names where, e.g. `[[obstacles]] 2`.
    #[error("line {line}, column {column}: {}{message}", table.as_ref().map(|t| format!("{t}: ")).unwrap_or_default())]
    Syntax {
        /// 1-based line of the error in the text; 0 where TOML gives no position.
        line: usize,
        /// 1-based column, in characters; 0 where TOML gives no position.
        column: usize,
        /// The table the error lies in (`[workspace]`, `[[obstacles]] 2`, `top level`), for a
        /// type error inside the document; `None` for text that is not TOML at all.
        table: Option<String>,
        /// What is wrong, naming the key, with a hint for the common slips.
        message: String,
    },
    /// `workspace.center` has a length other than 2 or 3: it sets the world's dimension.
    #[error("{what}: the dimension must be 2 or 3, found {found}")]
    BadDimension {
        /// The item, `workspace.center`.
        what: String,
        /// The length found.
        found: usize,
    },
    /// A vector, or a matrix's rows, of the wrong length for the world's dimension.
    #[error("{what}: expected {expected} numbers, found {found}")]
    DimensionMismatch {
        /// The item, e.g. `obstacle 2: center` or `potential.Q (rows)`.
        what: String,
        /// The world's dimension.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A written number is NaN or infinite.
    #[error("{what}: {value} is not a finite number")]
    NonFinite {
        /// The item holding it.
        what: String,
        /// The number.
        value: f64,
    },
    /// A matrix (`Q` or an obstacle's `A`) differs from its transpose by more than the
    /// rounding of written digits (1e-12 of its largest entry).
    #[error("{what} is not symmetric")]
    NotSymmetric {
        /// The matrix, e.g. `obstacle 0: A`.
        what: String,
    },
    /// A symmetric matrix that is not positive definite, tested scale-free (on the matrix
    /// divided by its largest entry).
    #[error("{what} is not positive definite (smallest eigenvalue {min_eigenvalue:?})")]
    NotPositiveDefinite {
        /// The matrix, e.g. `potential.Q`.
        what: String,
        /// Its smallest eigenvalue at the matrix's own scale (NaN where the solver failed).
        min_eigenvalue: f64,
    },
    /// A radius or semi-axis that is zero or negative.
    #[error("{what} must be positive, found {value}")]
    NotPositive {
        /// The item, e.g. `workspace.radius`.
        what: String,
        /// The value found.
        value: f64,
    },
    /// An obstacle given in a wrong mix of forms (both `A`/`r` and semi-axes, neither, a
    /// rotation of the other dimension's kind) or with rotation rows that are not orthonormal.
    #[error("{what}: {message}")]
    BadShape {
        /// The obstacle, e.g. `obstacle 3`.
        what: String,
        /// What is wrong with its form.
        message: String,
    },
    /// Two obstacles share a point, by the exact Perram–Wertheim test (touching counts).
    #[error(
        "obstacles {first} and {second} overlap (Perram-Wertheim contact value {contact:.9} is not above 1)"
    )]
    Overlap {
        /// The lower index of the pair (0-based): the first overlapping pair in
        /// lexicographic order.
        first: usize,
        /// The higher index.
        second: usize,
        /// The Perram–Wertheim contact value, at most 1 (NaN where a shape cannot be inverted).
        contact: f64,
    },
    /// An obstacle is not strictly inside the workspace ball.
    #[error(
        "obstacle {index}: reaches {reach} from the workspace centre, not inside the workspace radius {radius}"
    )]
    OutsideWorkspace {
        /// The obstacle index (0-based).
        index: usize,
        /// The largest distance from the workspace centre to a point of the obstacle (NaN
        /// where it could not be computed).
        reach: f64,
        /// The workspace radius `R0`.
        radius: f64,
    },
    /// The target lies outside the workspace or inside an obstacle.
    #[error("potential.target is not in free space: {reason}")]
    TargetNotFree {
        /// Where it lies, e.g. `inside obstacle 1`.
        reason: String,
    },
    /// A quantity derived from the written numbers is out of f64's useful range (guide,
    /// docs/guide/src/world-format.md); `rule` says what it must be.
    #[error("{what}: {quantity} is {value:e}, not {rule}")]
    Extreme {
        /// The item, e.g. `obstacle 0` or `workspace`.
        what: String,
        /// The derived quantity, e.g. `the largest beta_i over the workspace`.
        quantity: String,
        /// Its value.
        value: f64,
        /// What it must be: finite, or a normal positive f64.
        rule: &'static str,
    },
    /// A bad entry of the `[run]` table: a `k`, `eta` or `tol` that is not positive, an
    /// `eps` that is negative, a `start` of the wrong dimension or not in free space.
    #[error("[run] {what}: {message}")]
    Run {
        /// The key, e.g. `start`.
        what: String,
        /// What is wrong with it.
        message: String,
    },
}

/// A validated world. Its spec is kept as written, so writing it back loses nothing.
#[derive(Clone, Debug)]
pub struct World {
    spec: WorldSpec,
    /// The dimension n, 2 or 3; every vector below has n components.
    pub dim: usize,
    /// The workspace centre `c0`.
    pub center0: DVector<f64>,
    /// The workspace radius `R0`, in world length units.
    pub radius0: f64,
    /// The target `x*`, in free space.
    pub target: DVector<f64>,
    /// The potential's `Q`, symmetric positive definite (the identity when not written).
    pub q: DMatrix<f64>,
    /// The obstacles in file order, pairwise disjoint and strictly inside the workspace.
    pub obstacles: Vec<Obstacle>,
}

/// One obstacle `beta(x) = 1/2 (x - c)^T A (x - c) - 1/2 r^2`, whatever form it was given in.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// The centre `c`.
    pub center: DVector<f64>,
    /// `A`, symmetric positive definite (made exactly symmetric by validation); for an
    /// obstacle given by semi-axes, `R^T diag(r^2 / a_k^2) R`.
    pub a: DMatrix<f64>,
    /// The radius `r`, positive (the largest semi-axis for an obstacle given by semi-axes).
    pub r: f64,
}

impl Obstacle {
    /// The obstacle as the ellipsoid `(x - c)^T (A / r^2) (x - c) <= 1`.
    pub fn ellipsoid(&self) -> Ellipsoid {
        Ellipsoid::new(self.center.clone(), &self.a / (self.r * self.r))
    }

    /// `beta(x)`: at most 0 inside the obstacle, positive outside.
    pub fn beta(&self, x: &DVector<f64>) -> f64 {
        let d = x - &self.center;
        // Halved before the sum, not after: the range rule bounds the half (world-format.md),
        // and the whole may overflow where the half does not.
        (0.5 * &d).dot(&(&self.a * &d)) - 0.5 * self.r * self.r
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

    /// The spec the world was validated from, exactly as written.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The world's `name`, or `unnamed`.
    pub fn name(&self) -> &str {
        self.spec.name.as_deref().unwrap_or("unnamed")
    }

    /// The `[run]` table, or an empty one: the defaults `RunSpec::resolve` starts from.
    pub fn run_defaults(&self) -> RunSpec {
        self.spec.run.clone().unwrap_or_default()
    }

    /// The world as TOML, from its spec as written (`spec_to_toml`).
    pub fn to_toml(&self) -> String {
        spec_to_toml(&self.spec)
    }

    /// `beta0(x) = R0^2 - |x - c0|^2`, positive inside the workspace.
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

    /// True when `x` is in free space: inside the workspace and outside every obstacle.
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
    /// The smallest eigenvalue of the obstacle's `A_i`.
    pub mu_min: f64,
    /// The largest eigenvalue of `A_i`.
    pub mu_max: f64,
    /// `d_i`, the distance from the obstacle's centre to the target.
    pub distance: f64,
    /// The left side, `(lambda_max / lambda_min)(mu_max / mu_min)`, with `lambda` those of `Q`.
    pub lhs: f64,
    /// The right side, `1 + d_i / (r_i mu_max)`.
    pub rhs: f64,
    /// `lhs < rhs`: the sufficient condition holds. Where it fails, the navigation field may
    /// (not must) have a spurious minimum on the far side of the obstacle.
    pub holds: bool,
}

/// A spec as TOML text in the world format, which `parse_spec` reads back.
pub fn spec_to_toml(spec: &WorldSpec) -> String {
    toml::to_string(spec).expect("a world spec always serializes")
}
