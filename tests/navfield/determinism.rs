//! Same inputs, same outputs: across thread counts, and for the seeded generator.

use navfield::sweep::paper_world;
use navfield::{Agent, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Scene};

use crate::common::{Draws, free_point, to3};

#[test]
fn a_batch_gives_identical_results_on_one_and_two_threads() {
    let mut rng = Draws::new(12);
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    let jobs: Vec<Job> = [FieldKind::Navigation, FieldKind::Corrected]
        .into_iter()
        .map(|kind| Job { field: Field::new(kind, None, 25.0), flow: FlowParams::default() })
        .collect();
    for trial in 0..40u32 {
        let pw = paper_world(99, 3 + trial % 4, trial).unwrap();
        for _ in 0..10 {
            let x = free_point(&pw.world, &mut rng, 0.0);
            agents.push(Agent { scene: trial, job: (agents.len() % 2) as u32, start: to3(&x) });
        }
        scenes.push(Scene::from_world(&pw.world));
    }
    let batch = Batch::new(scenes, jobs, agents).unwrap();
    let one = CpuBackend::with_threads(1).run(&batch).unwrap();
    let two = CpuBackend::with_threads(2).run(&batch).unwrap();
    assert_eq!(one.len(), 400);
    assert_eq!(one, two);
}

#[test]
fn the_generator_gives_a_fixed_world_for_a_fixed_seed() {
    let expected = std::fs::read_to_string("tests/data/random-m4-seed7.toml").unwrap();
    assert_eq!(paper_world(7, 4, 0).unwrap().world.to_toml(), expected);
    // Trials and obstacle counts are separate streams.
    let a = paper_world(7, 4, 1).unwrap().world.to_toml();
    let b = paper_world(7, 5, 0).unwrap().world.to_toml();
    assert!(a != expected && b != expected && a != b);
}

#[test]
fn a_batch_rejects_mixed_dimensions_and_bad_indices() {
    let w2 = paper_world(1, 2, 0).unwrap().world;
    let w3 = navfield::input::load_world(std::path::Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let job = Job { field: Field::new(FieldKind::Corrected, None, 10.0), flow: FlowParams::default() };
    let agent = Agent { scene: 0, job: 0, start: [0.0; 3] };
    assert!(
        Batch::new(vec![Scene::from_world(&w2), Scene::from_world(&w3)], vec![job], vec![agent]).is_err()
    );
    assert!(Batch::new(vec![Scene::from_world(&w2)], vec![job], vec![Agent { job: 1, ..agent }]).is_err());
    let bad = Job { flow: FlowParams { eta: -1.0, ..FlowParams::default() }, ..job };
    assert!(Batch::new(vec![Scene::from_world(&w2)], vec![bad], vec![agent]).is_err());
}
