//! The fast CPU kernel (SIMD lanes) against the oracle `flow::run_agent`: the same outcome,
//! step count, obstacle and final position, bit for bit, on every instruction set this
//! machine runs, in random worlds, in 3-D, and in batches that mix worlds and jobs.

use std::collections::BTreeSet;
use std::path::Path;

use navfield::engine::simd::Isa;
use navfield::field::{beta_i, pair_reciprocal};
use navfield::sweep::paper_world;
use navfield::{
    Agent, AgentResult, Backend, Batch, CpuBackend, CpuKernel, FlowParams, Job, Outcome, Scene, World,
};

use crate::common::{Draws, all_fields, free_point, to3};

fn isas() -> Vec<Isa> {
    let v: Vec<Isa> = [Isa::Avx512, Isa::Avx2, Isa::Baseline].into_iter().filter(|i| i.available()).collect();
    eprintln!("lanes kernels tested: {:?}", v);
    v
}

fn bits(r: &AgentResult) -> (Outcome, u32, Option<u32>, [u64; 3]) {
    (r.outcome, r.steps, r.obstacle, r.position.map(f64::to_bits))
}

/// Runs `batch` on the oracle and on the lanes kernel of every instruction set (one and two
/// threads), asserts bitwise equality, and returns the oracle's results.
fn assert_lanes_match_oracle(batch: &Batch) -> Vec<AgentResult> {
    let oracle = CpuBackend::reference().run(batch).unwrap();
    assert_eq!(oracle.len(), batch.agents().len());
    for isa in isas() {
        for threads in [1, 2] {
            let lanes =
                CpuBackend::with_threads(threads).with_kernel(CpuKernel::Lanes(isa)).run(batch).unwrap();
            assert_eq!(lanes.len(), oracle.len());
            for (i, (a, b)) in oracle.iter().zip(&lanes).enumerate() {
                assert_eq!(
                    bits(a),
                    bits(b),
                    "agent {i} ({:?}), {isa:?}, {threads} threads: {a:?} vs {b:?}",
                    batch.agents()[i]
                );
            }
        }
    }
    oracle
}

/// Starts: mostly free points, some anywhere in the bounding box (outside the workspace or
/// inside an obstacle: invalid starts) and some next to the target.
fn starts(world: &World, rng: &mut Draws, n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| match i % 10 {
            0 => {
                let r = world.radius0;
                let mut p = [0.0; 3];
                for (d, v) in p.iter_mut().enumerate().take(world.dim) {
                    *v = world.center0[d] + rng.uniform(-r, r);
                }
                p
            }
            1 => {
                let mut p = to3(&world.target);
                p[0] += rng.uniform(-0.02, 0.02);
                p
            }
            _ => to3(&free_point(world, rng, 0.0)),
        })
        .collect()
}

/// Jobs over every field variant, with step budgets and step sizes that make every outcome
/// occur: short budgets end at the step limit, long steps hit obstacles and the boundary,
/// long budgets let trapped navigation agents stall.
fn jobs(k: f64) -> Vec<Job> {
    let mut v = Vec::new();
    for field in all_fields(k) {
        for flow in [
            FlowParams { max_steps: 4000, ..FlowParams::default() },
            FlowParams { eta: 0.5, tol: 0.05, ..FlowParams::default() },
            FlowParams { eta: 0.05, stall: false, max_steps: 1500, ..FlowParams::default() },
            FlowParams { eta: 0.05, ..FlowParams::default() },
        ] {
            v.push(Job { field, flow });
        }
    }
    v
}

fn outcomes(results: &[AgentResult]) -> BTreeSet<Outcome> {
    results.iter().map(|r| r.outcome).collect()
}

