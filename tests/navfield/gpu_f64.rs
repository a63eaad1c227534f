//! `--precision f64`: the GPU's flow kernels in f64 against the f64 CPU oracle. The kernel
//! does the oracle's operations in its order, so outcomes and step counts agree nearly
//! everywhere, not within a tolerance as f32's do; only a compiler's freedom to fuse a
//! multiply and an add separates them, a last-bit difference that the motion of an agent
//! oscillating at a spurious minimum can grow to a step size. Without an adapter with
//! SHADER_F64 and SHADER_INT64 these tests print a note and pass (NAVFIELD_REQUIRE_GPU=1
//! fails them only where there is no adapter at all: llvmpipe has both features).

use std::path::Path;

use navfield::engine::gpu::GpuBackend;
use navfield::sweep::paper_world;
use navfield::{
    Agent, AgentResult, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Outcome, Precision,
    Scene, World,
};

use crate::common::{Draws, free_point, to3};
use crate::gpu::{gpu, grid_batch, translated};

fn gpu_f64() -> Option<GpuBackend> {
    gpu()?;
    match GpuBackend::with_precision(Precision::F64) {
        Ok(g) => Some(g),
        Err(e) => {
            eprintln!("note: skipping the f64 GPU tests: {e}");
            None
        }
    }
}

