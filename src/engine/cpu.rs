//! The CPU backend: the f64 oracle flow for every agent, in parallel with rayon. Agents are
//! independent, so results do not depend on the number of threads.

use rayon::prelude::*;

use super::{Agent, Backend, Batch};
use crate::basin::Grid;
use crate::error::{Error, Result};
use crate::field::{Field, FieldSample, Scene, field_sample};
use crate::flow::{AgentResult, TracedPath, run_agent, trace_agent};

#[derive(Clone, Debug, Default)]
pub struct CpuBackend {
    /// Worker threads; `None` uses rayon's global pool (one per core).
    pub threads: Option<usize>,
}

impl CpuBackend {
    pub fn with_threads(threads: usize) -> Self {
        CpuBackend { threads: Some(threads) }
    }

    fn run_all(batch: &Batch) -> Vec<AgentResult> {
        let one = |a: &Agent| {
            let scene = &batch.scenes()[a.scene as usize];
            let job = &batch.jobs()[a.job as usize];
            match batch.dim() {
                2 => run_agent::<2>(scene, &job.field, &job.flow, [a.start[0], a.start[1]]),
                _ => run_agent::<3>(scene, &job.field, &job.flow, a.start),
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

fn sample_at(scene: &Scene, field: &Field, x: &[f64; 3]) -> FieldSample {
    match scene.dim {
        2 => field_sample::<2>(&[x[0], x[1]], scene, field),
        _ => field_sample::<3>(x, scene, field),
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        let threads = self.threads.unwrap_or_else(rayon::current_num_threads);
        format!("cpu ({threads} threads)")
    }

    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>> {
        self.install(|| Self::run_all(batch))
    }

    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        let one = |a: &Agent| {
            let job = &batch.jobs()[a.job as usize];
            trace_agent(&batch.scenes()[a.scene as usize], &job.field, &job.flow, a.start, every)
        };
        self.install(|| batch.agents().par_iter().map(one).collect())
    }

    fn sample(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<FieldSample>> {
        self.install(|| points.par_iter().map(|x| sample_at(scene, field, x)).collect())
    }

    fn raster(&self, scene: &Scene, field: &Field, grid: &Grid) -> Result<Vec<FieldSample>> {
        grid.check()?;
        self.install(|| {
            (0..grid.len()).into_par_iter().map(|i| sample_at(scene, field, &grid.pixel_centre(i))).collect()
        })
    }
}
