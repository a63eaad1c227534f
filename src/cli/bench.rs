//! `navfield bench`: one fixed job on every backend, with agent-steps per second.

use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use navfield::Grid;
use navfield::engine::simd::Isa;
use navfield::sweep::paper_world;
use navfield::world::embedded;
use navfield::{
    Agent, Backend, Batch, CpuBackend, CpuKernel, Error, Field, FlowParams, Job, Precision, Scene,
};

use super::args::{FieldArg, PrecisionArg};

#[derive(Clone, Copy, Debug, clap::ValueEnum, PartialEq)]
pub enum BenchBackend {
    All,
    Cpu,
    Reference,
    Gpu,
}

/// Run one fixed job (the embedded eight-obstacle world, or with --m a world of the paper's
/// random generator, and a grid of starts over the workspace's bounding square) on each
/// backend and report wall time, agent-steps and agent-steps per second; for the GPU also
/// where its time went (buffer creation and upload, the waits for the dispatches, host work
/// while the GPU ran and while it had nothing to run, timed on the host; and the kernel on
/// the GPU's clock, where the adapter has timestamp queries).
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  navfield bench\n  navfield bench --m 32 --backend cpu --peak\n  navfield bench --res 1024 --backend gpu\n  navfield bench --backend gpu --precision f32,f64\n  navfield bench --res 8192 --backend gpu --max-steps 20"
)]
pub struct BenchArgs {
    /// Grid of N x N starts
    #[arg(long, default_value_t = 256, value_parser = super::view::square_res(1..=16384))]
    pub res: u32,
    #[arg(long, value_enum, default_value = "corrected")]
    pub field: FieldArg,
    #[arg(long, default_value_t = 15.0)]
    pub k: f64,
    /// Step budget per agent
    #[arg(long, default_value_t = navfield::consts::DEFAULT_MAX_STEPS)]
    pub max_steps: u32,
    /// Which backends: all (the fast CPU kernel, the CPU reference flow and any GPU adapter,
    /// software ones included), cpu (the fast kernel), reference or gpu
    #[arg(long, value_enum, default_value = "all")]
    pub backend: BenchBackend,
    /// Instead of the embedded world, the paper's random world with M obstacles (trial 0)
    #[arg(long)]
    pub m: Option<u32>,
    /// Seed of the random world for --m
    #[arg(long, default_value_t = 1, requires = "m")]
    pub seed: u64,
    /// Also measure the machine's arithmetic peak (an FMA loop on every thread)
    #[arg(long)]
    pub peak: bool,
    /// Instruction set of the fast CPU kernel [default: the widest this machine runs]
    #[arg(long, value_enum)]
    pub isa: Option<IsaArg>,
    /// The GPU rows' arithmetic: f32, f64 (adapters with SHADER_F64 and SHADER_INT64), or
    /// both, a row each
    #[arg(long, value_enum, value_delimiter = ',', default_value = "f32")]
    pub precision: Vec<PrecisionArg>,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum, PartialEq)]
pub enum IsaArg {
    Avx512,
    Avx2,
    Baseline,
}

impl From<IsaArg> for Isa {
    fn from(i: IsaArg) -> Isa {
        match i {
            IsaArg::Avx512 => Isa::Avx512,
            IsaArg::Avx2 => Isa::Avx2,
            IsaArg::Baseline => Isa::Baseline,
        }
    }
}

fn backends(
    choice: BenchBackend,
    isa: Isa,
    precisions: &[Precision],
) -> navfield::Result<Vec<Box<dyn Backend>>> {
    let mut v: Vec<Box<dyn Backend>> = Vec::new();
    if matches!(choice, BenchBackend::All | BenchBackend::Reference) {
        v.push(Box::new(CpuBackend::reference()));
    }
    if matches!(choice, BenchBackend::All | BenchBackend::Cpu) {
        v.push(Box::new(CpuBackend::default().with_kernel(CpuKernel::Lanes(isa))));
    }
    if matches!(choice, BenchBackend::All | BenchBackend::Gpu) {
        for &p in precisions {
            match gpu(p) {
                Ok(g) => v.push(g),
                // Asked for the GPU in one precision, its absence is the answer; asked for
                // several, the rows it can give.
                Err(e) if choice == BenchBackend::Gpu && precisions.len() == 1 => return Err(e),
                Err(e) => eprintln!("note: no GPU backend in {p}: {e}"),
            }
        }
    }
    Ok(v)
}

#[cfg(feature = "gpu")]
fn gpu(precision: Precision) -> navfield::Result<Box<dyn Backend>> {
    Ok(Box::new(navfield::engine::gpu::GpuBackend::with_precision(precision)?))
}

#[cfg(not(feature = "gpu"))]
fn gpu(_precision: Precision) -> navfield::Result<Box<dyn Backend>> {
    Err(Error::NoGpu("navfield was built without the gpu feature".into()))
}

pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    if !(args.k.is_finite() && args.k > 0.0) {
        return Err(Error::input(format!("--k must be a positive number, found {}", args.k)).into());
    }
    let world = match args.m {
        Some(m) => paper_world(args.seed, m, 0)?.world,
        None => embedded::eight(),
    };
    let r = world.radius0;
    let grid = Grid::planar(-r, r, -r, r, args.res, args.res)?;
    let field = Field::new(args.field.into(), None, args.k);
    let flow = FlowParams { max_steps: args.max_steps, ..FlowParams::default() };
    let agents: Vec<Agent> =
        grid.points().into_iter().map(|start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![Scene::from_world(&world)], vec![Job { field, flow }], agents)?;
    let isa = args.isa.map_or_else(Isa::best, Isa::from);
    if !isa.available() {
        return Err(Error::input(format!("--isa {}: this machine cannot run it", isa.name())).into());
    }
    let mut precisions: Vec<Precision> = args.precision.iter().map(|&p| p.into()).collect();
    precisions.dedup();
    let backends = backends(args.backend, isa, &precisions)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "job: world {} ({} obstacles), field {}, outer barrier {}, k {}, {}x{} starts, max {} steps",
        navfield::text::printable(world.name()),
        world.obstacles.len(),
        field.kind.name(),
        if field.outer_barrier { "on" } else { "off" },
        navfield::numbers::fmt(field.k),
        args.res,
        args.res,
        flow.max_steps
    );
    println!("machine: {cores} cores");
    if args.peak {
        match super::peak::measure(cores) {
            Some((flops, isa)) => println!("measured peak: {flops:.4e} flop/s ({isa}, {cores} threads)"),
            None => println!("measured peak: no hardware FMA found"),
        }
    }
    println!(
        "{:<52} {:>10} {:>10} {:>14} {:>14}",
        "backend", "agents", "wall s", "agent-steps", "agent-steps/s"
    );
    for b in backends {
        let started = Instant::now();
        let results = b.run(&batch)?;
        let wall = started.elapsed().as_secs_f64();
        let steps: u64 = results.iter().map(|r| u64::from(r.steps)).sum();
        println!(
            "{:<52} {:>10} {:>10.3} {:>14} {:>14.4e}",
            b.name(),
            results.len(),
            wall,
            steps,
            steps as f64 / wall
        );
        let phases = b.phases();
        if !phases.is_empty() {
            let parts: Vec<String> =
                phases.iter().map(|(name, t)| format!("{name} {:.3} s", t.as_secs_f64())).collect();
            println!("  phases: {}", parts.join(", "));
        }
    }
    Ok(ExitCode::SUCCESS)
}
