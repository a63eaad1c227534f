//! The range rule for a run (docs/guide/src/world-format.md, "The range rule"): what a
//! valid world's numbers leave room for in `k`, `eta` and `tol`. A world's own range is
//! checked once when it is read (`world::validate`); these rules join it to a run's
//! parameters, so the engines and analyses check them where a world meets a field or a flow.

use crate::consts::{K_WEIGHT_EXP, MIN_STEP_ULPS};
use crate::field::{Field, Scene, norm, pow2};
use crate::flow::FlowParams;
use crate::numbers::fmt;

/// An upper bound of `f0` over the workspace ball: `lambda_max(Q) (|x* - c0| + R0)^2`, with
/// `lambda_max` bounded by the largest absolute row sum of `Q` (Gershgorin), which is at
/// most `n` times it and costs no eigen-decomposition per world of a sweep.
pub fn f0_bound(scene: &Scene) -> f64 {
    let n = scene.dim;
    let lambda =
        scene.q[..n].iter().map(|row| row[..n].iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
    let d: [f64; 3] = std::array::from_fn(|i| scene.target[i] - scene.center0[i]);
    let reach = norm(&d) + scene.radius0_sq.sqrt();
    lambda * reach * reach
}

/// The largest coordinate magnitude of a point of the workspace ball, `max_d |c0_d| + R0`:
/// where the spacing of f64 values is widest.
pub fn largest_coordinate(scene: &Scene) -> f64 {
    scene.center0[..scene.dim].iter().fold(0.0f64, |m, c| m.max(c.abs())) + scene.radius0_sq.sqrt()
}

/// The arithmetic a range rule for `k` answers for: its smallest normal number and the
/// power of two the repulsion's weight must stay below.
pub struct Arithmetic {
    /// Named in messages: "f64", "the GPU's f32".
    pub name: &'static str,
    /// The smallest normal number.
    pub least_normal: f64,
    /// `f0 / k` must stay below `2^weight_exp` over the workspace.
    pub weight_exp: i32,
}

/// The CPU paths' f64.
pub const F64: Arithmetic =
    Arithmetic { name: "f64", least_normal: f64::MIN_POSITIVE, weight_exp: K_WEIGHT_EXP };

/// Why `field.k` is out of range for the world in f64, or `None`: [`k_problem_in`] for
/// [`F64`].
pub fn k_problem(scene: &Scene, field: &Field) -> Option<String> {
    k_problem_in(scene, field, &F64)
}

/// Why `field.k` is out of range for the world in `arithmetic`, or `None`. `k` must be a
/// normal positive number, and the repulsion's weight `f0 / k` must stay below
/// `2^weight_exp` over the workspace: then `h = attraction + (f0 / k) repulsion` stays finite
/// wherever the repulsion's terms leave the rest of the range (in f64, `2^223`: all but a
/// sliver at an obstacle's surface), so `|h|` and its direction are numbers. A smaller `k`
/// gave a zero direction, NaN positions and Newton steps that overflow.
pub fn k_problem_in(scene: &Scene, field: &Field, arithmetic: &Arithmetic) -> Option<String> {
    let k = field.k;
    if !(k.is_finite() && k > 0.0) {
        return Some(format!("k must be a positive number, found {}", fmt(k)));
    }
    let name = arithmetic.name;
    if k < arithmetic.least_normal {
        return Some(format!(
            "k = {} is below the normal range of {name}: k must be at least {:.3e}",
            fmt(k),
            arithmetic.least_normal
        ));
    }
    let bound = f0_bound(scene);
    let weight = bound / k;
    let limit = pow2(arithmetic.weight_exp);
    (weight >= limit).then(|| {
        format!(
            "k = {} is too small for this world in {name}: the repulsion's weight f0 / k reaches {:.3e} over the workspace, beyond the range rule's {:.3e} (2^{}); take k of at least {:.3e}",
            fmt(k),
            weight,
            limit,
            arithmetic.weight_exp,
            bound / limit
        )
    })
}

/// Why the flow's `eta` or `tol` cannot be resolved in the world's coordinates, or `None`:
/// `eta` must be at least `MIN_STEP_ULPS` spacings of f64 at the workspace's largest
/// coordinate, where a step may be taken, and `tol` as many at the target's largest
/// coordinate, where the convergence test measures it. Below that a step rounds to a coarse
/// lattice (at 1e15 the spacing is 0.125, above the default eta of 0.01, and every step
/// rounds away), and the flow shows rounding, not the field. A target at the origin resolves
/// any tol: near it the steps shrink with `|h|`.
pub fn step_problem(scene: &Scene, flow: &FlowParams) -> Option<String> {
    let target = scene.target[..scene.dim].iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let checks = [
        ("eta", flow.eta, largest_coordinate(scene), "the workspace's largest coordinate"),
        ("tol", flow.tol, target, "the target's largest coordinate"),
    ];
    checks.into_iter().find_map(|(name, v, at, where_)| {
        let least = MIN_STEP_ULPS * (at.next_up() - at);
        // At the origin there is no lattice to round to: f64 is densest there.
        (at > 0.0 && v < least).then(|| {
            format!(
                "{name} = {} is below {MIN_STEP_ULPS} spacings of f64 ({}) at {where_} {}: positions there round to that lattice; move the world nearer the origin or raise {name}",
                fmt(v),
                fmt(least),
                fmt(at)
            )
        })
    })
}
