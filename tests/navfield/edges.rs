//! Numbers at the edges of f64 (issue 25, items 1 and 2): `|h|` past 1e154 (a `Q` of 1e200,
//! a tiny `k`) is taken by a scaled norm on every path, `k` too small for a world's range and
//! steps its coordinates cannot resolve are refused with one line, the same on every backend.

use std::process::Command;

use navfield::field::{field_h, field_sample, norm, normalized_step, pow2, scaled_norm};
use navfield::run_range::{k_problem, step_problem};
use navfield::{
    Agent, AgentResult, Backend, Batch, CpuBackend, CpuKernel, Field, FieldKind, FlowParams, Job, Outcome,
    Scene, World,
};

use navfield::engine::simd::Isa;

use crate::common::{Draws, navfield_bin};

/// The flat world of `worlds/flat.toml` with `Q = q I`, its workspace and obstacle moved by
/// `shift` along x.
fn flat(q: f64, shift: f64) -> World {
    World::from_toml(&format!(
        "[workspace]\ncenter = [{shift:?}, 0.0]\nradius = 20.0\n[potential]\ntarget = [{shift:?}, 0.0]\nQ = [[{q:e}, 0.0], [0.0, {q:e}]]\n[[obstacles]]\ncenter = [{shift:?}, -6.0]\nsemi_axes = [6.0, 1.5]\n"
    ))
    .unwrap()
}

fn bits(r: &AgentResult) -> (Outcome, u32, Option<u32>, [u64; 3]) {
    (r.outcome, r.steps, r.obstacle, r.position.map(f64::to_bits))
}

/// The oracle's results, asserted equal bit for bit to the lanes kernel's.
fn oracle_and_lanes(batch: &Batch) -> Vec<AgentResult> {
    let oracle = CpuBackend::reference().run(batch).unwrap();
    for isa in [Isa::Avx512, Isa::Avx2, Isa::Baseline].into_iter().filter(|i| i.available()) {
        let lanes = CpuBackend::with_threads(1).with_kernel(CpuKernel::Lanes(isa)).run(batch).unwrap();
        for (i, (a, b)) in oracle.iter().zip(&lanes).enumerate() {
            assert_eq!(bits(a), bits(b), "agent {i}, {isa:?}: {a:?} vs {b:?}");
        }
    }
    oracle
}

fn batch(world: &World, field: Field, flow: FlowParams, starts: &[[f64; 2]]) -> Batch {
    let agents = starts.iter().map(|s| Agent { scene: 0, job: 0, start: [s[0], s[1], 0.0] }).collect();
    Batch::new(vec![Scene::from_world(world)], vec![Job { field, flow }], agents).unwrap()
}

const STARTS: [[f64; 2]; 4] = [[3.0, 8.0], [-9.0, 2.0], [0.5, -12.0], [12.0, -3.0]];

/// Scaling a vector by a power of two scales its norm by exactly that power, across the
/// branch where the plain sum of squares leaves f64's range: the scaled norm there gives the
/// plain norm's bits, moved.
#[test]
fn the_norm_is_exactly_homogeneous_under_powers_of_two_across_the_range() {
    let mut rng = Draws::new(2501);
    let mut scaled = 0;
    for _ in 0..20_000 {
        let v = [rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)];
        let plain = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert_eq!(norm(&v).to_bits(), plain.to_bits());
        for e in [-1000, -700, -520, -300, 300, 520, 700, 1000] {
            let w = v.map(|c| c * pow2(e));
            let want = plain * pow2(e);
            assert_eq!(norm(&w).to_bits(), want.to_bits(), "{v:?} * 2^{e}");
            assert_eq!(scaled_norm(&w).to_bits(), want.to_bits(), "{v:?} * 2^{e}");
            scaled += usize::from(!(w.iter().map(|c| c * c).sum::<f64>()).is_normal());
        }
    }
    // Most of those took the scaled branch: the plain one would have over- or underflowed.
    assert!(scaled > 80_000, "{scaled}");
    assert_eq!(norm(&[f64::MAX, f64::MAX]), f64::MAX * std::f64::consts::SQRT_2);
    assert_eq!(norm(&[0.0, 0.0, 0.0]), 0.0);
    assert_eq!(norm(&[f64::INFINITY, 1.0]), f64::INFINITY);
    // An infinite h steps eta along its infinite components.
    let y = normalized_step(&[1.0, 2.0], &[f64::INFINITY, f64::NEG_INFINITY], 0.0, 0.5);
    let s = 0.5 / 2f64.sqrt();
    assert_eq!(y, [1.0 + s, 2.0 - s]);
}

/// `Q = 1e200 I`: |h| is about 1e201, its square beyond f64. Navigation agents converge, the
/// lanes kernel agrees bit for bit, and the field's samples give a unit direction and a
/// finite log |g| (they gave stalled at step 0, a zero direction and log |g| = inf).
#[test]
fn a_potential_of_1e200_flows_and_samples_as_numbers() {
    let world = flat(1e200, 0.0);
    let scene = Scene::from_world(&world);
    let field = Field::new(FieldKind::Navigation, None, 5.0);
    let results = oracle_and_lanes(&batch(&world, field, FlowParams::default(), &STARTS));
    let converged = results.iter().filter(|r| r.outcome == Outcome::Converged).count();
    assert!(converged >= 3, "{results:?}");
    assert!(results.iter().all(|r| r.steps > 100), "{results:?}");
    for s in STARTS {
        let (h, _) = field_h(&s, &scene, &field);
        assert!(norm(&h) > 1e190 && norm(&h).is_finite(), "{h:?}");
        let sample = field_sample(&s, &scene, &field);
        let d = sample.direction;
        assert!((d[0].hypot(d[1]) - 1.0).abs() < 1e-15, "{d:?}");
        assert!(sample.log_norm.is_finite() && sample.log_norm > 400.0, "{sample:?}");
    }
}

