//! The CPU backend: the fast struct-of-arrays kernel (`engine::simd`) or the f64 oracle flow
//! agent by agent, in parallel with rayon. Both give the same results bit for bit; agents are
//! independent, so results do not depend on the number of threads either.

use rayon::prelude::*;

use super::simd::{self, HJacobian, Isa, JacobianLanes};
use super::{Agent, Backend, Batch};
use crate::error::{Error, Result};
use crate::grid::Grid;
use navfield_math::field::{Field, FieldSample, Scene, field_sample};
use navfield_math::flow::{AgentResult, TracedPath, run_agent_stopping_with, trace_agent_stopping};
use navfield_math::run_range;

/// How the CPU backend runs the flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CpuKernel {
    /// `W` agents at a time in SIMD lanes, compiled for the given instruction set.
    Lanes(Isa),
    /// `flow::run_agent`, one agent at a time: the oracle.
    Reference,
}

impl Default for CpuKernel {
    fn default() -> Self {
        CpuKernel::Lanes(Isa::best())
    }
}

/// The CPU backend: every agent in f64, results identical whatever the kernel or thread count
/// (its `identity` is always `cpu`). The default runs the lanes kernel for the best
/// instruction set on rayon's global pool.
#[derive(Clone, Debug, Default)]
pub struct CpuBackend {
    /// Worker threads; `None` uses rayon's global pool (one per core).
    pub threads: Option<usize>,
    /// Which kernel runs the flow; tracing and field sampling always use the oracle.
    pub kernel: CpuKernel,
}

impl CpuBackend {
    /// The default kernel on a pool of its own with `threads` workers (0: rayon picks), built
    /// anew for every call; failing to start them is `Error::Internal`.
    pub fn with_threads(threads: usize) -> Self {
        CpuBackend { threads: Some(threads), ..CpuBackend::default() }
    }

    /// The oracle flow on rayon's global pool.
    pub fn reference() -> Self {
        CpuBackend { threads: None, kernel: CpuKernel::Reference }
    }

    /// The same backend running `kernel`. A `Lanes` instruction set this machine lacks fails
    /// at `run` with `Error::Input`.
    pub fn with_kernel(self, kernel: CpuKernel) -> Self {
        CpuBackend { kernel, ..self }
    }

    fn run_reference(batch: &Batch) -> Vec<AgentResult> {
        let one = |a: &Agent| {
            let scene = &batch.scenes()[a.scene as usize];
            let job = &batch.jobs()[a.job as usize];
            let stops = batch.stops(a.job);
            match batch.dim() {
                2 => run_agent_stopping_with::<2>(
                    scene,
                    &job.field,
                    &job.flow,
                    stops,
                    [a.start[0], a.start[1]],
                    |_, _| {},
                ),
                _ => run_agent_stopping_with::<3>(scene, &job.field, &job.flow, stops, a.start, |_, _| {}),
            }
        };
        // Trapped agents cost up to max_steps while others stop early: small chunks keep
        // both cores busy.
        batch.agents().par_iter().with_max_len(16).map(one).collect()
    }

    /// Runs `work` on this backend's threads.
    fn install<T: Send>(&self, work: impl FnOnce() -> T + Send) -> Result<T> {
        match self.threads {
            None => Ok(work()),
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| Error::Internal(format!("cannot start {n} threads: {e}")))?;
                Ok(pool.install(work))
            }
        }
    }
}

/// Points per task of `h_jacobian` on the lanes kernel: a few vectors of lanes each.
const JACOBIAN_CHUNK: usize = 16 * simd::LANES;

fn sample_at(scene: &Scene, field: &Field, x: &[f64; 3]) -> FieldSample {
    match scene.dim {
        2 => field_sample::<2>(&[x[0], x[1]], scene, field),
        _ => field_sample::<3>(x, scene, field),
    }
}

/// The range rule for `k` (`run_range::k_problem`), which a batch's flows meet in
/// `Batch::new` and samples of the field meet here.
fn k_in_range(scene: &Scene, field: &Field) -> Result<()> {
    run_range::k_problem(scene, field).map_or(Ok(()), |p| Err(Error::Input(p)))
}

impl Backend for CpuBackend {
    fn identity(&self) -> String {
        // The lanes kernel is bit-identical to the reference flow on every instruction set.
        "cpu".to_string()
    }

    fn name(&self) -> String {
        let threads = self.threads.unwrap_or_else(rayon::current_num_threads);
        let kernel = match self.kernel {
            CpuKernel::Lanes(isa) => format!("f64 lanes x{}, {}", simd::LANES, isa.name()),
            CpuKernel::Reference => "f64 reference flow".to_string(),
        };
        format!("cpu, {kernel} ({threads} threads)")
    }

    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>> {
        match self.kernel {
            CpuKernel::Lanes(isa) => self.install(|| simd::run_batch(batch, isa))?,
            CpuKernel::Reference => self.install(|| Self::run_reference(batch)),
        }
    }

    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        let one = |a: &Agent| {
            let job = &batch.jobs()[a.job as usize];
            let scene = &batch.scenes()[a.scene as usize];
            trace_agent_stopping(scene, &job.field, &job.flow, batch.stops(a.job), a.start, every)
        };
        self.install(|| batch.agents().par_iter().map(one).collect())
    }

    fn sample(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<FieldSample>> {
        k_in_range(scene, field)?;
        self.install(|| points.par_iter().map(|x| sample_at(scene, field, x)).collect())
    }

    fn h_jacobian(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<HJacobian>> {
        k_in_range(scene, field)?;
        match self.kernel {
            CpuKernel::Lanes(isa) => {
                let lanes = JacobianLanes::new(scene, field, isa)?;
                self.install(|| {
                    let parts: Vec<Vec<HJacobian>> = points
                        .par_chunks(JACOBIAN_CHUNK)
                        .map(|c| {
                            let mut out = Vec::new();
                            lanes.h_jacobian(c, &mut out);
                            out
                        })
                        .collect();
                    parts.concat()
                })
            }
            CpuKernel::Reference => self.install(|| {
                points.par_iter().with_max_len(64).map(|p| simd::jacobian::scalar(p, scene, field)).collect()
            }),
        }
    }

    fn raster(&self, scene: &Scene, field: &Field, grid: &Grid) -> Result<Vec<FieldSample>> {
        grid.check()?;
        k_in_range(scene, field)?;
        self.install(|| {
            (0..grid.len()).into_par_iter().map(|i| sample_at(scene, field, &grid.pixel_centre(i))).collect()
        })
    }
}
