//! `continue`: equilibria followed over k keep their ids, births and deaths fall between the
//! scanned values that bracket them, and the bisected critical k agrees with a fine scan.

use std::path::Path;
use std::process::Command;

use navfield::continuation::{Continuation, CriticalK, continue_in_k, parse_k_range};
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::{CpuBackend, Field, FieldKind, FlowParams, World};

fn load(name: &str) -> World {
    navfield::input::load_world(Path::new(&format!("worlds/{name}.toml"))).unwrap()
}

#[test]
fn continuation_keeps_one_id_per_branch_and_finds_what_the_search_finds() {
    let world = load("flat");
    let field = Field::new(FieldKind::Navigation, None, 1.0);
    let ks = parse_k_range("2..30:4").unwrap();
    assert_eq!(ks, vec![2.0, 6.0, 10.0, 14.0, 18.0, 22.0, 26.0, 30.0]);
    let backend = CpuBackend::default();
    let c = continue_in_k(&world, &field, &ks, Some((32, FlowParams::default(), &backend)), &|_| {}).unwrap();
    // The target, the spurious minimum and its two saddles, each over the whole range.
    assert_eq!(c.branches.len(), 4, "{:?}", c.branches);
    assert!(c.branches[0].target);
    for (n, b) in c.branches.iter().enumerate() {
        assert_eq!(b.id as usize, n);
        assert_eq!((b.born, b.died), (None, None));
        assert_eq!(b.points.iter().map(|p| p.k_index).collect::<Vec<_>>(), (0..ks.len()).collect::<Vec<_>>());
        assert!(b.points.windows(2).all(|w| w[0].kind == w[1].kind));
    }
    // The spurious minimum nears the obstacle as k grows, and keeps a basin.
    let min = c.branches.iter().find(|b| !b.target && b.points[0].kind.is_stable()).unwrap();
    assert!(min.points.windows(2).all(|w| w[1].position[1] > w[0].position[1]));
    assert!(min.points.iter().all(|p| p.basin_fraction.is_some_and(|f| f > 0.1)));
    assert_eq!(c.critical_k, CriticalK::NoneUpTo(30.0));
    // At every k the branches are exactly the equilibria a full search finds.
    for (i, &k) in ks.iter().enumerate() {
        let set = find_equilibria(&world, &Field { k, ..field }, &SearchOptions::for_dim(2)).unwrap();
        let here: Vec<[f64; 3]> = c
            .branches
            .iter()
            .flat_map(|b| b.points.iter().filter(|p| p.k_index == i).map(|p| p.position))
            .collect();
        assert_eq!(here.len(), set.equilibria.len(), "k = {k}");
        for e in &set.equilibria {
            assert!(
                here.iter().any(|p| (0..2).all(|d| (p[d] - e.position[d]).abs() < 1e-8)),
                "k = {k}: {e:?}"
            );
        }
    }
}

#[test]
fn births_deaths_and_the_critical_k_agree_with_the_scan() {
    let world = load("eight");
    let field = Field::new(FieldKind::Corrected, Some(true), 1.0);
    let ks = parse_k_range("1..10:1").unwrap();
    let c = continue_in_k(&world, &field, &ks, None, &|_| {}).unwrap();
    // Branches that live only between two scanned values (the traced curves find those too)
    // have no points.
    for b in c.branches.iter().filter(|b| !b.points.is_empty()) {
        let (first, last) = (b.points[0].k_index, b.points[b.points.len() - 1].k_index);
        // Seen at every scanned k between its first and last.
        assert_eq!(b.points.len(), last - first + 1, "branch {}", b.id);
        match b.born {
            None => assert_eq!(first, 0, "branch {}", b.id),
            Some(k) => assert!(ks[first - 1] < k && k <= ks[first], "branch {} born at {k}", b.id),
        }
        match b.died {
            None => assert_eq!(last, ks.len() - 1, "branch {}", b.id),
            Some(k) => assert!(ks[last] <= k && k < ks[last + 1], "branch {} dies at {k}", b.id),
        }
    }
    assert!(c.branches.iter().any(|b| b.died.is_some()) && c.branches.iter().any(|b| b.born.is_some()));
    let CriticalK::At(k_star) = c.critical_k else { panic!("{:?}", c.critical_k) };
    assert!(k_star > 1.0 && k_star < 10.0);
    // A fine scan around k*: spurious minima just below it, none from it on.
    let spurious = |k: f64| {
        let set = find_equilibria(&world, &Field { k, ..field }, &SearchOptions::for_dim(2)).unwrap();
        set.equilibria.iter().any(|e| e.kind.is_stable() && !e.target)
    };
    for j in 1..=3 {
        let below = k_star * (1.0 - 2e-3 * j as f64);
        assert!(spurious(below), "a spurious minimum at k = {below}");
    }
    for j in 0..=3 {
        let above = k_star * (1.0 + 2e-3 * j as f64);
        assert!(!spurious(above), "no spurious minimum at k = {above}");
    }
}

