//! Criterion benches: field evaluation and advancing a batch, on the CPU and (where an
//! adapter exists) on the GPU. Run with `cargo bench`; numbers go to BENCHMARKS.md with the
//! machine named.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use navfield::Grid;
use navfield::field::field_h;
use navfield::sweep::paper_world;
use navfield::world::embedded;
use navfield::{Agent, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Scene};

fn field_evaluation(c: &mut Criterion) {
    let world = embedded::eight();
    let scene = Scene::from_world(&world);
    let grid = Grid::planar(-14.0, 14.0, -14.0, 14.0, 64, 64).unwrap();
    let points: Vec<[f64; 2]> = grid
        .points()
        .into_iter()
        .filter(|p| navfield::flow::in_free_space(&[p[0], p[1]], &scene))
        .map(|p| [p[0], p[1]])
        .collect();
    let mut group = c.benchmark_group("field_h (f64, 8 obstacles)");
    group.throughput(Throughput::Elements(points.len() as u64));
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let field = Field::new(kind, None, 15.0);
        group.bench_function(kind.name(), |b| {
            b.iter(|| points.iter().map(|p| field_h(p, &scene, &field).0[0]).sum::<f64>())
        });
    }
    group.finish();
}

/// The CPU reference flow, the fast CPU kernel, and the GPU where an adapter exists.
fn backends() -> Vec<Box<dyn Backend>> {
    let v: Vec<Box<dyn Backend>> = vec![Box::new(CpuBackend::reference()), Box::new(CpuBackend::default())];
    #[cfg(feature = "gpu")]
    let v = {
        let mut v = v;
        match navfield::engine::gpu::GpuBackend::new() {
            Ok(g) => v.push(Box::new(g)),
            Err(e) => eprintln!("note: GPU benches skipped: {e}"),
        }
        v
    };
    v
}

/// `navfield bench --m M --res 64`: the paper's random world (seed 1, trial 0) with m
/// obstacles, 64 x 64 starts over the workspace's bounding square, corrected field, k = 15,
/// the paper's flow parameters.
fn basin_job(c: &mut Criterion) {
    let backends = backends();
    let mut group = c.benchmark_group("basin 64x64, corrected k 15, paper world");
    group.sample_size(10);
    for m in [2, 8, 32] {
        let world = paper_world(1, m, 0).unwrap().world;
        let r = world.radius0;
        let grid = Grid::planar(-r, r, -r, r, 64, 64).unwrap();
        let agents: Vec<Agent> =
            grid.points().into_iter().map(|start| Agent { scene: 0, job: 0, start }).collect();
        let job = Job { field: Field::new(FieldKind::Corrected, None, 15.0), flow: FlowParams::default() };
        let batch = Batch::new(vec![Scene::from_world(&world)], vec![job], agents).unwrap();
        let steps: u64 = CpuBackend::default().run(&batch).unwrap().iter().map(|r| u64::from(r.steps)).sum();
        group.throughput(Throughput::Elements(steps));
        for b in &backends {
            group.bench_with_input(BenchmarkId::new(b.name(), format!("m={m}")), &batch, |bench, batch| {
                bench.iter(|| b.run(batch).unwrap())
            });
        }
    }
    group.finish();
}

fn advance_batch(c: &mut Criterion) {
    let world = embedded::eight();
    let grid = Grid::planar(-20.0, 20.0, -20.0, 20.0, 64, 64).unwrap();
    let flow = FlowParams { max_steps: 500, stall: false, ..FlowParams::default() };
    let agents: Vec<Agent> =
        grid.points().into_iter().map(|start| Agent { scene: 0, job: 0, start }).collect();
    let backends = backends();
    let mut group = c.benchmark_group("advance 64x64 starts, <= 500 steps");
    group.sample_size(10);
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let job = Job { field: Field::new(kind, None, 15.0), flow };
        let batch = Batch::new(vec![Scene::from_world(&world)], vec![job], agents.clone()).unwrap();
        let steps: u64 = CpuBackend::default().run(&batch).unwrap().iter().map(|r| u64::from(r.steps)).sum();
        // Throughput in agent-steps.
        group.throughput(Throughput::Elements(steps));
        for b in &backends {
            group.bench_with_input(BenchmarkId::new(b.name(), kind.name()), &batch, |bench, batch| {
                bench.iter(|| b.run(batch).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, field_evaluation, advance_batch, basin_job);
criterion_main!(benches);
