//! Termination at known equilibria (`navfield::stops`): against the exact run on the test
//! worlds it changes no outcome and no attractor, only the steps of stalled agents; the
//! lanes kernel takes the oracle's steps bit for bit (lanes.rs) and the GPU agrees with the
//! oracle (gpu.rs); bad points are refused; the outputs record the points.

use std::path::Path;
use std::process::{Command, Output};

use navfield::Grid;
use navfield::basin::BasinMap;
use navfield::consts::{STALL_WINDOW, STALL_WINDOWS};
use navfield::refinement::RefineParams;
use navfield::stops::StopPoints;
use navfield::sweep::paper_world;
use navfield::{Agent, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Outcome, Scene, World};

fn grid(world: &World, res: u32) -> Grid {
    let (r, c) = (world.radius0, &world.center0);
    Grid::planar(c[0] - r, c[0] + r, c[1] - r, c[1] + r, res, res).unwrap()
}

/// The shipped eight-obstacle world with both fields, and the paper's generator's worlds with
/// 4, 6 and 8 obstacles (`navfield random --m M --seed S`), both fields, all at k = 15. The
/// seeds are chosen so that most of them have stable spurious equilibria: eight.toml's
/// navigation field 5, seed 6 of m = 4 one for each field, seed 4 of m = 6 one for
/// navigation, seed 2 of m = 8 two for navigation and one for corrected.
pub fn stop_worlds() -> Vec<(World, Field, String)> {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let mut v = Vec::new();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        v.push((eight.clone(), Field::new(kind, None, 15.0), format!("eight, {}", kind.name())));
        for (m, seed) in [(4, 6), (6, 4), (8, 2)] {
            let w = paper_world(seed, m, 0).unwrap().world;
            v.push((
                w,
                Field::new(kind, None, 15.0),
                format!("paper world m={m} seed {seed}, {}", kind.name()),
            ));
        }
    }
    v
}

/// Every pixel's outcome and attractor equal; steps equal but for stalled pixels, which take
/// at most as many. Returns the stalled pixels' steps without and with termination.
fn assert_same_map(plain: &BasinMap, stopped: &BasinMap, what: &str) -> (u64, u64) {
    let (mut before, mut after) = (0, 0);
    for i in 0..plain.labels.len() {
        assert_eq!(
            (plain.labels[i], plain.attractor[i]),
            (stopped.labels[i], stopped.attractor[i]),
            "{what}: pixel {i}"
        );
        if u32::from(plain.labels[i]) == Outcome::Stalled.code() {
            assert!(stopped.steps[i] <= plain.steps[i], "{what}: pixel {i} stalled later");
            before += u64::from(plain.steps[i]);
            after += u64::from(stopped.steps[i]);
        } else {
            assert_eq!(plain.steps[i], stopped.steps[i], "{what}: pixel {i} steps");
        }
    }
    assert_eq!(plain.attractors.len(), stopped.attractors.len(), "{what}: attractors");
    (before, after)
}

#[test]
fn termination_changes_no_outcome_of_exact_maps_on_the_test_worlds() {
    let cpu = CpuBackend::default();
    let (mut worlds_with_points, mut saved) = (0, 0);
    for (world, field, what) in stop_worlds() {
        let g = grid(&world, 64);
        let flow = FlowParams::default();
        let plain = BasinMap::compute(&world, field, flow, g, &cpu, &|_| {}).unwrap();
        let stops = StopPoints::find(&world, &field).unwrap();
        let n = stops.points.len();
        let stopped = BasinMap::compute_with(&world, field, flow, g, Some(stops), &cpu, &|_| {}).unwrap();
        let (before, after) = assert_same_map(&plain, &stopped, &what);
        // Agents may stall elsewhere (at a saddle's stable manifold) and none at the points.
        if n > 0 && after < before {
            worlds_with_points += 1;
            saved += before - after;
        }
    }
    // The comparison means something only where agents stall at known points.
    assert!(
        worlds_with_points >= 3 && saved > 0,
        "{worlds_with_points} worlds with stalled agents at points"
    );
}

/// Termination never moves a basin boundary, whatever tol and eta: a success radius of 0.3
/// or 9 (larger than the basins' features) and two step sizes, on the flat obstacle's
/// spurious minimum and the shipped eight-obstacle world, each field with its own points.
#[test]
fn termination_changes_no_outcome_at_large_tol_or_eta() {
    let cpu = CpuBackend::default();
    let flat = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let cases = [
        (&flat, FieldKind::Navigation, 10.0),
        (&eight, FieldKind::Navigation, 15.0),
        (&eight, FieldKind::Corrected, 4.0),
    ];
    let mut saved = 0;
    for (world, kind, k) in cases {
        let field = Field::new(kind, None, k);
        let stops = StopPoints::find(world, &field).unwrap();
        for (tol, eta) in [(0.01, 0.01), (0.3, 0.01), (9.0, 0.01), (0.3, 0.05), (9.0, 0.05)] {
            let what = format!("{}, {}, k {k}, tol {tol}, eta {eta}", world.name(), kind.name());
            let flow = FlowParams { tol, eta, ..FlowParams::default() };
            let g = grid(world, 40);
            let plain = BasinMap::compute(world, field, flow, g, &cpu, &|_| {}).unwrap();
            let stopped =
                BasinMap::compute_with(world, field, flow, g, Some(stops.clone()), &cpu, &|_| {}).unwrap();
            let (before, after) = assert_same_map(&plain, &stopped, &what);
            saved += before - after;
        }
    }
    assert!(saved > 0, "no stalled agent stopped early");
}

