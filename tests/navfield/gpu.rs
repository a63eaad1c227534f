//! The GPU backend against the f64 CPU path, on the same inputs. Without an adapter these
//! tests print a note and pass, except with NAVFIELD_REQUIRE_GPU=1 (as in CI), where a
//! missing adapter fails them.

use std::path::Path;

use navfield::Grid;
use navfield::engine::gpu::GpuBackend;
use navfield::sweep::paper_world;
use navfield::{
    Agent, AgentResult, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Outcome, Scene, World,
};

use crate::common::{Draws, all_fields, free_point, to3};

/// The GPU backend, or `None` (with a note) where there is no adapter.
pub fn gpu() -> Option<GpuBackend> {
    match GpuBackend::new() {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("NAVFIELD_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("NAVFIELD_REQUIRE_GPU=1 but no GPU backend: {e}");
            }
            // Straight to stderr, past the test harness's capture, once per run.
            static NOTE: std::sync::Once = std::sync::Once::new();
            NOTE.call_once(|| {
                use std::io::Write;
                let _ = writeln!(std::io::stderr(), "note: skipping the GPU tests: {e}");
            });
            None
        }
    }
}

/// `stalled` and `step-limit` are one failure class when comparing backends.
fn class(o: Outcome) -> Outcome {
    if o == Outcome::Stalled { Outcome::StepLimit } else { o }
}

pub(crate) fn grid_batch(world: &World, field: Field, n: u32, flow: FlowParams) -> Batch {
    let r = world.radius0;
    let (cx, cy) = (world.center0[0], world.center0[1]);
    let grid = Grid::planar(cx - r, cx + r, cy - r, cy + r, n, n).unwrap();
    let agents = grid.points().into_iter().map(|start| Agent { scene: 0, job: 0, start }).collect();
    Batch::new(vec![Scene::from_world(world)], vec![Job { field, flow }], agents).unwrap()
}

/// How two runs of the same batch compare.
#[derive(Debug)]
struct Agreement {
    /// Fraction of agents with the same outcome class.
    outcomes: f64,
    /// Among agents converged in both: the fraction whose steps differ by more than 1% (and
    /// more than one step), and the relative difference of their total steps.
    steps_off: f64,
    total_steps: f64,
}

fn agreement(a: &[AgentResult], b: &[AgentResult]) -> Agreement {
    let same = a.iter().zip(b).filter(|(x, y)| class(x.outcome) == class(y.outcome)).count();
    let both: Vec<(u32, u32)> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.outcome == Outcome::Converged && y.outcome == Outcome::Converged)
        .map(|(x, y)| (x.steps, y.steps))
        .collect();
    let off =
        both.iter().filter(|(x, y)| x.abs_diff(*y) > 1 && x.abs_diff(*y) as f64 > 0.01 * *x as f64).count();
    let (sa, sb) = both.iter().fold((0u64, 0u64), |(p, q), (x, y)| (p + *x as u64, q + *y as u64));
    Agreement {
        outcomes: same as f64 / a.len() as f64,
        steps_off: off as f64 / both.len().max(1) as f64,
        total_steps: (sa as f64 - sb as f64).abs() / sa.max(1) as f64,
    }
}

/// Writes the two label images side by side under target/test-failures, for a person to
/// compare, and returns where.
fn write_comparison(name: &str, n: u32, want: &[AgentResult], got: &[AgentResult]) -> String {
    use navfield::render::colormap::{attractor_colour, failure_colour};
    let colour = |r: &AgentResult| match r.outcome {
        Outcome::Converged => attractor_colour(0),
        Outcome::Stalled => attractor_colour(1),
        o => failure_colour(o),
    };
    let mut img = image::RgbImage::new(2 * n + 4, n);
    for (i, (w, g)) in want.iter().zip(got).enumerate() {
        let (x, y) = (i as u32 % n, i as u32 / n);
        img.put_pixel(x, y, colour(w));
        img.put_pixel(n + 4 + x, y, colour(g));
    }
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("test-failures");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}-cpu-left-gpu-right.png"));
    img.save(&path).unwrap();
    path.display().to_string()
}

