//! The paper's discrete flow (eq. `discrete_new`), its outcomes, and one trajectory on the
//! CPU in f64: the oracle for every faster path.

use serde::{Deserialize, Serialize};

use crate::consts::*;
use crate::field::{Field, Scene, beta_i, beta0, eps_over_p, field_h, normalized_step, pow2};

/// Where a trajectory ends. Codes and names are fixed in docs/guide/src/math.md, "Outcomes".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Outcome {
    /// Reached the target: `|x_t - x*| < tol` (code 0).
    #[serde(rename = "converged")]
    Converged,
    /// Entered an obstacle, `beta_i(x_t) <= 0`; `AgentResult::obstacle` says which (code 1).
    #[serde(rename = "obstacle")]
    Obstacle,
    /// Left the workspace, `beta0(x_t) <= 0` (code 2).
    #[serde(rename = "boundary")]
    Boundary,
    /// Still moving after `max_steps` steps (code 3).
    #[serde(rename = "step-limit")]
    StepLimit,
    /// Trapped at a spurious equilibrium, by the stall detector or within `tol` of a known
    /// one to stop at; the final position is where it stalled (code 4).
    #[serde(rename = "stalled")]
    Stalled,
    /// The start is not in free space; 0 steps taken, never counted as a collision (code 5).
    #[serde(rename = "invalid-start")]
    InvalidStart,
}

impl Outcome {
    /// Every outcome, in code order.
    pub const ALL: [Outcome; 6] = [
        Outcome::Converged,
        Outcome::Obstacle,
        Outcome::Boundary,
        Outcome::StepLimit,
        Outcome::Stalled,
        Outcome::InvalidStart,
    ];

    /// The numeric code stored in arrays, files and shader buffers (`consts::OUTCOME_*`).
    pub fn code(self) -> u32 {
        match self {
            Outcome::Converged => OUTCOME_CONVERGED,
            Outcome::Obstacle => OUTCOME_OBSTACLE,
            Outcome::Boundary => OUTCOME_BOUNDARY,
            Outcome::StepLimit => OUTCOME_STEP_LIMIT,
            Outcome::Stalled => OUTCOME_STALLED,
            Outcome::InvalidStart => OUTCOME_INVALID_START,
        }
    }

    /// The outcome with this code; `None` for a code no outcome has (e.g. a corrupt buffer).
    pub fn from_code(code: u32) -> Option<Outcome> {
        Outcome::ALL.into_iter().find(|o| o.code() == code)
    }

    /// The name used in every file and report (`converged`, `step-limit`, ...); the same as
    /// its serde name and its `Display`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Converged => "converged",
            Outcome::Obstacle => "obstacle",
            Outcome::Boundary => "boundary",
            Outcome::StepLimit => "step-limit",
            Outcome::Stalled => "stalled",
            Outcome::InvalidStart => "invalid-start",
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Outcome {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Outcome::ALL.into_iter().find(|o| o.name() == s).ok_or_else(|| format!("unknown outcome '{s}'"))
    }
}

/// Parameters of the discrete flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowParams {
    /// The step length `eta` in world length units: every step moves the agent by just under
    /// `eta` (`eta |h| / (|h| + eps / P)`). Finite and positive.
    pub eta: f64,
    /// The normalization constant `eps` of `g / (|g| + eps)`, in units of `|g|`; finite and
    /// non-negative (0 gives steps of exactly `eta`).
    pub eps: f64,
    /// The step budget: an agent still moving at step `max_steps` ends as `StepLimit`.
    pub max_steps: u32,
    /// Success radius around the target, in world length units (default `eta`).
    pub tol: f64,
    /// Stop agents trapped at a spurious equilibrium early, as `stalled`.
    pub stall: bool,
}

impl Default for FlowParams {
    fn default() -> Self {
        FlowParams {
            eta: DEFAULT_ETA,
            eps: DEFAULT_EPS,
            max_steps: DEFAULT_MAX_STEPS,
            tol: DEFAULT_ETA,
            stall: true,
        }
    }
}

impl FlowParams {
    /// A description of the first bad value, if any.
    pub fn problem(&self) -> Option<String> {
        let positive = [("eta", self.eta), ("tol", self.tol)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Some(format!("{name} must be a positive number, found {v}"));
            }
        }
        if !(self.eps.is_finite() && self.eps >= 0.0) {
            return Some(format!("eps must be a non-negative number, found {}", self.eps));
        }
        None
    }
}

/// How one agent's flow ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentResult {
    /// How the flow ended.
    pub outcome: Outcome,
    /// Steps taken (the `t` at which the outcome was decided).
    pub steps: u32,
    /// The obstacle entered, for `Outcome::Obstacle`.
    pub obstacle: Option<u32>,
    /// Final position, padded to 3-D.
    pub position: [f64; 3],
}

