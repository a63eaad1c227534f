//! The discrete flow: outcomes in the order of docs/guide/src/math.md, the paper's qualitative claims, and
//! stall detection that never changes success into failure.

use std::path::Path;

use navfield::flow::run_agent;
use navfield::sweep::paper_world;
use navfield::{Agent, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Outcome, Scene, World};

use crate::common::{Draws, free_point};

fn load(name: &str) -> World {
    navfield::input::load_world(Path::new(name)).unwrap()
}

fn run2(world: &World, field: Field, flow: FlowParams, start: [f64; 2]) -> navfield::AgentResult {
    run_agent::<2>(&Scene::from_world(world), &field, &flow, start)
}

#[test]
fn outcomes_follow_the_documented_order() {
    let w = load("worlds/flat.toml");
    let field = Field::new(FieldKind::Corrected, None, 20.0);
    let flow = FlowParams::default();
    // Inside the obstacle or outside the workspace: invalid start, never a collision.
    for s in [[0.0, -6.0], [0.0, 25.0], [20.0, 0.0]] {
        let r = run2(&w, field, flow, s);
        assert_eq!((r.outcome, r.steps, r.obstacle), (Outcome::InvalidStart, 0, None), "{s:?}");
    }
    // Within tol of the target: converged at t = 0.
    let r = run2(&w, field, flow, [0.005, 0.0]);
    assert_eq!((r.outcome, r.steps), (Outcome::Converged, 0));
    // No budget: step-limit at t = 0.
    let r = run2(&w, field, FlowParams { max_steps: 0, ..flow }, [5.0, 5.0]);
    assert_eq!((r.outcome, r.steps), (Outcome::StepLimit, 0));
    // One step of length 4 from below the obstacle lands inside it.
    let r = run2(&w, field, FlowParams { eta: 4.0, tol: 0.01, ..flow }, [0.0, -9.5]);
    assert_eq!((r.outcome, r.steps, r.obstacle), (Outcome::Obstacle, 1, Some(0)));
    assert!(r.position[0] == 0.0 && (r.position[1] + 5.5).abs() < 1e-6, "{:?}", r.position);
    // A long step outward past the workspace edge: boundary.
    let r =
        run2(&w, Field::new(FieldKind::Corrected, None, 1e-3), FlowParams { eta: 30.0, ..flow }, [10.0, 0.0]);
    assert_eq!((r.outcome, r.steps), (Outcome::Boundary, 1));
}

#[test]
fn the_obstacle_index_is_the_one_entered() {
    let w = load("worlds/eight.toml");
    let scene = Scene::from_world(&w);
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let flow = FlowParams { eta: 2.0, ..FlowParams::default() };
    let mut seen = std::collections::BTreeSet::new();
    let mut rng = Draws::new(9);
    for _ in 0..2000 {
        let x = free_point(&w, &mut rng, 0.0);
        let r = run_agent::<2>(&scene, &field, &flow, [x[0], x[1]]);
        if let (Outcome::Obstacle, Some(i)) = (r.outcome, r.obstacle) {
            let p = nalgebra::DVector::from_vec(r.position[..2].to_vec());
            assert!(w.obstacles[i as usize].beta(&p) <= 0.0);
            seen.insert(i);
        }
    }
    assert!(seen.len() >= 3, "collisions with {seen:?} only");
}

#[test]
fn in_a_sphere_world_navigation_converges_from_every_start() {
    let w = load("worlds/spheres.toml");
    let scene = Scene::from_world(&w);
    let field = Field::new(FieldKind::Navigation, None, 10.0);
    let mut rng = Draws::new(10);
    for _ in 0..300 {
        let x = free_point(&w, &mut rng, 0.05);
        let r = run_agent::<2>(&scene, &field, &FlowParams::default(), [x[0], x[1]]);
        assert_eq!(r.outcome, Outcome::Converged, "from {x}");
    }
}