impl Agreement {
    /// At least 99% of outcomes agree; converged agents' steps agree within 1% except for a
    /// few short runs near an anisotropic target, where the discrete flow zig-zags and f32
    /// rounding shifts the last crossing of the success radius by a few steps.
    fn assert_close(&self, what: &str) {
        eprintln!("{what}: {self:?}");
        assert!(self.outcomes >= 0.99, "{what}: {self:?}");
        assert!(self.steps_off <= 1e-3 && self.total_steps <= 1e-3, "{what}: {self:?}");
    }
}

fn random_worlds() -> Vec<World> {
    let mut worlds: Vec<World> = (0..4).map(|t| paper_world(31, 3 + t, t).unwrap().world).collect();
    worlds.push(navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap());
    worlds
}

#[test]
fn field_values_agree_with_the_f64_path() {
    let Some(gpu) = gpu() else { return };
    let cpu = CpuBackend::default();
    let mut rng = Draws::new(40);
    let mut worst = (0.0f64, 0.0f64);
    let mut worst_at = String::new();
    for world in random_worlds() {
        let scene = Scene::from_world(&world);
        let points: Vec<[f64; 3]> = (0..10_000).map(|_| to3(&free_point(&world, &mut rng, 0.0))).collect();
        for field in all_fields(rng.uniform(5.0, 40.0)) {
            let want = cpu.sample(&scene, &field, &points).unwrap();
            let got = gpu.sample(&scene, &field, &points).unwrap();
            for (w, g) in want.iter().zip(&got) {
                assert!(w.free && g.free);
                let dir: f64 = (0..3).map(|d| (w.direction[d] - g.direction[d]).powi(2)).sum::<f64>().sqrt();
                // log|g| holds k log beta_i terms: f32 rounding of beta_i enters times k.
                let norm = (w.log_norm - g.log_norm).abs() / field.k.max(1.0);
                if norm > worst.1 {
                    worst_at = format!("{} k {} log|g| {}", field.kind.name(), field.k, w.log_norm);
                }
                worst = (worst.0.max(dir), worst.1.max(norm));
            }
        }
    }
    eprintln!(
        "worst direction error {:e}, worst log|g| error per unit of k {:e} ({worst_at})",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-4 && worst.1 < 2e-5, "{worst:?}");
}

#[test]
fn rasters_agree_with_the_f64_path() {
    let Some(gpu) = gpu() else { return };
    let cpu = CpuBackend::default();
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let scene = Scene::from_world(&world);
    let grid = Grid::planar(-20.0, 20.0, -20.0, 20.0, 160, 120).unwrap();
    for field in all_fields(15.0) {
        let want = cpu.raster(&scene, &field, &grid).unwrap();
        let got = gpu.raster(&scene, &field, &grid).unwrap();
        assert_eq!(want.len(), got.len());
        let mut compared = 0;
        for (w, g) in want.iter().zip(&got) {
            if !(w.free && g.free) {
                continue;
            }
            compared += 1;
            let dir: f64 = (0..3).map(|d| (w.direction[d] - g.direction[d]).powi(2)).sum::<f64>().sqrt();
            assert!(dir < 1e-3 && (w.log_norm - g.log_norm).abs() < 1e-3, "{w:?} vs {g:?}");
            assert!((w.log_phi - g.log_phi).abs() < 1e-3 * (1.0 + w.log_phi.abs()), "{w:?} vs {g:?}");
        }
        // Free-space membership differs at most on a few pixels on the boundaries.
        let differ = want.iter().zip(&got).filter(|(w, g)| w.free != g.free).count();
        assert!(differ <= 5 && compared > grid.len() / 2, "{differ} pixels differ, {compared} compared");
    }
}

#[test]
fn outcomes_on_a_grid_agree_with_the_f64_path() {
    let Some(gpu) = gpu() else { return };
    let cpu = CpuBackend::default();
    let worlds = [
        navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap(),
        paper_world(5, 5, 1).unwrap().world,
        paper_world(6, 7, 2).unwrap().world,
    ];
    for (w, world) in worlds.iter().enumerate() {
        for kind in [FieldKind::Navigation, FieldKind::Corrected] {
            let batch = grid_batch(world, Field::new(kind, None, 20.0), 256, FlowParams::default());
            let want = cpu.run(&batch).unwrap();
            let got = gpu.run(&batch).unwrap();
            let a = agreement(&want, &got);
            if a.outcomes < 0.99 {
                let picture = write_comparison(&format!("world{w}-{}", kind.name()), 256, &want, &got);
                panic!("world {w} {kind:?}: {a:?}; both label maps: {picture}");
            }
            a.assert_close(&format!("world {w} {kind:?}"));
        }
    }
}