#[test]
fn refined_maps_with_termination_equal_refined_maps_without() {
    let cpu = CpuBackend::default();
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let (g, flow, params) = (grid(&eight, 96), FlowParams::default(), RefineParams::default());
    let plain = BasinMap::refine(&eight, field, flow, g, &params, &cpu, &|_| {}).unwrap();
    let stops = StopPoints::find(&eight, &field).unwrap();
    assert!(stops.points.len() >= 3, "{stops:?}");
    let stopped =
        BasinMap::refine_with(&eight, (field, flow), g, &params, Some(stops), &cpu, &|_| {}).unwrap();
    let (before, after) = assert_same_map(&plain, &stopped, "eight, navigation, refined");
    assert!(after < before);
    assert_eq!(plain.computed_mask(), stopped.computed_mask());
}

/// The rule (`flow::may_stop`): a stop waits for the stall detector's first quiet window,
/// asks for `min(tol, 4 eta)` of the point, and ends only runs that the detector could still
/// end `stalled` before the step limit.
#[test]
fn an_agent_stops_at_a_known_point_after_one_quiet_window_and_only_near_it() {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let stops = StopPoints::find(&eight, &field).unwrap();
    let p = stops.points[0];
    let scene = Scene::from_world(&eight);
    let run = |flow: FlowParams, starts: &[[f64; 3]]| {
        let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
        let batch = Batch::new(vec![scene.clone()], vec![Job { field, flow }], agents)
            .unwrap()
            .with_stops(vec![stops.points.clone()])
            .unwrap();
        navfield::Backend::run(&CpuBackend::reference(), &batch).unwrap()
    };
    // A large tol: a start inside it but far outside 4 eta is not stopped at step 0, nor
    // where it first passes; one at the point stops after one window, not five.
    let flow = FlowParams { tol: 9.0, ..FlowParams::default() };
    let r = run(flow, &[p, [p[0] + 0.5, p[1], 0.0]]);
    assert_eq!((r[0].outcome, r[0].steps), (Outcome::Stalled, STALL_WINDOW), "{:?}", r[0]);
    assert_eq!(r[1].outcome, Outcome::Stalled);
    assert!(r[1].steps >= 2 * STALL_WINDOW && r[1].steps < STALL_WINDOW * STALL_WINDOWS, "{:?}", r[1]);
    // Where the detector could not finish before the step limit, the step limit stands.
    for max_steps in [STALL_WINDOW, STALL_WINDOW * STALL_WINDOWS - 1, STALL_WINDOW * STALL_WINDOWS] {
        let r = run(FlowParams { max_steps, ..flow }, &[p]);
        assert_eq!(r[0].outcome, Outcome::StepLimit, "max_steps {max_steps}: {:?}", r[0]);
    }
    let r = run(FlowParams { max_steps: STALL_WINDOW * STALL_WINDOWS + 1, ..flow }, &[p]);
    assert_eq!((r[0].outcome, r[0].steps), (Outcome::Stalled, STALL_WINDOW));
}

/// A backend that splits a batch into chunks (the Python package's interruptible runs) hands
/// every chunk the batch's points to stop at.
#[test]
fn a_batch_split_into_chunks_keeps_its_points_to_stop_at() {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let stops = StopPoints::find(&eight, &field).unwrap();
    let p = stops.points[0];
    let agents =
        (0..5).map(|i| Agent { scene: 0, job: 0, start: [p[0] + 0.1 * f64::from(i), p[1], 0.0] }).collect();
    let batch =
        Batch::new(vec![Scene::from_world(&eight)], vec![Job { field, flow: FlowParams::default() }], agents)
            .unwrap()
            .with_stops(vec![stops.points.clone()])
            .unwrap();
    let cpu = CpuBackend::reference();
    let whole = navfield::Backend::run(&cpu, &batch).unwrap();
    let chunked =
        navfield::Backend::run(&navfield::engine::interrupt::Interruptible::new(&cpu, 2, &|| false), &batch)
            .unwrap();
    assert_eq!((whole[0].outcome, whole[0].steps), (Outcome::Stalled, STALL_WINDOW));
    for (w, c) in whole.iter().zip(&chunked) {
        assert_eq!((w.outcome, w.steps, w.position), (c.outcome, c.steps, c.position));
    }
}

