//! Extreme numbers: a world whose derived quantities (A, r^2, A / r^2, the largest beta_i
//! and f0 over the workspace, R0^2) leave f64's range is refused, saying which; one that
//! only looks extreme (A and r^2 scaled together) is accepted and flows like its unscaled
//! twin.

use navfield::flow::run_agent;
use navfield::{Field, FieldKind, FlowParams, Outcome, Scene, World, WorldError};

/// A world centred at the origin with the target there, `q` a `Q = ...` line or empty.
fn world(dim: usize, radius: &str, q: &str, obstacles: &[&str]) -> String {
    let zeros = vec!["0.0"; dim].join(", ");
    let mut s =
        format!("[workspace]\ncenter = [{zeros}]\nradius = {radius}\n[potential]\ntarget = [{zeros}]\n{q}\n");
    for o in obstacles {
        s += &format!("[[obstacles]]\n{o}\n");
    }
    s
}

#[test]
fn worlds_out_of_range_are_refused_naming_the_quantity() {
    // (case, world, the item named, the quantity named)
    let cases: Vec<(&str, String, &str, &str)> = vec![
        (
            "semi-axes ratio 1.5e308",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nsemi_axes = [1e-308, 1.5]"]),
            "obstacle 0: A",
            "(r / a_k)^2",
        ),
        (
            "semi-axes ratio, 3-D",
            world(3, "20.0", "", &["center = [8.0, 0.0, 0.0]\nsemi_axes = [2.0, 1e-170, 1.0]"]),
            "obstacle 0: A",
            "(r / a_k)^2",
        ),
        (
            "tiny semi-axes",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nsemi_axes = [1e-200, 1e-200]"]),
            "obstacle 0: r",
            "r^2",
        ),
        (
            "tiny semi-axes of moderate ratio",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nsemi_axes = [1e-160, 1e-100]"]),
            "obstacle 0",
            "eigenvalue of the shape",
        ),
        (
            "huge semi-axes, 3-D",
            world(3, "20.0", "", &["center = [8.0, 0.0, 0.0]\nsemi_axes = [1e160, 1e160, 1e160]"]),
            "obstacle 0: r",
            "r^2",
        ),
        (
            "A = 1e-308 I, r = 1e-154",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1e-308, 0.0], [0.0, 1e-308]]\nr = 1e-154"]),
            "obstacle 0",
            "",
        ),
        (
            "A = 1e-310 I, r = 1e-155, 3-D",
            world(
                3,
                "20.0",
                "",
                &[
                    "center = [8.0, 0.0, 0.0]\nA = [[1e-310, 0.0, 0.0], [0.0, 1e-310, 0.0], [0.0, 0.0, 1e-310]]\nr = 1e-155",
                ],
            ),
            "obstacle 0",
            "",
        ),
        (
            "A = 1e308 I",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1e308, 0.0], [0.0, 1e308]]\nr = 4.0"]),
            "obstacle 0",
            "beta_i",
        ),
        (
            "A = 1e307 I, 3-D, second obstacle",
            world(
                3,
                "20.0",
                "",
                &[
                    "center = [-8.0, 0.0, 0.0]\nsemi_axes = [1.0, 1.0, 1.0]",
                    "center = [8.0, 0.0, 0.0]\nA = [[1e307, 0.0, 0.0], [0.0, 1e307, 0.0], [0.0, 0.0, 1e307]]\nr = 4.0",
                ],
            ),
            "obstacle 1",
            "beta_i",
        ),
        (
            "r = 1e-200 with a moderate A",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1.0, 0.0], [0.0, 2.0]]\nr = 1e-200"]),
            "obstacle 0: r",
            "r^2",
        ),
        (
            "r = 1e160 with a huge A",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1e300, 0.0], [0.0, 1e300]]\nr = 1e160"]),
            "obstacle 0: r",
            "r^2",
        ),
        ("Q tiny", world(2, "20.0", "Q = [[1e-310, 0.0], [0.0, 1.0]]", &[]), "potential.Q", "eigenvalue"),
        ("Q huge", world(2, "20.0", "Q = [[1e308, 0.0], [0.0, 1.0]]", &[]), "potential", "f0"),
        (
            "Q huge, 3-D",
            world(3, "20.0", "Q = [[1e306, 0.0, 0.0], [0.0, 1e306, 0.0], [0.0, 0.0, 1e306]]", &[]),
            "potential",
            "f0",
        ),
        ("workspace huge", world(2, "1e155", "", &[]), "workspace", "R0^2"),
        ("workspace tiny, 3-D", world(3, "1e-160", "", &[]), "workspace", "R0^2"),
    ];
    for (name, text, what, quantity) in cases {
        match World::from_toml(&text) {
            Err(e @ WorldError::Extreme { .. }) => {
                let msg = e.to_string();
                assert!(msg.starts_with(what) && msg.contains(quantity), "{name}: {msg}");
            }
            other => panic!("{name}: expected an out-of-range error, got {other:?}"),
        }
    }
}

