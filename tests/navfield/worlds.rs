//! World files: every rule of validation has its own error, and what navfield writes reads
//! back equal.

use navfield::sweep::paper_world;
use navfield::world::{WorldError, parse_spec};
use navfield::{Error, World};

const BASE: &str = r#"
name = "base"
[workspace]
center = [0.0, 0.0]
radius = 20.0
[potential]
target = [0.0, 0.0]
Q = [[1.0, 0.0], [0.0, 4.0]]
[[obstacles]]
center = [8.0, 0.0]
A = [[1.0, 0.0], [0.0, 25.0]]
r = 4.0
[[obstacles]]
center = [-9.0, 3.0]
semi_axes = [3.5, 0.5]
rotation_deg = 70.0
"#;

fn with(replace: &str, by: &str) -> String {
    assert!(BASE.contains(replace), "fixture lacks {replace}");
    BASE.replacen(replace, by, 1)
}

fn refused(text: &str) -> WorldError {
    match World::from_toml(text) {
        Ok(_) => panic!("world was accepted:\n{text}"),
        Err(e) => e,
    }
}

#[test]
fn the_base_world_is_valid() {
    let w = World::from_toml(BASE).unwrap();
    assert_eq!((w.dim, w.obstacles.len()), (2, 2));
    // The geometric form: r is the largest semi-axis, A = R diag(r^2/a^2) R^T.
    let o = &w.obstacles[1];
    assert_eq!(o.r, 3.5);
    let (s, c) = 70f64.to_radians().sin_cos();
    let along = nalgebra::DVector::from_vec(vec![c, s]);
    assert!((along.dot(&(&o.a * &along)) - 1.0).abs() < 1e-12);
    let across = nalgebra::DVector::from_vec(vec![-s, c]);
    assert!((across.dot(&(&o.a * &across)) - 49.0).abs() < 1e-10);
}

