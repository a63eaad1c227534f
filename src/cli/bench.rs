//! `navfield bench`: one fixed job on every backend, with agent-steps per second.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use navfield::basin::Grid;
use navfield::world::embedded;
use navfield::{Agent, Backend, Batch, CpuBackend, Error, Field, FlowParams, Job, Scene};

use super::args::FieldArg;

#[derive(Clone, Copy, Debug, clap::ValueEnum, PartialEq)]
pub enum BenchBackend {
    All,
    Cpu,
    Gpu,
}

/// Run one fixed job (the embedded eight-obstacle world, a grid of starts over the
/// workspace's bounding square) on each backend and report wall time, agent-steps and
/// agent-steps per second.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  navfield bench\n  navfield bench --res 1024 --backend gpu\n  navfield bench --res 8192 --backend gpu --max-steps 20"
)]
pub struct BenchArgs {
    /// Grid of N x N starts
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub res: u32,
    #[arg(long, value_enum, default_value = "corrected")]
    pub field: FieldArg,
    #[arg(long, default_value_t = 15.0)]
    pub k: f64,
    /// Step budget per agent
    #[arg(long, default_value_t = navfield::consts::DEFAULT_MAX_STEPS)]
    pub max_steps: u32,
    /// Which backends: all (the CPU and any GPU adapter, software ones included), cpu or gpu
    #[arg(long, value_enum, default_value = "all")]
    pub backend: BenchBackend,
}

fn backends(choice: BenchBackend) -> navfield::Result<Vec<Box<dyn Backend>>> {
    let mut v: Vec<Box<dyn Backend>> = Vec::new();
    if choice != BenchBackend::Gpu {
        v.push(Box::new(CpuBackend::default()));
    }
    if choice != BenchBackend::Cpu {
        match gpu() {
            Ok(g) => v.push(g),
            Err(e) if choice == BenchBackend::Gpu => return Err(e),
            Err(e) => eprintln!("note: no GPU backend: {e}"),
        }
    }
    Ok(v)
}

#[cfg(feature = "gpu")]
fn gpu() -> navfield::Result<Box<dyn Backend>> {
    Ok(Box::new(navfield::engine::gpu::GpuBackend::new()?))
}

#[cfg(not(feature = "gpu"))]
fn gpu() -> navfield::Result<Box<dyn Backend>> {
    Err(Error::NoGpu("navfield was built without the gpu feature".into()))
}

pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    if !(args.k.is_finite() && args.k > 0.0) {
        return Err(Error::Input(format!("--k must be a positive number, found {}", args.k)).into());
    }
    let world = embedded::eight();
    let r = world.radius0;
    let grid = Grid::planar(-r, r, -r, r, args.res, args.res)?;
    let field = Field::new(args.field.into(), None, args.k);
    let flow = FlowParams { max_steps: args.max_steps, ..FlowParams::default() };
    let agents: Vec<Agent> =
        grid.points().into_iter().map(|start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![Scene::from_world(&world)], vec![Job { field, flow }], agents)?;
    let backends = backends(args.backend)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "job: world {} ({} obstacles), field {}, outer barrier {}, k {}, {}x{} starts, max {} steps",
        world.name(),
        world.obstacles.len(),
        field.kind.name(),
        if field.outer_barrier { "on" } else { "off" },
        field.k,
        args.res,
        args.res,
        flow.max_steps
    );
    println!("machine: {cores} cores");
    println!(
        "{:<48} {:>10} {:>10} {:>14} {:>14}",
        "backend", "agents", "wall s", "agent-steps", "agent-steps/s"
    );
    for b in backends {
        let started = Instant::now();
        let results = b.run(&batch)?;
        let wall = started.elapsed().as_secs_f64();
        let steps: u64 = results.iter().map(|r| u64::from(r.steps)).sum();
        println!(
            "{:<48} {:>10} {:>10.3} {:>14} {:>14.4e}",
            b.name(),
            results.len(),
            wall,
            steps,
            steps as f64 / wall
        );
    }
    Ok(ExitCode::SUCCESS)
}