/// The share of agents with the same outcome; among agents converged in both, the share
/// with the same step count, and the largest distance between their final positions. (An
/// agent at a spurious minimum oscillates, and the step at which it stalls or comes within
/// tol of a point to stop at moves with the last bit.)
fn compare(want: &[AgentResult], got: &[AgentResult]) -> (f64, f64, f64) {
    let same_outcome =
        want.iter().zip(got).filter(|(a, b)| a.outcome == b.outcome).count() as f64 / want.len() as f64;
    let converged: Vec<(&AgentResult, &AgentResult)> = want
        .iter()
        .zip(got)
        .filter(|(a, b)| a.outcome == Outcome::Converged && b.outcome == Outcome::Converged)
        .collect();
    // All of none: a tol that no step lands within leaves none converged.
    let same_steps = match converged.len() {
        0 => 1.0,
        n => converged.iter().filter(|(a, b)| a.steps == b.steps).count() as f64 / n as f64,
    };
    let gap = converged
        .iter()
        .map(|(a, b)| (0..3).map(|d| (a.position[d] - b.position[d]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    (same_outcome, same_steps, gap)
}

/// `scale`: the largest coordinate of the world's target; f64 rounding of positions grows
/// with it (the GPU steps relative to the target, the oracle in world coordinates).
fn assert_equalish(what: &str, scale: f64, want: &[AgentResult], got: &[AgentResult]) {
    let (outcomes, steps, gap) = compare(want, got);
    eprintln!("{what}: outcomes {outcomes}, converged steps {steps}, positions within {gap:e}");
    assert!(outcomes >= 0.999, "{what}: {outcomes} of outcomes equal");
    assert!(steps >= 0.995, "{what}: {steps} of converged agents' step counts equal");
    // f32 comes within about 1e-3 here; f64 agrees to rounding.
    assert!(gap < 1e-9 * (1.0 + scale), "{what}: converged positions {gap:e} apart");
}

fn scale(world: &World) -> f64 {
    world.target.iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn f64_grids_equal_the_oracle_on_both_fields() {
    let Some(gpu) = gpu_f64() else { return };
    let oracle = CpuBackend::reference();
    let worlds = [
        navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap(),
        paper_world(5, 5, 1).unwrap().world,
        // Far from the origin, where f32 needs positions relative to the target.
        translated(&paper_world(6, 7, 2).unwrap().world, [3000.0, -4000.0]),
    ];
    for (w, world) in worlds.iter().enumerate() {
        for kind in [FieldKind::Navigation, FieldKind::Corrected] {
            let batch = grid_batch(world, Field::new(kind, None, 20.0), 96, FlowParams::default());
            assert_equalish(
                &format!("world {w} {kind:?}"),
                scale(world),
                &oracle.run(&batch).unwrap(),
                &gpu.run(&batch).unwrap(),
            );
        }
    }
}

#[test]
fn f64_three_d_worlds_and_the_outer_barrier_equal_the_oracle() {
    let Some(gpu) = gpu_f64() else { return };
    let world = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let mut rng = Draws::new(43);
    let agents: Vec<Agent> = (0..400)
        .map(|_| Agent {
            scene: 0,
            job: (rng.uniform(0.0, 2.0) as u32).min(1),
            start: to3(&free_point(&world, &mut rng, 0.0)),
        })
        .collect();
    let jobs = vec![
        Job { field: Field::new(FieldKind::Navigation, None, 20.0), flow: FlowParams::default() },
        Job { field: Field::new(FieldKind::Corrected, Some(true), 20.0), flow: FlowParams::default() },
    ];
    let batch = Batch::new(vec![Scene::from_world(&world)], jobs, agents).unwrap();
    assert_equalish(
        "3-D, both fields in one batch",
        scale(&world),
        &CpuBackend::reference().run(&batch).unwrap(),
        &gpu.run(&batch).unwrap(),
    );
}

#[test]
fn f64_stops_at_known_equilibria_and_tiny_tol_as_the_oracle_does() {
    let Some(gpu) = gpu_f64() else { return };
    let oracle = CpuBackend::reference();
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let points = navfield::stops::StopPoints::find(&world, &field).unwrap().points;
    // The default tol, and a tol of 9 where the stall detector's radius bounds a stop's.
    for tol in [FlowParams::default().tol, 9.0] {
        let flow = FlowParams { tol, ..FlowParams::default() };
        let batch = grid_batch(&world, field, 64, flow).with_stops(vec![points.clone()]).unwrap();
        let want = oracle.run(&batch).unwrap();
        let early = want.iter().filter(|r| r.outcome == Outcome::Stalled && r.steps < 5_000).count();
        assert!(early > 100, "tol {tol}: only {early} stopped early");
        assert_equalish(&format!("stops, tol {tol}"), scale(&world), &want, &gpu.run(&batch).unwrap());
    }
    // Below f32's range tol stays itself in f64 (f32 clamps it): the same outcomes as the
    // oracle's, which reaches the target only where a step lands within it.
    for tol in [1e-12, 1e-200] {
        let flow = FlowParams { tol, max_steps: 3_000, ..FlowParams::default() };
        let batch = grid_batch(&world, Field::new(FieldKind::Corrected, None, 15.0), 24, flow);
        assert_equalish(
            &format!("tol {tol:e}"),
            scale(&world),
            &oracle.run(&batch).unwrap(),
            &gpu.run(&batch).unwrap(),
        );
    }
}

#[test]
fn f64_trajectories_equal_the_oracle_s() {
    let Some(gpu) = gpu_f64() else { return };
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let starts = [[0.5, 16.0, 0.0], [9.0, -15.0, 0.0], [16.0, 5.0, 0.0]];
    let job = Job { field: Field::new(FieldKind::Corrected, None, 15.0), flow: FlowParams::default() };
    let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![Scene::from_world(&world)], vec![job], agents).unwrap();
    let want = CpuBackend::reference().trace(&batch, 40).unwrap();
    let got = gpu.trace(&batch, 40).unwrap();
    for ((wp, wr), (gp, gr)) in want.iter().zip(&got) {
        assert_eq!((wr.outcome, wr.steps), (gr.outcome, gr.steps));
        assert_eq!(wp.len(), gp.len());
        for ((t, p), (s, q)) in wp.iter().zip(gp) {
            assert_eq!(t, s);
            assert!((0..3).all(|d| (p[d] - q[d]).abs() < 1e-9), "step {t}: {p:?} vs {q:?}");
        }
    }
}

#[test]
fn f64_results_say_so_and_the_cpu_refuses_f32() {
    let Some(gpu) = gpu_f64() else { return };
    assert!(gpu.identity().starts_with("gpu f64: "), "{}", gpu.identity());
    assert!(gpu.name().ends_with(", f64)"), "{}", gpu.name());
    let f32_gpu = GpuBackend::new().unwrap();
    assert_ne!(f32_gpu.identity(), gpu.identity());
    let e = navfield::select_backend(navfield::BackendChoice::Cpu, Some(Precision::F32)).err().unwrap();
    assert!(matches!(e, navfield::engine::Error::Input(_)), "{e}");
    // f64 on the CPU is the CPU path itself.
    let (cpu, _) = navfield::select_backend(navfield::BackendChoice::Cpu, Some(Precision::F64)).unwrap();
    assert_eq!(cpu.identity(), "cpu");
}

#[test]
fn basin_with_precision_f64_writes_the_cpu_s_labels_and_says_f64() {
    if gpu_f64().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let prefix = dir.path().join(name);
        let o = std::process::Command::new(crate::common::navfield_bin())
            .args(["basin", "worlds/eight.toml", "--res", "48", "--quiet", "--out"])
            .arg(prefix.with_extension("png"))
            .arg("--npy")
            .arg(&prefix)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let labels = std::fs::read(prefix.with_extension("labels.npy")).unwrap();
        let manifest = std::fs::read_to_string(prefix.with_extension("manifest.json")).unwrap();
        (labels, manifest)
    };
    let (cpu, _) = run("cpu", &["--backend", "cpu"]);
    let (gpu, manifest) = run("gpu", &["--backend", "gpu", "--precision", "f64"]);
    assert_eq!(cpu, gpu);
    assert!(manifest.contains("\"gpu f64: "), "{manifest}");
}