#[test]
fn k_ranges_parse_and_bad_ones_are_refused() {
    assert_eq!(parse_k_range("1..3:0.5").unwrap(), vec![1.0, 1.5, 2.0, 2.5, 3.0]);
    assert_eq!(parse_k_range("1..100:1").unwrap().len(), 100);
    for bad in ["1..3", "3..1:1", "0..3:1", "1..3:0", "1..3:-1", "a..b:c", "1..inf:1"] {
        assert!(parse_k_range(bad).is_err(), "{bad}");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.csv");
    for args in [
        vec!["continue", "worlds/flat.toml", "--field", "navigation", "--k", "3..1:1", "--out"],
        vec!["continue", "worlds/flat.toml", "--field", "navigation", "--k", "1..2:1", "--res", "0", "--out"],
        vec!["continue", "no/such.toml", "--field", "navigation", "--k", "1..2:1", "--out"],
    ] {
        let mut args = args;
        args.push(out.to_str().unwrap());
        let o = Command::new(crate::common::navfield_bin()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("error: ") && !err.contains("panicked"), "{err}");
        assert!(!out.exists());
    }
    let o = Command::new(crate::common::navfield_bin())
        .args([
            "continue",
            "worlds/flat.toml",
            "--field",
            "navigation",
            "--k",
            "5..15:5",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("k,id,type,unstable,target,x,y,basin_fraction\n"), "{text}");
    assert_eq!(text.lines().count(), 1 + 3 * 4);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("critical k: none up to k_max = 15"), "{stdout}");
    // The spurious minima behind the flat obstacles live over the whole range.
    assert!(stdout.contains("a spurious stable equilibrium for k in 5..15\n"), "{stdout}");
}

#[test]
fn the_library_applies_the_commands_limits_to_every_caller() {
    // The limits the CLI's flags meet are the library's, so the Python bindings meet them too.
    let world = navfield::input::load_world(std::path::Path::new("worlds/flat.toml")).unwrap();
    let field = navfield::Field::new(navfield::FieldKind::Navigation, None, 5.0);
    let backend = navfield::CpuBackend::default();
    let flow = navfield::FlowParams::default();
    let many: Vec<f64> = (1..=navfield::continuation::MAX_K_VALUES + 1).map(|i| i as f64).collect();
    let e = navfield::continuation::continue_in_k(&world, &field, &many, None, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("at most 100000"), "{e}");
    for res in [0, navfield::continuation::MAX_RES + 1] {
        let e = navfield::continuation::continue_in_k(
            &world,
            &field,
            &[1.0, 2.0],
            Some((res, flow, &backend)),
            &|_| {},
        )
        .unwrap_err();
        assert!(matches!(e, navfield::engine::Error::Input(_)) && e.to_string().contains("--res"), "{e}");
    }
    let e = navfield::attractors::basin_seed_map(&world, &field, flow, 100_000, &backend).unwrap_err();
    assert!(matches!(e, navfield::engine::Error::Input(_)) && e.to_string().contains("8192"), "{e}");
}

/// The windows of spurious stability and the rises of their count, on hand-made branches:
/// unstable and target branches do not count, a death and a birth at one k leave one
/// window and no rise, and windows are cut at the range's ends.
#[test]
fn spurious_windows_and_rises_of_hand_made_branches() {
    use navfield::continuation::{Branch, Method};
    let branch = |id: u32, born: Option<f64>, died: Option<f64>, unstable: usize| Branch {
        id,
        target: id == 0,
        born,
        died,
        unstable,
        points: Vec::new(),
    };
    let c = |branches: Vec<Branch>| Continuation {
        dim: 2,
        ks: (1..=10).map(f64::from).collect(),
        branches,
        critical_k: CriticalK::AtOrBelow(1.0),
        boundary_fractions: None,
        boundary_at_critical: None,
        tipping: None,
        method: Method::Curves,
        wall_seconds: 0.0,
    };
    let a = c(vec![
        branch(0, None, None, 0),
        branch(1, None, Some(3.0), 0),
        branch(2, Some(2.5), Some(6.0), 0),
        branch(3, Some(7.0), Some(7.5), 0),
        branch(4, Some(1.5), Some(9.0), 1),
        branch(5, Some(9.5), None, 0),
    ]);
    assert_eq!(a.spurious_windows(), vec![[1.0, 6.0], [7.0, 7.5], [9.5, 10.0]]);
    assert_eq!(a.spurious_rises(), vec![2.5, 7.0, 9.5]);
    let b = c(vec![
        branch(1, None, Some(4.0), 0),
        branch(2, Some(4.0), Some(5.0), 0),
        branch(3, Some(0.5), Some(0.8), 0),
    ]);
    assert_eq!(b.spurious_windows(), vec![[1.0, 5.0]]);
    assert!(b.spurious_rises().is_empty());
    assert!(c(vec![branch(0, None, None, 0)]).spurious_windows().is_empty());
}