/// `world` moved by `offset` (2-D): the same geometry far from the origin.
pub(crate) fn translated(world: &World, offset: [f64; 2]) -> World {
    let shift = |v: &mut nalgebra::DVector<f64>| {
        v[0] += offset[0];
        v[1] += offset[1];
    };
    let mut w = world.clone();
    shift(&mut w.center0);
    shift(&mut w.target);
    for o in &mut w.obstacles {
        shift(&mut o.center);
    }
    w
}

#[test]
fn a_world_far_from_the_origin_agrees_with_the_f64_path_as_near_it() {
    // At |x| of about 5000 an f32 ulp is 5e-4, a twentieth of a step: positions relative
    // to the target keep the flow's f32 arithmetic as fine as near the origin.
    let Some(gpu) = gpu() else { return };
    let cpu = CpuBackend::default();
    let worlds = [
        navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap(),
        paper_world(5, 5, 1).unwrap().world,
    ];
    for (w, world) in worlds.iter().enumerate() {
        let far = translated(world, [3000.0, -4000.0]);
        for kind in [FieldKind::Navigation, FieldKind::Corrected] {
            let field = Field::new(kind, None, 20.0);
            let near = grid_batch(world, field, 128, FlowParams::default());
            let moved = grid_batch(&far, field, 128, FlowParams::default());
            let want = cpu.run(&moved).unwrap();
            // The f64 path itself barely notices the move.
            agreement(&cpu.run(&near).unwrap(), &want)
                .assert_close(&format!("world {w} {kind:?}, f64 moved"));
            let got = gpu.run(&moved).unwrap();
            let a = agreement(&want, &got);
            if a.outcomes < 0.99 {
                let picture = write_comparison(&format!("far-world{w}-{}", kind.name()), 128, &want, &got);
                panic!("world {w} {kind:?} at (3000, -4000): {a:?}; both label maps: {picture}");
            }
            a.assert_close(&format!("world {w} {kind:?} at (3000, -4000)"));
            // Final positions come back in world coordinates.
            for (x, y) in want
                .iter()
                .zip(&got)
                .filter(|(x, y)| x.outcome == Outcome::Converged && y.outcome == x.outcome)
            {
                let d = ((x.position[0] - y.position[0]).powi(2) + (x.position[1] - y.position[1]).powi(2))
                    .sqrt();
                assert!(d < 2.0 * 0.01, "{x:?} vs {y:?}");
            }
        }
    }
}

#[test]
fn a_batch_of_1000_worlds_equals_the_worlds_run_one_by_one() {
    let Some(gpu) = gpu() else { return };
    let mut rng = Draws::new(41);
    let flow = FlowParams { max_steps: 3_000, ..FlowParams::default() };
    let jobs = vec![
        Job { field: Field::new(FieldKind::Navigation, None, 20.0), flow },
        Job { field: Field::new(FieldKind::Corrected, Some(true), 30.0), flow },
    ];
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    for t in 0..1000u32 {
        let pw = paper_world(77, 2 + t % 6, t).unwrap();
        for j in 0..2u32 {
            let start = if j == 0 {
                [pw.start[0], pw.start[1], 0.0]
            } else {
                to3(&free_point(&pw.world, &mut rng, 0.0))
            };
            agents.push(Agent { scene: t, job: j, start });
        }
        scenes.push(Scene::from_world(&pw.world));
    }
    let mixed = gpu.run(&Batch::new(scenes.clone(), jobs.clone(), agents.clone()).unwrap()).unwrap();
    for (t, scene) in scenes.iter().enumerate() {
        let own: Vec<Agent> = agents[2 * t..2 * t + 2].iter().map(|a| Agent { scene: 0, ..*a }).collect();
        let alone = gpu.run(&Batch::new(vec![scene.clone()], jobs.clone(), own).unwrap()).unwrap();
        assert_eq!(alone, mixed[2 * t..2 * t + 2], "world {t}");
    }
}