#[test]
fn behind_a_flat_obstacle_navigation_stalls_and_corrected_converges() {
    let w = load("worlds/flat.toml");
    assert!(!w.condition(0).holds);
    for k in [5.0, 10.0, 20.0, 40.0] {
        for start in [[0.3, -15.0], [-1.0, -12.0], [2.0, -16.0]] {
            let nav = run2(&w, Field::new(FieldKind::Navigation, None, k), FlowParams::default(), start);
            assert_eq!(nav.outcome, Outcome::Stalled, "navigation k {k} from {start:?}");
            // The trap is behind the obstacle, on the side away from the target.
            assert!(nav.position[0].abs() < 0.5 && nav.position[1] < -7.5, "{:?}", nav.position);
            let cor = run2(&w, Field::new(FieldKind::Corrected, None, k), FlowParams::default(), start);
            assert_eq!(cor.outcome, Outcome::Converged, "corrected k {k} from {start:?}");
        }
    }
}

#[test]
fn stall_detection_changes_no_success_or_failure() {
    // 2000 trajectories of the paper's protocol: random worlds with 2..7 obstacles, both
    // fields, k from the paper's set.
    let ks = [20.0, 40.0, 60.0];
    let mut jobs_on = Vec::new();
    let mut jobs_off = Vec::new();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        for k in ks {
            let field = Field::new(kind, None, k);
            jobs_on.push(Job { field, flow: FlowParams::default() });
            jobs_off.push(Job { field, flow: FlowParams { stall: false, ..FlowParams::default() } });
        }
    }
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    for trial in 0..1000u32 {
        let pw = paper_world(2024, 2 + trial % 6, trial).unwrap();
        scenes.push(Scene::from_world(&pw.world));
        let start = [pw.start[0], pw.start[1], 0.0];
        let k = trial % 3;
        agents.push(Agent { scene: trial, job: k, start });
        agents.push(Agent { scene: trial, job: 3 + k, start });
    }
    assert_eq!(agents.len(), 2000);
    let on =
        CpuBackend::default().run(&Batch::new(scenes.clone(), jobs_on, agents.clone()).unwrap()).unwrap();
    let off = CpuBackend::default().run(&Batch::new(scenes, jobs_off, agents).unwrap()).unwrap();
    let mut stalled = 0;
    for (i, (a, b)) in on.iter().zip(&off).enumerate() {
        assert_eq!(
            a.outcome == Outcome::Converged,
            b.outcome == Outcome::Converged,
            "agent {i}: {a:?} vs {b:?}"
        );
        if a.outcome == Outcome::Stalled {
            stalled += 1;
            assert!(b.steps > a.steps);
        } else {
            assert_eq!(a, b, "agent {i}");
        }
        assert_ne!(b.outcome, Outcome::Stalled);
    }
    assert!(stalled > 20, "only {stalled} agents stalled: the comparison would be empty");
}

/// Starts at and next to the target (the origin) for tolerances far below and far above
/// where `tol^2` underflows or overflows, with their expected outcome at step 0.
pub fn tolerance_cases() -> Vec<(f64, [f64; 3], Outcome)> {
    let mut cases = Vec::new();
    for tol in [1e-30, 1e-160, 1e-200, 1e-300, 1e-310, 5e-324] {
        cases.push((tol, [0.0; 3], Outcome::Converged));
        // Half the radius away along a diagonal, and just beyond it (max_steps 0: a start
        // outside the radius ends at the step limit).
        let d = 0.5 * tol;
        cases.push((tol, [d, d, 0.0], Outcome::Converged));
        if tol >= 1e-300 {
            cases.push((tol, [0.70712 * tol, 0.70712 * tol, 0.0], Outcome::StepLimit));
            cases.push((tol, [0.70709 * tol, 0.70709 * tol, 0.0], Outcome::Converged));
            cases.push((tol, [0.0, 1.0000001 * tol, 0.0], Outcome::StepLimit));
        }
    }
    for tol in [1e150, 1e200, 1e300, f64::MAX] {
        cases.push((tol, [5.0, 5.0, 0.0], Outcome::Converged));
    }
    cases
}

#[test]
fn convergence_is_decided_exactly_for_tiny_and_huge_tol() {
    let world = load("worlds/eight.toml");
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    for (tol, start, want) in tolerance_cases() {
        let flow = FlowParams { tol, max_steps: 0, ..FlowParams::default() };
        let r = run2(&world, field, flow, [start[0], start[1]]);
        assert_eq!((r.outcome, r.steps), (want, 0), "tol {tol:e}, start {start:?}");
    }
}
