//! The world file exactly as written (docs/guide/src/world-format.md): what TOML reads and
//! writes. Nothing here is checked beyond its type; `validate` turns a spec into a `World`.

use serde::{Deserialize, Serialize};

use crate::field::FieldKind;

/// A whole world file, table by table. Unknown keys are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// An optional label for reports (`World::name` says `unnamed` without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The `[workspace]` table: the ball agents must stay in.
    pub workspace: WorkspaceSpec,
    /// The `[potential]` table: `f0` and its target.
    pub potential: PotentialSpec,
    /// The `[[obstacles]]` entries, in order: their indices are those errors and outcomes use.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
    /// The optional `[run]` table of defaults for the run flags.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<RunSpec>,
}

/// The workspace ball: `beta0(x) = radius^2 - |x - center|^2`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// The centre `c0`; its length (2 or 3) is the world's dimension.
    pub center: Vec<f64>,
    /// The radius `R0`, in world length units; must be positive.
    pub radius: f64,
}

/// The potential `f0(x) = (x - target)^T Q (x - target)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PotentialSpec {
    /// The target `x*`, which must lie in free space.
    pub target: Vec<f64>,
    /// `Q` by rows (key `Q`), symmetric positive definite; the identity when absent.
    #[serde(rename = "Q", default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<Vec<f64>>>,
}

/// One obstacle, either by matrix (`A` and `r`) or by geometry (`semi_axes` and a rotation).
/// Both forms are optional here so that a wrong mix gets a precise message from validation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// The centre `c`, of the world's dimension.
    pub center: Vec<f64>,
    /// By matrix: `A` by rows (key `A`), symmetric positive definite; needs `r`.
    #[serde(rename = "A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// By matrix: the radius `r` in `beta = 1/2 (x-c)^T A (x-c) - 1/2 r^2`; needs `A`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r: Option<f64>,
    /// By geometry: the semi-axes `a_1 .. a_n`, positive, in world length units; then
    /// `r = max_k a_k` and `A = R^T diag(r^2 / a_k^2) R`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub semi_axes: Option<Vec<f64>>,
    /// 2-D: angle of the first semi-axis from the x axis. Default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_deg: Option<f64>,
    /// 3-D: orthonormal rows, the semi-axis directions. Default identity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<Vec<Vec<f64>>>,
}

/// Defaults for the run parameters; command-line flags override them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// `Field::kind`; there is no built-in default, so without it a command asks for `--field`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldKind>,
    /// `Field::outer_barrier`; absent, the field's paper default (`default_outer_barrier`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outer_barrier: Option<bool>,
    /// `Field::k`, positive; no built-in default, so without it a command asks for `--k`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<f64>,
    /// `FlowParams::eta`, the step length in world length units (default 0.01).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<f64>,
    /// `FlowParams::eps`, non-negative (default 1e-4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<f64>,
    /// `FlowParams::max_steps` (default 50 000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u32>,
    /// `FlowParams::tol`, the success radius, positive (default: the run's `eta`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tol: Option<f64>,
    /// `FlowParams::stall`: `false` turns stall detection off (default on).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stall: Option<bool>,
    /// A start position, as the paper's random generator draws one with each world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<Vec<f64>>,
}