#[test]
fn tiles_give_the_same_results_as_one_binding() {
    let Some(mut gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let flow = FlowParams { max_steps: 4_000, ..FlowParams::default() };
    let batch = grid_batch(&world, Field::new(FieldKind::Navigation, None, 15.0), 120, flow);
    let whole = gpu.run(&batch).unwrap();
    gpu.max_tile = Some(1_000);
    let tiled = gpu.run(&batch).unwrap();
    assert_eq!(whole, tiled);
    let scene = Scene::from_world(&world);
    let grid = Grid::planar(-20.0, 20.0, -20.0, 20.0, 70, 50).unwrap();
    let field = Field::new(FieldKind::Corrected, None, 15.0);
    gpu.max_tile = Some(333);
    let tiled = gpu.raster(&scene, &field, &grid).unwrap();
    gpu.max_tile = None;
    let whole = gpu.raster(&scene, &field, &grid).unwrap();
    for (a, b) in whole.iter().zip(&tiled) {
        assert!(a.free == b.free && (!a.free || a == b));
    }
}

/// Batches run as a stream (two tiles in flight, a tile starting beside one still running)
/// give each batch what it gives alone, handed back in order: batches of several tiles, of
/// one agent and of none, in two worlds and both fields, with points to stop at.
#[test]
fn a_stream_of_batches_gives_each_batch_its_own_results() {
    let Some(mut gpu) = gpu() else { return };
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let paper = paper_world(3, 5, 0).unwrap().world;
    let flow = FlowParams { max_steps: 3_000, ..FlowParams::default() };
    let nav = grid_batch(&eight, Field::new(FieldKind::Navigation, None, 15.0), 60, flow);
    let field = Field::new(FieldKind::Corrected, None, 20.0);
    let stops = navfield::stops::StopPoints::find(&paper, &field).unwrap();
    let cor = grid_batch(&paper, field, 50, flow).with_stops(vec![stops.points.clone()]).unwrap();
    let parts = [
        nav.part(0..1500),
        nav.part(1500..1500),
        cor.part(0..2500),
        nav.part(1500..1501),
        nav.part(1501..3600),
        cor.part(2490..2497),
    ];
    let alone: Vec<Vec<AgentResult>> = parts.iter().map(|b| gpu.run(b).unwrap()).collect();
    gpu.max_tile = Some(700);
    let mut given = parts.iter().cloned();
    let mut got = Vec::new();
    gpu.run_stream(&mut || Ok(given.next()), &mut |r| {
        got.push(r);
        Ok(())
    })
    .unwrap();
    assert_eq!(got.len(), parts.len());
    for (i, (a, g)) in alone.iter().zip(&got).enumerate() {
        assert_eq!(a, g, "batch {i}");
    }
    // The outcomes are the oracle's, where the flow is not stopped near a step limit.
    let cpu = CpuBackend::reference().run(&parts[2]).unwrap();
    assert!(agreement(&cpu, &got[2]).outcomes > 0.99, "{:?}", agreement(&cpu, &got[2]));
    // A failing caller ends the stream with its error; so does a batch of another dimension.
    let mut given = parts.iter().cloned();
    let mut calls = 0;
    let failed = gpu.run_stream(&mut || Ok(given.next()), &mut |_| {
        calls += 1;
        match calls {
            2 => Err(navfield::engine::Error::Interrupted),
            _ => Ok(()),
        }
    });
    assert!(matches!(failed, Err(navfield::engine::Error::Interrupted)) && calls == 2, "{failed:?}");
    let three = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let job = Job { field: Field::new(FieldKind::Navigation, None, 4.0), flow };
    let one3 = Batch::new(
        vec![Scene::from_world(&three)],
        vec![job],
        vec![Agent { scene: 0, job: 0, start: to3(&free_point(&three, &mut Draws::new(7), 0.5)) }],
    )
    .unwrap();
    let mut given = [parts[0].clone(), one3].into_iter();
    let mixed = gpu.run_stream(&mut || Ok(given.next()), &mut |_| Ok(()));
    assert!(
        matches!(mixed, Err(navfield::engine::Error::Input(ref e)) if e.contains("dimension")),
        "{mixed:?}"
    );
}

#[test]
fn three_d_worlds_run_on_the_gpu() {
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let mut rng = Draws::new(42);
    let agents: Vec<Agent> = (0..500)
        .map(|_| Agent { scene: 0, job: 0, start: to3(&free_point(&world, &mut rng, 0.0)) })
        .collect();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let job = Job { field: Field::new(kind, None, 20.0), flow: FlowParams::default() };
        let batch = Batch::new(vec![Scene::from_world(&world)], vec![job], agents.clone()).unwrap();
        agreement(&CpuBackend::default().run(&batch).unwrap(), &gpu.run(&batch).unwrap())
            .assert_close(&format!("3-D {kind:?}"));
    }
}