/// The success radius as the outcome test compares it: `|x - x*| < tol` as
/// `|scale (x - x*)|^2 < (scale tol)^2`, squared so that no step takes a square root, with
/// `scale` the power of two that brings `scale tol` into `[1, 2)`. Scaling by a power of two
/// is exact, so this is the plain squared test wherever that one neither underflows nor
/// overflows (every ordinary tol), and it stays right where it would: `tol^2` is 0 below
/// about 1e-162 and infinite above about 1e154.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// The power of two `scale` applied to both sides of the test: exact, a normal power.
    pub scale: f64,
    /// `(scale tol)^2`, in `[1, 4)` for every normal tol.
    pub scaled_sq: f64,
}

/// The job's `Tolerance`: a per-job constant, computed once, not per step.
pub fn tolerance(tol: f64) -> Tolerance {
    // tol's binary exponent (-1023 for a subnormal, whose scaled value then lies below 1 but
    // far from underflowing when squared), negated and kept to normal powers of two.
    let exponent = ((tol.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let scale = pow2((-exponent).clamp(-1022, 1023));
    let scaled = tol * scale;
    Tolerance { scale, scaled_sq: scaled * scaled }
}

/// The outcome test at one position, in the order of docs/guide/src/math.md, "The discrete
/// flow": converged, boundary, obstacle (the first one entered). `None` while the agent is in
/// free space and away from the target.
pub fn outcome_at<const N: usize>(
    x: &[f64; N],
    scene: &Scene,
    tol: Tolerance,
) -> Option<(Outcome, Option<u32>)> {
    let mut r2 = 0.0;
    for d in 0..N {
        let v = (x[d] - scene.target[d]) * tol.scale;
        r2 += v * v;
    }
    if r2 < tol.scaled_sq {
        return Some((Outcome::Converged, None));
    }
    if beta0(x, scene) <= 0.0 {
        return Some((Outcome::Boundary, None));
    }
    for (i, ob) in scene.obstacles.iter().enumerate() {
        if beta_i(x, ob) <= 0.0 {
            return Some((Outcome::Obstacle, Some(i as u32)));
        }
    }
    None
}

/// Whether `x` lies within the radius `tol` of one of `points`, known stable spurious
/// equilibria (padded to 3-D): the target's test of `outcome_at`, `|x - p| < tol` in the same
/// scaled squares, for each point in turn. An extension off the paper's path
/// (`--stop-at-equilibria`, `stops`), asked only where `may_stop` allows, with
/// `stop_tolerance`'s radius.
pub fn at_known_equilibrium<const N: usize>(x: &[f64; N], points: &[[f64; 3]], tol: Tolerance) -> bool {
    points.iter().any(|p| {
        let mut r2 = 0.0;
        for d in 0..N {
            let v = (x[d] - p[d]) * tol.scale;
            r2 += v * v;
        }
        r2 < tol.scaled_sq
    })
}

/// The radius of a stop at a known equilibrium: the job's `tol`, but never beyond the stall
/// detector's own radius `STALL_RADIUS_ETAS * eta`, so that a stop needs the agent about the
/// point, not merely near it.
pub fn stop_tolerance(params: &FlowParams) -> Tolerance {
    tolerance(params.tol.min(STALL_RADIUS_ETAS * params.eta))
}

/// Whether a stop at a known equilibrium may end an agent at step `t`, given its stall
/// detector's count of quiet windows after `stall_update` at `t`. A stop only shortens the
/// stall detector's wait, so that it never changes an outcome: it is asked at a stall
/// checkpoint, once the agent has stayed within `STALL_RADIUS_ETAS * eta` of its anchor for a
/// whole window (the detector's evidence has begun), and only where the detector, were the
/// agent to stay so, would call it `stalled` before the step limit ends it.
pub fn may_stop(quiet_windows: u32, t: u32, max_steps: u32) -> bool {
    // t + (windows left) * STALL_WINDOW < max_steps, without overflow.
    let wait = STALL_WINDOWS.saturating_sub(quiet_windows) * STALL_WINDOW;
    t > 0 && t.is_multiple_of(STALL_WINDOW) && quiet_windows >= 1 && t < max_steps && max_steps - t > wait
}

/// True when `x` lies in the free space (strictly inside the workspace, outside every obstacle).
pub fn in_free_space<const N: usize>(x: &[f64; N], scene: &Scene) -> bool {
    beta0(x, scene) > 0.0 && scene.obstacles.iter().all(|ob| beta_i(x, ob) > 0.0)
}

/// Stall detection's memory: an anchor position and how many windows in a row the agent
/// stayed near it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StallState<const N: usize> {
    /// The position at the last window that moved the anchor (at first, the start).
    pub anchor: [f64; N],
    /// Consecutive windows that ended within `STALL_RADIUS_ETAS * eta` of `anchor`.
    pub quiet_windows: u32,
}

/// Stall detection, called before step `t` is taken: every `STALL_WINDOW` steps the position
/// is compared with the anchor; an agent that stays within `STALL_RADIUS_ETAS * eta` of it for
/// `STALL_WINDOWS` windows in a row is oscillating in place (returns true). Any excursion
/// moves the anchor, so slow but steady progress never counts as a stall.
pub fn stall_update<const N: usize>(s: &mut StallState<N>, t: u32, x: &[f64; N], eta: f64) -> bool {
    if t == 0 || !t.is_multiple_of(STALL_WINDOW) {
        return false;
    }
    let mut r2 = 0.0;
    for d in 0..N {
        let v = x[d] - s.anchor[d];
        r2 += v * v;
    }
    let radius = STALL_RADIUS_ETAS * eta;
    if r2 < radius * radius {
        s.quiet_windows += 1;
    } else {
        s.anchor = *x;
        s.quiet_windows = 0;
    }
    s.quiet_windows >= STALL_WINDOWS
}

/// Runs one agent from `start` to its outcome. `visit(t, x)` sees every position the flow
/// passes through, the start and the final position included.
pub fn run_agent_with<const N: usize>(
    scene: &Scene,
    field: &Field,
    params: &FlowParams,
    start: [f64; N],
    visit: impl FnMut(u32, &[f64; N]),
) -> AgentResult {
    run_agent_stopping_with(scene, field, params, &[], start, visit)
}

/// `run_agent_with`, stopping as `stalled` where the stall detector's wait has begun about one
/// of `stops` (`may_stop`, then `at_known_equilibrium` with `stop_tolerance`; none: the
/// paper's flow). The test follows the stall detector's update at each checkpoint.
pub fn run_agent_stopping_with<const N: usize>(
    scene: &Scene,
    field: &Field,
    params: &FlowParams,
    stops: &[[f64; 3]],
    start: [f64; N],
    mut visit: impl FnMut(u32, &[f64; N]),
) -> AgentResult {
    let finish = |outcome, steps, obstacle, x: &[f64; N]| {
        let mut position = [0.0; 3];
        position[..N].copy_from_slice(x);
        AgentResult { outcome, steps, obstacle, position }
    };
    let mut x = start;
    visit(0, &x);
    if !in_free_space(&x, scene) {
        return finish(Outcome::InvalidStart, 0, None, &x);
    }
    let mut stall = StallState { anchor: x, quiet_windows: 0 };
    let tol = tolerance(params.tol);
    let stop_tol = stop_tolerance(params);
    let mut t = 0u32;
    loop {
        if let Some((outcome, obstacle)) = outcome_at(&x, scene, tol) {
            return finish(outcome, t, obstacle, &x);
        }
        if t == params.max_steps {
            return finish(Outcome::StepLimit, t, None, &x);
        }
        if params.stall && stall_update(&mut stall, t, &x, params.eta) {
            return finish(Outcome::Stalled, t, None, &x);
        }
        if !stops.is_empty()
            && may_stop(stall.quiet_windows, t, params.max_steps)
            && at_known_equilibrium(&x, stops, stop_tol)
        {
            return finish(Outcome::Stalled, t, None, &x);
        }
        let (h, inv_p) = field_h(&x, scene, field);
        x = normalized_step(&x, &h, eps_over_p(params.eps, inv_p), params.eta);
        t += 1;
        visit(t, &x);
    }
}

/// Runs one agent from `start` to its outcome.
pub fn run_agent<const N: usize>(
    scene: &Scene,
    field: &Field,
    params: &FlowParams,
    start: [f64; N],
) -> AgentResult {
    run_agent_with(scene, field, params, start, |_, _| {})
}

/// Positions along a path with the step at which each was reached, padded to 3-D.
pub type TracedPath = Vec<(u32, [f64; 3])>;

/// One agent's path, every `every`-th position (the start and the end always), padded to
/// 3-D, with its result.
pub fn trace_agent(
    scene: &Scene,
    field: &Field,
    params: &FlowParams,
    start: [f64; 3],
    every: u32,
) -> (TracedPath, AgentResult) {
    trace_agent_stopping(scene, field, params, &[], start, every)
}

/// `trace_agent`, stopping at `stops` as `run_agent_stopping_with` does.
pub fn trace_agent_stopping(
    scene: &Scene,
    field: &Field,
    params: &FlowParams,
    stops: &[[f64; 3]],
    start: [f64; 3],
    every: u32,
) -> (TracedPath, AgentResult) {
    let mut path = Vec::new();
    let every = every.max(1);
    let mut keep = |t: u32, x: &[f64]| {
        if t.is_multiple_of(every) {
            let mut p = [0.0; 3];
            p[..x.len()].copy_from_slice(x);
            path.push((t, p));
        }
    };
    let result = match scene.dim {
        2 => {
            run_agent_stopping_with::<2>(scene, field, params, stops, [start[0], start[1]], |t, x| keep(t, x))
        }
        _ => run_agent_stopping_with::<3>(scene, field, params, stops, start, |t, x| keep(t, x)),
    };
    if path.last().is_none_or(|(t, _)| *t != result.steps) {
        path.push((result.steps, result.position));
    }
    (path, result)
}