/// k down to the range rule's bound: the repulsion's weight f0 / k is about 1e240, positions
/// stay numbers and the lanes kernel agrees; below the bound every backend refuses, in one
/// line that says the least k.
#[test]
fn tiny_k_flows_within_the_range_rule_and_is_refused_below_it() {
    let world = flat(1.0, 0.0);
    let scene = Scene::from_world(&world);
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        for k in [1e-160, 1e-200, 1e-238] {
            let field = Field::new(kind, None, k);
            assert_eq!(k_problem(&scene, &field), None, "k = {k:e}");
            let flow = FlowParams { max_steps: 8000, ..FlowParams::default() };
            let results = oracle_and_lanes(&batch(&world, field, flow, &STARTS));
            for r in &results {
                assert!(r.position.iter().all(|c| c.is_finite()), "{kind:?} k = {k:e}: {r:?}");
                assert!(r.steps > 0, "{kind:?} k = {k:e}: {r:?}");
            }
            let d = field_sample(&STARTS[0], &scene, &field).direction;
            assert!((d[0].hypot(d[1]) - 1.0).abs() < 1e-15, "{kind:?} k = {k:e}: {d:?}");
        }
        for k in [1e-250, 1e-300, 1e-320] {
            let field = Field::new(kind, None, k);
            let problem = k_problem(&scene, &field).expect("refused");
            assert!(
                problem.contains("k must be at least") || problem.contains("take k of at least"),
                "{problem}"
            );
            let agents = vec![Agent { scene: 0, job: 0, start: [3.0, 8.0, 0.0] }];
            let err =
                Batch::new(vec![scene.clone()], vec![Job { field, flow: FlowParams::default() }], agents)
                    .expect_err("a batch refuses it");
            assert_eq!(err.to_string(), problem);
            assert!(CpuBackend::default().sample(&scene, &field, &[[3.0, 8.0, 0.0]]).is_err());
        }
    }
}

/// A world at x = 1e15, where f64's spacing (0.125) exceeds the default eta: refused, saying
/// so, rather than stalled on the CPU while the GPU (which steps relative to the target)
/// converges. The same world nearer the origin, or a step it resolves, runs.
#[test]
fn steps_a_world_cannot_resolve_are_refused() {
    let far = Scene::from_world(&flat(1.0, 1e15));
    let problem = step_problem(&far, &FlowParams::default()).expect("refused");
    assert!(problem.starts_with("eta = 0.01 is below 64 spacings of f64"), "{problem}");
    assert_eq!(step_problem(&far, &FlowParams { eta: 16.0, tol: 16.0, ..FlowParams::default() }), None);
    // tol is measured at the target, and a target at the origin resolves any.
    let near = Scene::from_world(&flat(1.0, 0.0));
    assert_eq!(step_problem(&near, &FlowParams { tol: 5e-324, ..FlowParams::default() }), None);
    let far_target = Scene::from_world(&flat(1.0, 1e9));
    let p = step_problem(&far_target, &FlowParams { tol: 1e-9, ..FlowParams::default() }).expect("refused");
    assert!(p.starts_with("tol = 1e-9") && p.contains("the target's largest coordinate"), "{p}");

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("far.toml");
    std::fs::write(
        &path,
        "[workspace]\ncenter = [1e15, 0.0]\nradius = 20.0\n[potential]\ntarget = [1e15, 0.0]\n[run]\nfield = \"navigation\"\nk = 5.0\n",
    )
    .unwrap();
    let gpu = crate::gpu::gpu().is_some();
    for backend in ["cpu", "gpu"].into_iter().filter(|&b| b == "cpu" || gpu) {
        let o = Command::new(navfield_bin())
            .args(["simulate", path.to_str().unwrap(), "--start", "1000000000000003,8", "--backend", backend])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{backend}: {err}");
        assert_eq!(err.lines().count(), 1, "{backend}: {err}");
        assert!(err.starts_with("error: eta = 0.01 is below 64 spacings of f64"), "{backend}: {err}");
    }
}

/// The GPU's f32 has its own, narrower range for k: refused there with the way out, and the
/// f64 paths take the same k.
#[test]
fn the_gpus_f32_refuses_a_k_beyond_its_range() {
    let Some(gpu) = crate::gpu::gpu() else { return };
    let world = flat(1.0, 0.0);
    let scene = Scene::from_world(&world);
    // f0 reaches 400 here: 1e-26 puts f0 / k past 2^90, 1e-40 is below f32's normal range.
    for k in [1e-26, 1e-40] {
        let field = Field::new(FieldKind::Navigation, None, k);
        let b = batch(&world, field, FlowParams { max_steps: 200, ..FlowParams::default() }, &STARTS);
        let err = gpu.run(&b).expect_err("refused").to_string();
        assert!(err.contains("the GPU's f32") && err.contains("--precision f64"), "{err}");
        assert!(gpu.sample(&scene, &field, &[[3.0, 8.0, 0.0]]).is_err());
        assert!(CpuBackend::default().run(&b).is_ok());
    }
}