#[test]
fn simulate_runs_on_the_gpu_backend() {
    if gpu().is_none() {
        return;
    }
    let run = |backend: &str| {
        let o = std::process::Command::new(crate::common::navfield_bin())
            .args([
                "simulate",
                "worlds/eight.toml",
                "--backend",
                backend,
                "--start",
                "0.5,16",
                "--start",
                "9,-15",
            ])
            .args(["--start", "-11,-12.5", "--field", "corrected", "--k", "15"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8(o.stdout).unwrap();
        text.lines().skip(1).map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",")).collect::<Vec<_>>()
    };
    assert_eq!(run("gpu"), run("cpu"));
}

#[test]
fn a_sweep_on_the_gpu_agrees_with_the_cpu() {
    let Some(gpu) = gpu() else { return };
    use navfield::sweep::plan::{SweepField, SweepPlan};
    use navfield::sweep::trials::run_units;
    let plan = SweepPlan {
        seed: 5,
        ms: vec![2, 4, 7],
        trials: 40,
        fields: SweepField::ALL.to_vec(),
        ks: vec![20.0, 60.0],
        etas: vec![0.01],
        flow: FlowParams::default(),
        tol: None,
        critical_k: false,
    };
    let cpu = run_units(&plan, &plan.units(), &|_| false, &CpuBackend::default()).unwrap();
    let got = run_units(&plan, &plan.units(), &|_| false, &gpu).unwrap();
    let same = cpu.iter().zip(&got).filter(|(a, b)| class(a.outcome) == class(b.outcome)).count();
    let share = same as f64 / cpu.len() as f64;
    eprintln!("sweep: {same} of {} trial outcomes agree", cpu.len());
    assert!(share >= 0.99, "{share}");
}

#[test]
fn gpu_trajectories_follow_the_cpu_ones() {
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let starts = [[0.5, 16.0, 0.0], [9.0, -15.0, 0.0], [-11.0, -12.5, 0.0], [16.0, 5.0, 0.0]];
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let job = Job { field: Field::new(kind, None, 15.0), flow: FlowParams::default() };
        let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
        let batch = Batch::new(vec![Scene::from_world(&world)], vec![job], agents).unwrap();
        let cpu = CpuBackend::default().trace(&batch, 50).unwrap();
        let got = gpu.trace(&batch, 50).unwrap();
        for ((cp, cr), (gp, gr)) in cpu.iter().zip(&got) {
            assert_eq!(cr.outcome, gr.outcome);
            // Same sampling: every 50th step and the end.
            assert!(gp.iter().all(|(t, _)| t % 50 == 0 || *t == gr.steps));
            // Compare where both have the step: f32 paths stay within a few step sizes of the
            // f64 ones (agents oscillating at a minimum may be in opposite phases).
            for (t, p) in gp {
                if let Some((_, q)) = cp.iter().find(|(s, _)| s == t) {
                    let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt();
                    assert!(d < 5.0 * 0.01, "{kind:?} step {t}: {p:?} vs {q:?}");
                }
            }
            // And the traced results are those of a plain run.
            assert_eq!(
                gr.outcome,
                gpu.run(&batch).unwrap()[cpu.iter().position(|(p, _)| p == cp).unwrap()].outcome
            );
        }
    }
}

#[test]
fn the_gpu_decides_convergence_exactly_for_tiny_and_huge_tol() {
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Corrected, None, 15.0);
    // In f32, tol^2 underflows below about 1e-19; tols below f32's range ask for |x - x*| = 0.
    let mut cases = Vec::new();
    for tol in [1e-19, 1e-30, 1e-36] {
        cases.push((tol, [0.0; 3], Outcome::Converged));
        cases.push((tol, [0.5 * tol, 0.5 * tol, 0.0], Outcome::Converged));
        cases.push((tol, [0.70 * tol, 0.70 * tol, 0.0], Outcome::Converged));
        cases.push((tol, [0.71 * tol, 0.71 * tol, 0.0], Outcome::StepLimit));
        cases.push((tol, [0.0, 1.01 * tol, 0.0], Outcome::StepLimit));
    }
    for tol in [1e-45, 1e-160, 1e-200] {
        cases.push((tol, [0.0; 3], Outcome::Converged));
        cases.push((tol, [0.0, 1e-30, 0.0], Outcome::StepLimit));
    }
    for tol in [1e30, 1e38, 1e39, 1e300] {
        cases.push((tol, [5.0, 5.0, 0.0], Outcome::Converged));
    }
    let jobs = cases
        .iter()
        .map(|(tol, _, _)| Job {
            field,
            flow: FlowParams { tol: *tol, max_steps: 0, ..FlowParams::default() },
        })
        .collect();
    let agents =
        cases.iter().enumerate().map(|(i, c)| Agent { scene: 0, job: i as u32, start: c.1 }).collect();
    let results = gpu.run(&Batch::new(vec![Scene::from_world(&world)], jobs, agents).unwrap()).unwrap();
    for (r, (tol, start, want)) in results.iter().zip(&cases) {
        assert_eq!((r.outcome, r.steps), (*want, 0), "tol {tol:e}, start {start:?}");
    }
}