#[test]
fn lanes_equal_the_oracle_bit_for_bit_in_random_worlds() {
    let mut rng = Draws::new(61);
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    let jobs = jobs(20.0);
    // One world per obstacle count 1..=12 and 16, 24, 32, a few trials each; every job in
    // every world.
    for (w, m) in (1..=12).chain([16, 24, 32]).flat_map(|m| (0..3).map(move |t| (m, t))).enumerate() {
        let pw = paper_world(2031, m.0, m.1).unwrap();
        for (j, start) in starts(&pw.world, &mut rng, 4 * jobs.len()).into_iter().enumerate() {
            agents.push(Agent { scene: w as u32, job: (j % jobs.len()) as u32, start });
        }
        scenes.push(Scene::from_world(&pw.world));
    }
    let n = agents.len();
    let results = assert_lanes_match_oracle(&Batch::new(scenes, jobs, agents).unwrap());
    assert!(n >= 2800, "{n} agents");
    assert_eq!(outcomes(&results), Outcome::ALL.into_iter().collect(), "not every outcome was compared");
}

#[test]
fn lanes_equal_the_oracle_bit_for_bit_in_3d() {
    let world = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let mut rng = Draws::new(62);
    let jobs: Vec<Job> = [8.0, 30.0].into_iter().flat_map(jobs).collect();
    let agents: Vec<Agent> = starts(&world, &mut rng, 1500)
        .into_iter()
        .enumerate()
        .map(|(i, start)| Agent { scene: 0, job: (i % jobs.len()) as u32, start })
        .collect();
    let results =
        assert_lanes_match_oracle(&Batch::new(vec![Scene::from_world(&world)], jobs, agents).unwrap());
    let seen = outcomes(&results);
    for o in [Outcome::Converged, Outcome::Obstacle, Outcome::StepLimit, Outcome::InvalidStart] {
        assert!(seen.contains(&o), "no {o} among {seen:?}");
    }
}

#[test]
fn lanes_equal_the_oracle_on_a_batch_mixing_many_worlds_and_jobs() {
    // Agents of 300 worlds with 2..9 obstacles and 32 jobs, in random order: lanes of one
    // chunk run different worlds and parameters side by side.
    let mut rng = Draws::new(63);
    let jobs: Vec<Job> = [5.0, 25.0].into_iter().flat_map(jobs).collect();
    let worlds: Vec<World> = (0..300u32).map(|t| paper_world(77, 2 + t % 8, t).unwrap().world).collect();
    let mut agents = Vec::new();
    for _ in 0..3000 {
        let w = (rng.uniform(0.0, 1.0) * worlds.len() as f64) as usize;
        let j = (rng.uniform(0.0, 1.0) * jobs.len() as f64) as usize;
        let start = starts(&worlds[w], &mut rng, 3)[2];
        agents.push(Agent { scene: w as u32, job: j as u32, start });
    }
    let scenes = worlds.iter().map(Scene::from_world).collect();
    let results = assert_lanes_match_oracle(&Batch::new(scenes, jobs, agents).unwrap());
    assert!(outcomes(&results).len() >= 5, "{:?}", outcomes(&results));
}

#[test]
fn lanes_equal_the_oracle_where_pairs_of_factors_leave_the_paired_range() {
    // Lengths scaled by 2^48 (and 2^-48) scale beta_i by 2^96, so some pair products of a
    // lane fall outside [2^-200, 2^200] and others inside: lanes of one vector take both of
    // `field_h`'s branches. eta and tol scale with the lengths, so agents still move.
    let mut rng = Draws::new(64);
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    let mut jobs = Vec::new();
    let (mut paired, mut unpaired) = (0, 0);
    for (w, j) in [48i32, -48].into_iter().enumerate() {
        let s = 2f64.powi(j);
        for field in all_fields(20.0) {
            let flow = FlowParams { eta: 0.05 * s, tol: 0.05 * s, max_steps: 3000, ..FlowParams::default() };
            jobs.push(Job { field, flow });
        }
        let world = paper_world(2032, 9, w as u32).unwrap().world;
        let mut scene = Scene::from_world(&world);
        scene.center0 = scene.center0.map(|v| v * s);
        scene.radius0_sq *= s * s;
        scene.target = scene.target.map(|v| v * s);
        for ob in &mut scene.obstacles {
            ob.center = ob.center.map(|v| v * s);
            ob.r2 *= s * s;
        }
        for (i, start) in starts(&world, &mut rng, 600).into_iter().enumerate() {
            let start = start.map(|v| v * s);
            let x = [start[0], start[1]];
            for p in scene.obstacles.chunks_exact(2) {
                match pair_reciprocal(beta_i(&x, &p[0]), beta_i(&x, &p[1])) {
                    Some(_) => paired += 1,
                    None => unpaired += 1,
                }
            }
            agents.push(Agent { scene: w as u32, job: (4 * w + i % 4) as u32, start });
        }
        scenes.push(scene);
    }
    assert!(paired > 500 && unpaired > 500, "{paired} paired, {unpaired} unpaired starting pairs");
    let results = assert_lanes_match_oracle(&Batch::new(scenes, jobs, agents).unwrap());
    assert!(results.iter().any(|r| r.outcome == Outcome::Converged && r.steps > 100));
}