#[test]
fn each_invalid_world_gets_its_own_error() {
    use WorldError::*;
    type Case = (&'static str, String, fn(&WorldError) -> bool);
    let cases: Vec<Case> = vec![
        ("truncated", BASE[..BASE.len() / 2].to_string(), |e| matches!(e, Syntax { .. })),
        ("unknown top-level key", format!("colour = 3\n{BASE}"), |e| matches!(e, Syntax { .. })),
        ("unknown obstacle key", with("r = 4.0", "r = 4.0\nradius = 2.0"), |e| matches!(e, Syntax { .. })),
        ("missing workspace radius", with("radius = 20.0", ""), |e| matches!(e, Syntax { .. })),
        ("4-D", with("center = [0.0, 0.0]", "center = [0.0, 0.0, 0.0, 0.0]"), |e| {
            matches!(e, BadDimension { .. })
        }),
        (
            "3-D target in 2-D",
            with("target = [0.0, 0.0]", "target = [0.0, 0.0, 1.0]"),
            |e| matches!(e, DimensionMismatch { what, .. } if what == "potential.target"),
        ),
        (
            "3-D obstacle in 2-D",
            with("center = [8.0, 0.0]", "center = [8.0, 0.0, 0.0]"),
            |e| matches!(e, DimensionMismatch { what, .. } if what.starts_with("obstacle 0")),
        ),
        ("nan", with("center = [8.0, 0.0]", "center = [nan, 0.0]"), |e| matches!(e, NonFinite { .. })),
        ("inf radius", with("radius = 20.0", "radius = inf"), |e| matches!(e, NonFinite { .. })),
        (
            "asymmetric A",
            with("A = [[1.0, 0.0], [0.0, 25.0]]", "A = [[1.0, 0.5], [0.0, 25.0]]"),
            |e| matches!(e, NotSymmetric { what } if what == "obstacle 0: A"),
        ),
        (
            "indefinite A",
            with("A = [[1.0, 0.0], [0.0, 25.0]]", "A = [[1.0, 0.0], [0.0, -25.0]]"),
            |e| matches!(e, NotPositiveDefinite { what, .. } if what == "obstacle 0: A"),
        ),
        (
            "singular Q",
            with("Q = [[1.0, 0.0], [0.0, 4.0]]", "Q = [[1.0, 2.0], [2.0, 4.0]]"),
            |e| matches!(e, NotPositiveDefinite { what, .. } if what == "potential.Q"),
        ),
        (
            "negative r",
            with("r = 4.0", "r = -4.0"),
            |e| matches!(e, NotPositive { what, .. } if what == "obstacle 0: r"),
        ),
        (
            "zero semi-axis",
            with("semi_axes = [3.5, 0.5]", "semi_axes = [3.5, 0.0]"),
            |e| matches!(e, NotPositive { what, .. } if what == "obstacle 1: semi_axes"),
        ),
        ("zero workspace radius", with("radius = 20.0", "radius = 0.0"), |e| matches!(e, NotPositive { .. })),
        (
            "both shape forms",
            with("r = 4.0", "r = 4.0\nsemi_axes = [1.0, 2.0]"),
            |e| matches!(e, BadShape { what, .. } if what == "obstacle 0"),
        ),
        ("A without r", with("r = 4.0", ""), |e| matches!(e, BadShape { what, .. } if what == "obstacle 0")),
        (
            "rotation matrix in 2-D",
            with("rotation_deg = 70.0", "rotation = [[1.0, 0.0], [0.0, 1.0]]"),
            |e| matches!(e, BadShape { what, .. } if what == "obstacle 1"),
        ),
        ("overlap", with("center = [-9.0, 3.0]", "center = [8.0, 2.0]"), |e| {
            matches!(e, Overlap { first: 0, second: 1, .. })
        }),
        ("outside the workspace", with("center = [8.0, 0.0]", "center = [17.0, 0.0]"), |e| {
            matches!(e, OutsideWorkspace { index: 0, .. })
        }),
        (
            "target in an obstacle",
            with("target = [0.0, 0.0]", "target = [8.0, 0.1]"),
            |e| matches!(e, TargetNotFree { reason } if reason == "inside obstacle 0"),
        ),
        (
            "target outside",
            with("target = [0.0, 0.0]", "target = [0.0, 25.0]"),
            |e| matches!(e, TargetNotFree { reason } if reason == "outside the workspace"),
        ),
        ("bad run k", format!("{BASE}\n[run]\nk = -1.0\n"), |e| matches!(e, Run { what, .. } if what == "k")),
        ("bad run field", format!("{BASE}\n[run]\nfield = \"gradient\"\n"), |e| matches!(e, Syntax { .. })),
    ];
    for (name, text, check) in cases {
        let e = refused(&text);
        assert!(check(&e), "{name}: unexpected error {e:?}");
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn three_d_rotations_must_be_orthonormal() {
    let text = std::fs::read_to_string("worlds/ellipsoids3d.toml").unwrap();
    World::from_toml(&text).unwrap();
    let bad = text.replace(
        "[[0.0, 0.6, 0.8], [0.0, -0.8, 0.6], [1.0, 0.0, 0.0]]",
        "[[0.0, 0.6, 0.8], [0.0, 0.8, 0.6], [1.0, 0.0, 0.0]]",
    );
    assert!(matches!(refused(&bad), WorldError::BadShape { what, .. } if what == "obstacle 1"));
    let deg = text.replace("semi_axes = [5.0, 4.0, 1.0]", "semi_axes = [5.0, 4.0, 1.0]\nrotation_deg = 3.0");
    assert!(matches!(refused(&deg), WorldError::BadShape { what, .. } if what == "obstacle 0"));
}

#[test]
fn a_refused_file_is_named_with_the_obstacle_and_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, with("A = [[1.0, 0.0], [0.0, 25.0]]", "A = [[1.0, 0.0], [0.0, -25.0]]")).unwrap();
    let err = navfield::input::load_world(&path).unwrap_err();
    assert!(matches!(err, Error::World { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("bad.toml") && msg.contains("obstacle 0") && msg.contains("positive definite"),
        "{msg}"
    );
}

#[test]
fn syntax_errors_carry_a_line_number() {
    let e = refused(&with("radius = 20.0", "radius = \"twenty\""));
    match e {
        WorldError::Syntax { line, .. } => assert_eq!(line, 5),
        other => panic!("{other:?}"),
    }
}

#[test]
fn worlds_written_by_navfield_read_back_equal() {
    let mut worlds: Vec<World> = (0..20).map(|t| paper_world(3, 1 + t % 7, t).unwrap().world).collect();
    worlds.push(World::from_toml(BASE).unwrap());
    for f in ["worlds/eight.toml", "worlds/flat.toml", "worlds/spheres.toml", "worlds/ellipsoids3d.toml"] {
        worlds.push(navfield::input::load_world(std::path::Path::new(f)).unwrap());
    }
    for w in worlds {
        let text = w.to_toml();
        let back = World::from_toml(&text).unwrap();
        assert_eq!(back.spec(), w.spec(), "{text}");
        assert_eq!(back.obstacles.len(), w.obstacles.len());
        for (a, b) in back.obstacles.iter().zip(&w.obstacles) {
            assert_eq!((&a.a, a.r, &a.center), (&b.a, b.r, &b.center));
        }
        assert_eq!(parse_spec(&text).unwrap(), *w.spec());
    }
}

#[test]
fn the_paper_condition_matches_a_hand_computation() {
    let w = World::from_toml(BASE).unwrap();
    // Obstacle 0: Q ratio 4, A ratio 25, d = 8, r = 4, mu_max = 25.
    let c = w.condition(0);
    assert!((c.lhs - 100.0).abs() < 1e-9 && (c.rhs - (1.0 + 8.0 / 100.0)).abs() < 1e-12);
    assert!(!c.holds);
    let round = World::from_toml(
        &with("A = [[1.0, 0.0], [0.0, 25.0]]", "A = [[1.0, 0.0], [0.0, 1.0]]")
            .replace("Q = [[1.0, 0.0], [0.0, 4.0]]", "Q = [[1.0, 0.0], [0.0, 1.0]]"),
    )
    .unwrap();
    assert!(round.condition(0).holds);
}

#[test]
fn the_embedded_world_is_the_shipped_file() {
    let embedded = navfield::world::embedded::eight();
    let shipped = navfield::input::load_world(std::path::Path::new("worlds/eight.toml")).unwrap();
    assert_eq!(embedded.spec(), shipped.spec());
    assert_eq!(embedded.obstacles.len(), 8);
}

/// The message of a world refused while parsing.
fn parse_message(text: &str) -> String {
    match refused(text) {
        e @ WorldError::Syntax { .. } => e.to_string(),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn parse_errors_name_their_table() {
    let three_d = std::fs::read_to_string("worlds/ellipsoids3d.toml").unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        ("missing workspace radius", with("radius = 20.0", ""), "[workspace]: missing field `radius`"),
        ("missing workspace centre", with("center = [0.0, 0.0]", ""), "[workspace]: missing field `center`"),
        ("missing target", with("target = [0.0, 0.0]", ""), "[potential]: missing field `target`"),
        (
            "missing centre of obstacle 1",
            with("center = [-9.0, 3.0]", ""),
            "[[obstacles]] 1: missing field `center`",
        ),
        (
            "unknown key in obstacle 0",
            with("r = 4.0", "r = 4.0\ncolour = 2.0"),
            "[[obstacles]] 0: unknown field `colour`",
        ),
        (
            "unknown key in obstacle 1",
            with("rotation_deg = 70.0", "rotation_deg = 70.0\nmass = 1"),
            "[[obstacles]] 1: unknown field `mass`",
        ),
        (
            "unknown key in [workspace]",
            with("radius = 20.0", "radius = 20.0\nshape = \"ball\""),
            "[workspace]: unknown field `shape`",
        ),
        ("unknown key in [run]", format!("{BASE}\n[run]\nspeed = 3.0\n"), "[run]: unknown field `speed`"),
        ("unknown top-level key", format!("colour = 3\n{BASE}"), "top level: unknown field `colour`"),
        (
            "a string for a number",
            with("radius = 20.0", "radius = \"twenty\""),
            "[workspace]: radius: invalid type",
        ),
        (
            "a string in obstacle 1",
            with("semi_axes = [3.5, 0.5]", "semi_axes = [3.5, \"half\"]"),
            "[[obstacles]] 1: semi_axes[1]: invalid type",
        ),
        (
            "a bad matrix row in Q",
            with("Q = [[1.0, 0.0], [0.0, 4.0]]", "Q = [[1.0, 0.0], true]"),
            "[potential]: Q[1]: invalid type",
        ),
        ("a string k", format!("{BASE}\n[run]\nk = \"15\"\n"), "[run]: k: invalid type"),
        ("3-D, obstacle 2", three_d.replace("r = 3.0", "r = [3.0]"), "[[obstacles]] 2: r: invalid type"),
    ];
    for (name, text, mention) in cases {
        let msg = parse_message(&text);
        assert!(msg.contains(mention), "{name}: {msg}");
        assert!(msg.starts_with("line "), "{name}: {msg}");
    }
}

#[test]
fn easy_mistakes_get_a_hint() {
    let three_d = std::fs::read_to_string("worlds/ellipsoids3d.toml").unwrap();
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "rotation = 30.0 in 2-D",
            with("rotation_deg = 70.0", "rotation = 30.0"),
            "rotation_deg = <degrees>",
        ),
        ("rotation = 30 in 2-D", with("rotation_deg = 70.0", "rotation = 30"), "rotation_deg = <degrees>"),
        (
            "rotation = 30.0 in 3-D",
            three_d.replacen(
                "semi_axes = [5.0, 4.0, 1.0]",
                "semi_axes = [5.0, 4.0, 1.0]\nrotation = 30.0",
                1,
            ),
            "rotation_deg = <degrees>",
        ),
        ("q for Q", with("Q = [", "q = ["), "did you mean `Q`?"),
        ("a for A", with("A = [", "a = ["), "did you mean `A`?"),
        ("R for r", with("r = 4.0", "R = 4.0"), "did you mean `r`?"),
        ("Radius for radius", with("radius = 20.0", "Radius = 20.0"), "did you mean `radius`?"),
        ("centre for center", with("center = [8.0, 0.0]", "centre = [8.0, 0.0]"), "did you mean `center`?"),
        ("radius for r", with("r = 4.0", "radius = 4.0"), "did you mean `r`?"),
        (
            "angle for rotation_deg",
            with("rotation_deg = 70.0", "angle = 70.0"),
            "did you mean `rotation_deg`?",
        ),
        ("Q as a diagonal", with("Q = [[1.0, 0.0], [0.0, 4.0]]", "Q = [1.0, 4.0]"), "Q is a matrix"),
        ("A as a number", with("A = [[1.0, 0.0], [0.0, 25.0]]", "A = 25.0"), "A is a matrix"),
        ("max_steps as a float", format!("{BASE}\n[run]\nmax_steps = 5e4\n"), "whole number"),
        (
            "[obstacle] for [[obstacles]]",
            BASE.replacen("[[obstacles]]", "[obstacle]", 1),
            "did you mean `[[obstacles]]`?",
        ),
        (
            "[obstacles] as one table",
            BASE.replacen("[[obstacles]]", "[obstacles]", 1)
                .split("[[obstacles]]")
                .next()
                .unwrap()
                .to_string(),
            "write [[obstacles]]",
        ),
    ];
    for (name, text, hint) in cases {
        let msg = parse_message(&text);
        assert!(msg.contains(hint), "{name}: {msg}");
    }
    // rotation_deg in 3-D is a type-correct key in the wrong world: validation says what to write.
    let deg = three_d.replacen(
        "semi_axes = [5.0, 4.0, 1.0]",
        "semi_axes = [5.0, 4.0, 1.0]\nrotation_deg = 30.0",
        1,
    );
    assert!(refused(&deg).to_string().contains("take rotation = [["), "{}", refused(&deg));
    let matrix = with("rotation_deg = 70.0", "rotation = [[1.0, 0.0], [0.0, 1.0]]");
    assert!(refused(&matrix).to_string().contains("take rotation_deg"), "{}", refused(&matrix));
}