/// Streamed in chunks, batches come back whole and in order: one of several chunks, one
/// of none, one smaller than a chunk; and a stop asked for ends the stream.
#[test]
fn an_interruptible_stream_hands_back_whole_batches() {
    use navfield::engine::interrupt::Interruptible;
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let job = Job { field: Field::new(FieldKind::Corrected, None, 10.0), flow: FlowParams::default() };
    let agents: Vec<Agent> =
        (0..23).map(|i| Agent { scene: 0, job: 0, start: [-15.0 + f64::from(i), 14.0, 0.0] }).collect();
    let batch = Batch::new(vec![Scene::from_world(&eight)], vec![job], agents).unwrap();
    let parts = [batch.part(0..17), batch.part(17..17), batch.part(17..20), batch.part(20..23)];
    let cpu = CpuBackend::reference();
    let mut given = parts.iter().cloned();
    let mut got = Vec::new();
    navfield::Backend::run_stream(
        &Interruptible::new(&cpu, 4, &|| false),
        &mut || Ok(given.next()),
        &mut |r| {
            got.push(r);
            Ok(())
        },
    )
    .unwrap();
    let alone: Vec<_> = parts.iter().map(|p| navfield::Backend::run(&cpu, p).unwrap()).collect();
    assert_eq!(got, alone);
    let asked = std::cell::Cell::new(0);
    let stop = || {
        asked.set(asked.get() + 1);
        asked.get() > 3
    };
    let mut given = parts.iter().cloned();
    let stopped = navfield::Backend::run_stream(
        &Interruptible::new(&cpu, 4, &stop),
        &mut || Ok(given.next()),
        &mut |_| Ok(()),
    );
    assert!(matches!(stopped, Err(navfield::engine::Error::Interrupted)), "{stopped:?}");
}

#[test]
fn bad_points_to_stop_at_are_refused() {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let scene = Scene::from_world(&eight);
    let ob = eight.obstacles[0].center.clone();
    let job = Job { field, flow: FlowParams::default() };
    let agents = vec![Agent { scene: 0, job: 0, start: [0.0, 10.0, 0.0] }];
    let batch = Batch::new(vec![scene.clone()], vec![job], agents.clone()).unwrap();
    for (stops, mention) in [
        (vec![vec![[f64::NAN, 1.0, 0.0]]], "not a finite 2-D point"),
        (vec![vec![[1.0, f64::INFINITY, 0.0]]], "not a finite 2-D point"),
        (vec![vec![[1.0, 1.0, 0.5]]], "not a finite 2-D point"),
        (vec![vec![[ob[0], ob[1], 0.0]]], "not in the free space"),
        (vec![vec![[100.0, 0.0, 0.0]]], "not in the free space"),
        (vec![], "1 jobs"),
        (vec![vec![], vec![]], "1 jobs"),
    ] {
        let e = batch.clone().with_stops(stops).unwrap_err().to_string();
        assert!(e.contains(mention), "{e}");
    }
    // A job's points are one world's: its agents may not run in two.
    let two =
        Batch::new(vec![scene.clone(), scene], vec![job], vec![agents[0], Agent { scene: 1, ..agents[0] }])
            .unwrap();
    let e = two.with_stops(vec![vec![[0.0, 10.0, 0.0]]]).unwrap_err().to_string();
    assert!(e.contains("one world"), "{e}");
}

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn summary(args: &[&str], dir: &Path, name: &str) -> serde_json::Value {
    let json = dir.join(format!("{name}.json"));
    let out = dir.join(format!("{name}.png"));
    let base = ["basin", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "32", "--quiet"];
    let mut all: Vec<&str> = base.to_vec();
    all.extend(["--backend", "cpu", "--out", out.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    all.extend(args);
    let o = navfield(&all);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

#[test]
fn the_summary_records_the_points_and_tol_and_the_default_follows_refine() {
    let dir = tempfile::tempdir().unwrap();
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let want = StopPoints::find(&eight, &Field::new(FieldKind::Navigation, None, 15.0)).unwrap();
    let want: Vec<Vec<f64>> = want.points.iter().map(|p| p[..2].to_vec()).collect();
    for (args, on) in [
        (vec![], false),
        (vec!["--stop-at-equilibria"], true),
        (vec!["--stop-at-equilibria", "off"], false),
        (vec!["--refine"], true),
        (vec!["--refine", "--stop-at-equilibria", "off"], false),
        (vec!["--refine", "--stop-at-equilibria", "on"], true),
    ] {
        let s = summary(&args, dir.path(), "m");
        let r = &s["stop_at_equilibria"];
        if on {
            let points: Vec<Vec<f64>> = serde_json::from_value(r["points"].clone()).unwrap();
            assert_eq!(points, want, "{args:?}");
            assert_eq!(r["tol"], s["tol"], "{args:?}");
        } else {
            assert!(r.is_null(), "{args:?}: {r}");
        }
    }
    let o = navfield(&[
        "basin",
        "worlds/eight.toml",
        "--field",
        "navigation",
        "--k",
        "15",
        "--res",
        "16",
        "--stop-at-equilibria",
        "sometimes",
        "--out",
        dir.path().join("x.png").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: ") && err.lines().count() == 1 && err.contains("sometimes"), "{err}");
}