#[test]
fn lanes_decide_convergence_like_the_oracle_for_tiny_and_huge_tol() {
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = navfield::Field::new(navfield::FieldKind::Corrected, None, 15.0);
    let cases = crate::flow::tolerance_cases();
    let mut jobs = Vec::new();
    let mut agents = Vec::new();
    let mut want = Vec::new();
    for (i, (tol, start, outcome)) in cases.iter().enumerate() {
        // At step 0 (the expected outcome), and over a few hundred steps from the same
        // start and from a start away from the target (oracle and lanes alike).
        for max_steps in [0, 300] {
            jobs.push(Job { field, flow: FlowParams { tol: *tol, max_steps, ..FlowParams::default() } });
            let job = (2 * i + usize::from(max_steps > 0)) as u32;
            for s in [*start, [3.0, -2.0, 0.0]] {
                agents.push(Agent { scene: 0, job, start: s });
                want.push((max_steps == 0 && s == *start).then_some(*outcome));
            }
        }
    }
    let batch = Batch::new(vec![Scene::from_world(&world)], jobs, agents).unwrap();
    let results = assert_lanes_match_oracle(&batch);
    for (r, w) in results.iter().zip(&want) {
        if let Some(w) = w {
            assert_eq!((r.outcome, r.steps), (*w, 0), "{r:?}");
        }
    }
}

#[test]
fn lanes_equal_the_oracle_stopping_at_known_equilibria() {
    // The shipped world and generated ones, each field with its own points to stop at (a
    // job per world and field), and one job without: chunks with and without points, and
    // lanes of one chunk stopping at different points.
    let mut rng = Draws::new(65);
    let (mut scenes, mut jobs, mut stops, mut agents) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (world, field, _) in crate::stops::stop_worlds() {
        let points = navfield::stops::StopPoints::find(&world, &field).unwrap().points;
        for (job_stops, steps) in [(points, 20_000), (Vec::new(), 6_000)] {
            let (s, j) = (scenes.len() as u32, jobs.len() as u32);
            for start in starts(&world, &mut rng, 60) {
                agents.push(Agent { scene: s, job: j, start });
            }
            jobs.push(Job { field, flow: FlowParams { max_steps: steps, ..FlowParams::default() } });
            stops.push(job_stops);
        }
        scenes.push(Scene::from_world(&world));
        scenes.push(Scene::from_world(&world));
    }
    let batch = Batch::new(scenes, jobs, agents).unwrap().with_stops(stops.clone()).unwrap();
    let results = assert_lanes_match_oracle(&batch);
    // Some agents stopped at a point, before the stall detector could have said so.
    let early = results
        .iter()
        .zip(batch.agents())
        .filter(|(r, a)| {
            r.outcome == Outcome::Stalled
                && !stops[a.job as usize].is_empty()
                && r.steps < navfield::consts::STALL_WINDOW * navfield::consts::STALL_WINDOWS
        })
        .count();
    assert!(early >= 20, "{early} agents stopped at known equilibria");
}