/// A long job: a grid of agents with a large step budget.
fn long_batch() -> Batch {
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let flow = FlowParams { max_steps: 50_000, stall: false, ..FlowParams::default() };
    grid_batch(&world, Field::new(FieldKind::Navigation, None, 15.0), 256, flow)
}

#[test]
fn a_wait_past_the_timeout_is_a_gpu_error() {
    let Some(mut gpu) = gpu() else { return };
    gpu.set_timeout(std::time::Duration::from_millis(1));
    let e = gpu.run(&long_batch()).unwrap_err();
    assert!(matches!(e, navfield::engine::Error::Gpu(_)), "{e:?}");
    assert!(e.to_string().contains("NAVFIELD_GPU_TIMEOUT_MS"), "{e}");
}

#[test]
fn the_cli_exits_1_when_the_gpu_times_out_and_2_on_a_bad_timeout() {
    if gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.png");
    let run = |var: &str, value: &str| {
        std::process::Command::new(crate::common::navfield_bin())
            .args(["basin", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "200"])
            .args(["--backend", "gpu", "--quiet", "--out", out.to_str().unwrap()])
            .env(var, value)
            .output()
            .unwrap()
    };
    for (var, value, code, mention) in [
        ("NAVFIELD_GPU_TIMEOUT_MS", "1", 1, "NAVFIELD_GPU_TIMEOUT_MS"),
        ("NAVFIELD_GPU_TIMEOUT_MS", "soon", 2, "NAVFIELD_GPU_TIMEOUT_MS=soon"),
        ("NAVFIELD_GPU_DISPATCH_MS", "0", 2, "NAVFIELD_GPU_DISPATCH_MS=0"),
    ] {
        let o = run(var, value);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{err}");
        assert!(err.starts_with("error: ") && err.contains(mention) && !err.contains("panicked"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn a_lost_device_is_a_gpu_error_not_a_panic() {
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let small = grid_batch(&world, field, 8, FlowParams { max_steps: 100, ..FlowParams::default() });
    gpu.run(&small).unwrap();
    gpu.context().destroy_device();
    for e in [
        gpu.run(&small).unwrap_err(),
        gpu.raster(
            &Scene::from_world(&world),
            &field,
            &Grid::planar(-20.0, 20.0, -20.0, 20.0, 8, 8).unwrap(),
        )
        .unwrap_err(),
    ] {
        assert!(matches!(e, navfield::engine::Error::Gpu(_)) && e.to_string().contains("lost"), "{e:?}");
    }
}

#[test]
fn worlds_beyond_f32_are_refused_on_the_gpu_not_run_to_nan() {
    let Some(gpu) = gpu() else { return };
    // Valid in f64, each beyond f32 in another way: A's entries, the barriers' values over
    // the workspace, and r^2 below f32's normal range.
    for obstacle in [
        "A = [[1e200, 0.0], [0.0, 1e200]]\nr = 2e100",
        "A = [[1e36, 0.0], [0.0, 1e36]]\nr = 2e18",
        "A = [[1e-60, 0.0], [0.0, 1e-60]]\nr = 2e-30",
    ] {
        let text = format!(
            "[workspace]\ncenter = [0.0, 0.0]\nradius = 20.0\n\n[potential]\ntarget = [5.0, 5.0]\n\n[[obstacles]]\ncenter = [-5.0, 0.0]\n{obstacle}\n"
        );
        let world = World::from_toml(&text).unwrap();
        let field = Field::new(FieldKind::Corrected, None, 10.0);
        let batch = grid_batch(&world, field, 4, FlowParams { max_steps: 100, ..FlowParams::default() });
        let e = gpu.run(&batch).unwrap_err();
        assert!(
            matches!(e, navfield::engine::Error::Input(_)) && e.to_string().contains("--backend cpu"),
            "{e}"
        );
        // The CPU path runs it.
        assert!(CpuBackend::default().run(&batch).is_ok());
    }
}

#[test]
fn the_gpu_stops_at_known_equilibria_as_the_oracle_does() {
    // Grids of eight.toml and a generated world, each field with its own points: outcomes
    // (stalled and step-limit apart here) agree with the oracle's, and the agents the oracle
    // stops at a point early the GPU stops early too.
    let Some(gpu) = gpu() else { return };
    let oracle = CpuBackend::reference();
    let worlds = [
        navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap(),
        paper_world(1, 6, 0).unwrap().world,
    ];
    let mut early = 0;
    for (w, world) in worlds.iter().enumerate() {
        for kind in [FieldKind::Navigation, FieldKind::Corrected] {
            let field = Field::new(kind, None, 15.0);
            let points = navfield::stops::StopPoints::find(world, &field).unwrap().points;
            let batch = grid_batch(world, field, 96, FlowParams::default()).with_stops(vec![points]).unwrap();
            let want = oracle.run(&batch).unwrap();
            let got = gpu.run(&batch).unwrap();
            let same = want.iter().zip(&got).filter(|(a, b)| a.outcome == b.outcome).count();
            let what = format!("world {w} {kind:?}");
            if (same as f64) < 0.99 * want.len() as f64 {
                let picture = write_comparison(&what.replace(' ', "-"), 96, &want, &got);
                panic!("{what}: {same} of {} outcomes agree; both label maps: {picture}", want.len());
            }
            let limit = navfield::consts::STALL_WINDOW * navfield::consts::STALL_WINDOWS;
            for (a, b) in want.iter().zip(&got) {
                if a.outcome == Outcome::Stalled && a.steps < limit && b.outcome == Outcome::Stalled {
                    assert!(b.steps < limit, "{what}: oracle stopped at {}, gpu at {}", a.steps, b.steps);
                    early += 1;
                }
            }
            agreement(&want, &got).assert_close(&what);
        }
    }
    assert!(early >= 100, "only {early} agents stopped early");
}

#[test]
fn phases_add_up_and_timestamps_time_the_kernel_within_the_dispatches() {
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let flow = FlowParams { max_steps: 5_000, ..FlowParams::default() };
    let batch = grid_batch(&world, Field::new(FieldKind::Corrected, None, 15.0), 48, flow);
    let started = std::time::Instant::now();
    gpu.run(&batch).unwrap();
    let wall = started.elapsed();
    let phases: std::collections::HashMap<&str, std::time::Duration> = gpu.phases().into_iter().collect();
    let host: std::time::Duration =
        ["upload", "dispatch", "host beside the GPU", "host alone"].iter().map(|p| phases[p]).sum();
    assert!(host <= wall, "{phases:?} past the run's {wall:?}");
    let has_stamps = gpu.context().timestamp_period.is_some();
    match phases.get("kernel (GPU clock)") {
        // The kernel runs while the host submits and waits, or works beside it.
        Some(kernel) => {
            assert!(has_stamps);
            let window = phases["dispatch"] + phases["host beside the GPU"];
            assert!(!kernel.is_zero() && *kernel <= window, "{phases:?}");
        }
        None => assert!(!has_stamps, "timestamp queries but no kernel time: {phases:?}"),
    }
}

#[test]
fn specialized_pipelines_give_the_general_pipeline_s_results() {
    // A one-job batch runs in a pipeline specialized to its field kind, outer barrier, stall
    // detection and its one world's obstacle count, with the obstacles in a uniform buffer;
    // with specialization off the same batch runs the general pipeline (storage).
    let Some(mut gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let flow = FlowParams { max_steps: 6_000, ..FlowParams::default() };
    let fields = [
        Field::new(FieldKind::Navigation, None, 15.0),
        Field::new(FieldKind::Corrected, Some(false), 15.0),
        Field::new(FieldKind::Corrected, Some(true), 15.0),
    ];
    for field in fields {
        for stall in [true, false] {
            let batch = grid_batch(&world, field, 64, FlowParams { stall, ..flow });
            gpu.specialize = true;
            let special = gpu.run(&batch).unwrap();
            gpu.specialize = false;
            let general = gpu.run(&batch).unwrap();
            assert_eq!(special, general, "{field:?}, stall {stall}");
        }
    }
    // A 3-D world, and 150 worlds of 2 to 7 obstacles in one batch (obstacles from storage
    // either way, the field kind and the rest specialized).
    let world3 = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let mut rng = Draws::new(43);
    let agents: Vec<Agent> = (0..400)
        .map(|_| Agent { scene: 0, job: 0, start: to3(&free_point(&world3, &mut rng, 0.0)) })
        .collect();
    let job = Job { field: Field::new(FieldKind::Corrected, Some(true), 20.0), flow };
    let three = Batch::new(vec![Scene::from_world(&world3)], vec![job], agents).unwrap();
    let (mut scenes, mut agents) = (Vec::new(), Vec::new());
    for t in 0..150u32 {
        let pw = paper_world(5, 2 + t % 6, t).unwrap();
        for _ in 0..3 {
            agents.push(Agent { scene: t, job: 0, start: to3(&free_point(&pw.world, &mut rng, 0.0)) });
        }
        scenes.push(Scene::from_world(&pw.world));
    }
    let job = Job { field: Field::new(FieldKind::Navigation, None, 20.0), flow };
    let many = Batch::new(scenes, vec![job], agents).unwrap();
    for (name, batch) in [("3-D", three), ("150 worlds", many)] {
        gpu.specialize = true;
        let special = gpu.run(&batch).unwrap();
        gpu.specialize = false;
        let general = gpu.run(&batch).unwrap();
        assert_eq!(special, general, "{name}");
        assert!(special.iter().any(|r| r.outcome == Outcome::Converged), "{name}: nothing converged");
    }
}

#[test]
fn results_do_not_depend_on_the_dispatch_target() {
    // The dispatch target (NAVFIELD_GPU_DISPATCH_MS) changes how many steps a dispatch takes,
    // never where an agent ends: a run sized to 1 ms dispatches equals one sized to 20 ms.
    let Some(gpu) = gpu() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let flow = FlowParams { max_steps: 5_000, ..FlowParams::default() };
    let batch = grid_batch(&world, Field::new(FieldKind::Corrected, None, 15.0), 48, flow);
    let default = gpu.run(&batch).unwrap();
    let mut short = GpuBackend::new().unwrap();
    short.set_dispatch_target(std::time::Duration::from_millis(1));
    assert_eq!(short.run(&batch).unwrap(), default);
}

#[test]
fn long_dispatches_give_the_results_of_short_ones() {
    // llvmpipe ends every loop of an invocation once they have taken 65 535 iterations in
    // all; a dispatch of many steps must stay within that (GpuContext::loop_limit), or an
    // obstacle loop cut short gives a wrong step. A sweep's batch (700 worlds of six
    // obstacles, the paper's starts, stall detection off, so that the trapped agents run the
    // whole budget) in dispatches of up to the cap must end as with 1 ms dispatches.
    let Some(mut short) = gpu() else { return };
    let flow = FlowParams { stall: false, ..FlowParams::default() };
    let job = Job { field: Field::new(FieldKind::Corrected, None, 20.0), flow };
    let (mut scenes, mut agents) = (Vec::new(), Vec::new());
    for t in 0..700u32 {
        let pw = paper_world(1, 6, t).unwrap();
        agents.push(Agent { scene: t, job: 0, start: [pw.start[0], pw.start[1], 0.0] });
        scenes.push(Scene::from_world(&pw.world));
    }
    let batch = Batch::new(scenes, vec![job], agents).unwrap();
    let mut long = GpuBackend::new().unwrap();
    long.set_dispatch_target(std::time::Duration::from_secs(5));
    short.set_dispatch_target(std::time::Duration::from_millis(1));
    let (a, b) = (long.run(&batch).unwrap(), short.run(&batch).unwrap());
    let budget = a.iter().filter(|r| r.steps > 20_000).count();
    assert!(budget >= 5, "only {budget} agents ran past 20 000 steps");
    let differ: Vec<usize> = (0..a.len()).filter(|&i| a[i] != b[i]).collect();
    assert!(differ.is_empty(), "agents {differ:?} end differently");
}