/// The outcome and final position of the navigation flow from `start`.
fn flow_from(world: &World, start: [f64; 3]) -> (Outcome, [f64; 3]) {
    let scene = Scene::from_world(world);
    let field = Field::new(FieldKind::Navigation, None, 8.0);
    let flow = FlowParams { max_steps: 5000, ..FlowParams::default() };
    let r = match world.dim {
        2 => run_agent::<2>(&scene, &field, &flow, [start[0], start[1]]),
        _ => run_agent::<3>(&scene, &field, &flow, start),
    };
    (r.outcome, r.position)
}

#[test]
fn a_and_r_scaled_together_are_accepted_and_flow_like_the_unscaled_world() {
    // (case, scaled world, its unscaled twin, a start). The navigation field is invariant
    // under scaling A and r^2 together, so the outcome must not change.
    let cases: Vec<(&str, String, String, [f64; 3])> = vec![
        (
            "A = 1e200 I",
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1e200, 0.0], [0.0, 4e200]]\nr = 4e100"]),
            world(2, "20.0", "", &["center = [8.0, 0.0]\nA = [[1.0, 0.0], [0.0, 4.0]]\nr = 4.0"]),
            [15.0, 1.0, 0.0],
        ),
        (
            "A = 1e-200 I, Q of mixed scales",
            world(
                2,
                "20.0",
                "Q = [[1.0, 0.0], [0.0, 1e-12]]",
                &["center = [8.0, 0.0]\nA = [[1e-200, 0.0], [0.0, 4e-200]]\nr = 4e-100"],
            ),
            world(
                2,
                "20.0",
                "Q = [[1.0, 0.0], [0.0, 1e-12]]",
                &["center = [8.0, 0.0]\nA = [[1.0, 0.0], [0.0, 4.0]]\nr = 4.0"],
            ),
            [15.0, 1.0, 0.0],
        ),
        (
            // Entries near f64::MAX: the definiteness test must not overflow (it used to
            // report "smallest eigenvalue NaN").
            "A = 1e308 I in a small workspace",
            world(2, "1.0", "", &["center = [0.3, 0.0]\nA = [[1e308, 5e307], [5e307, 1e308]]\nr = 1e153"]),
            world(2, "1.0", "", &["center = [0.3, 0.0]\nA = [[1.0, 0.5], [0.5, 1.0]]\nr = 1e-1"]),
            [0.6, 0.1, 0.0],
        ),
        (
            "A = 1e308 I, 3-D",
            world(
                3,
                "1.0",
                "",
                &[
                    "center = [0.3, 0.0, 0.0]\nA = [[1e308, 0.0, 0.0], [0.0, 1e308, 0.0], [0.0, 0.0, 1e308]]\nr = 1e153",
                ],
            ),
            world(
                3,
                "1.0",
                "",
                &[
                    "center = [0.3, 0.0, 0.0]\nA = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\nr = 1e-1",
                ],
            ),
            [0.6, 0.1, 0.1],
        ),
    ];
    for (name, scaled, plain, start) in cases {
        let scaled = World::from_toml(&scaled).unwrap_or_else(|e| panic!("{name}: refused: {e}"));
        let plain = World::from_toml(&plain).unwrap();
        let (outcome, position) = flow_from(&scaled, start);
        assert!(position.iter().all(|v| v.is_finite()), "{name}: {position:?}");
        assert_ne!(outcome, Outcome::InvalidStart, "{name}");
        assert_eq!(outcome, flow_from(&plain, start).0, "{name}");
    }
}

/// The range rule bounds beta_i's half of (x - c)^T A (x - c): beta is computed halved
/// before the sum, so that a world the rule accepts has a finite beta at the workspace's edge
/// where the whole would overflow (found by robustness::mutated_worlds_are_valid_or_cleanly_refused:
/// beta = inf at x = -1e154).
#[test]
fn beta_is_finite_where_the_range_rule_says() {
    let edge = world(2, "1e154", "", &["center = [1e153, 0.0]\nA = [[1.6, 0.0], [0.0, 1.6]]\nr = 1.0"]);
    let w = World::from_toml(&edge).unwrap();
    for x in [[-1e154, 0.0], [1e154, 0.0], [0.0, 1e154], [0.0, -1e154]] {
        let beta = w.obstacles[0].beta(&nalgebra::DVector::from_vec(x.to_vec()));
        assert!(beta.is_finite() && beta > 6e307, "{x:?}: {beta}");
    }
    // Past it, refused.
    let past = world(2, "1e154", "", &["center = [1e153, 0.0]\nA = [[4.0, 0.0], [0.0, 4.0]]\nr = 1.0"]);
    let e = World::from_toml(&past).unwrap_err().to_string();
    assert!(e.contains("the largest beta_i over the workspace"), "{e}");
}
