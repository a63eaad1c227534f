//! navfield's engines: backends that run batches of agents through the flow of
//! `navfield-math`. A batch may mix many worlds and many parameter sets: every agent names
//! its scene and its job. The [`Backend`] trait has three implementations: the scalar f64
//! reference ([`cpu::CpuKernel::Reference`]), the SIMD f64 kernel, and the GPU backend (WGSL
//! compute shaders through wgpu, feature `gpu`), whose shaders [`shaders`] composes from the
//! top-level `shaders/` folder. Every faster path is tested against the scalar one.

// The kernels are written as index loops over components on purpose: they spell out the
// order of operations, which the shaders reproduce.
#![warn(missing_docs)]
#![allow(clippy::needless_range_loop)]

pub mod cpu;
pub mod error;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod grid;
pub mod interrupt;
mod select;
pub mod shaders;
pub mod simd;

pub use error::{Error, Result};
pub use grid::Grid;
pub use select::{BackendChoice, quiet_vulkan_layers, select_backend};

use navfield_math::field::{Field, FieldSample, Scene};
use navfield_math::flow::{AgentResult, FlowParams, TracedPath};
use navfield_math::numbers::fmt;
use navfield_math::run_range;

/// What an agent follows: a field and the flow's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Job {
    /// The field the agents follow, with its `k` and outer barrier.
    pub field: Field,
    /// The discrete flow's step length, normalization, step budget, success radius and
    /// stall detection.
    pub flow: FlowParams,
}

/// One agent of a batch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agent {
    /// Index into the batch's scenes: the world the agent moves in.
    pub scene: u32,
    /// Index into the batch's jobs: the field and flow parameters it follows.
    pub job: u32,
    /// Start position, padded to 3-D (the third component is ignored in 2-D).
    pub start: [f64; 3],
}

/// Agents over scenes of one dimension.
#[derive(Clone, Debug)]
pub struct Batch {
    dim: usize,
    scenes: Vec<Scene>,
    jobs: Vec<Job>,
    agents: Vec<Agent>,
    /// Per job, the known equilibria its agents stop at (`Batch::with_stops`); empty for none.
    stops: Vec<Vec<[f64; 3]>>,
}

impl Batch {
    /// Checks that every scene has the same dimension and every index is in range.
    pub fn new(scenes: Vec<Scene>, jobs: Vec<Job>, agents: Vec<Agent>) -> Result<Batch> {
        let dim = scenes.first().map_or(2, |s| s.dim);
        if let Some(s) = scenes.iter().position(|s| s.dim != dim) {
            return Err(Error::Input(format!(
                "a batch holds worlds of one dimension: world {s} is {}-D, world 0 is {dim}-D",
                scenes[s].dim
            )));
        }
        if let Some(problem) = jobs.iter().find_map(|j| j.flow.problem()) {
            return Err(Error::Input(problem));
        }
        if let Some(j) = jobs.iter().find(|j| !(j.field.k.is_finite() && j.field.k > 0.0)) {
            return Err(Error::Input(format!("k must be a positive number, found {}", fmt(j.field.k))));
        }
        // The range rule for each world and job that run together; agents come grouped by
        // world and job, so each pair is checked about once.
        let mut last = None;
        for (i, a) in agents.iter().enumerate() {
            if a.scene as usize >= scenes.len() || a.job as usize >= jobs.len() {
                return Err(Error::Input(format!("agent {i} names a world or job that is not in the batch")));
            }
            if last != Some((a.scene, a.job)) {
                last = Some((a.scene, a.job));
                let (scene, job) = (&scenes[a.scene as usize], &jobs[a.job as usize]);
                let problem = run_range::k_problem(scene, &job.field)
                    .or_else(|| run_range::step_problem(scene, &job.flow));
                if let Some(problem) = problem {
                    return Err(Error::Input(problem));
                }
            }
        }
        let stops = vec![Vec::new(); jobs.len()];
        Ok(Batch { dim, scenes, jobs, agents, stops })
    }

    /// The batch with known equilibria to stop at, one list per job (padded to 3-D; see
    /// `flow::may_stop` and `flow::at_known_equilibrium`): an agent of job `j` whose stall
    /// detector's wait has begun about a point of `stops[j]` is `stalled` there, before the
    /// detector's five windows are up. A stop shortens that wait, so a job with points needs
    /// the stall detector on. The points are those of the job's field in one world, so the
    /// agents of a job with points must all run in one scene, and every point must lie in its
    /// free space.
    pub fn with_stops(mut self, stops: Vec<Vec<[f64; 3]>>) -> Result<Batch> {
        if stops.len() != self.jobs.len() {
            return Err(Error::Input(format!(
                "{} lists of equilibria to stop at for a batch of {} jobs",
                stops.len(),
                self.jobs.len()
            )));
        }
        if let Some(j) = (0..stops.len()).find(|&j| !stops[j].is_empty() && !self.jobs[j].flow.stall) {
            return Err(Error::Input(format!(
                "job {j}: stopping at known equilibria shortens the stall detector's wait, so it needs stall detection on"
            )));
        }
        let mut scene_of: Vec<Option<u32>> = vec![None; self.jobs.len()];
        for a in &self.agents {
            if stops[a.job as usize].is_empty() {
                continue;
            }
            match scene_of[a.job as usize] {
                None => scene_of[a.job as usize] = Some(a.scene),
                Some(s) if s != a.scene => {
                    return Err(Error::Input(format!(
                        "job {} stops at the equilibria of one world, but its agents run in worlds {s} and {}",
                        a.job, a.scene
                    )));
                }
                Some(_) => {}
            }
        }
        for (j, points) in stops.iter().enumerate() {
            for p in points {
                let x = &p[..self.dim];
                if !(x.iter().all(|v| v.is_finite()) && p[self.dim..].iter().all(|&v| v == 0.0)) {
                    return Err(Error::Input(format!(
                        "job {j}: the equilibrium to stop at {p:?} is not a finite {}-D point",
                        self.dim
                    )));
                }
                if let Some(s) = scene_of[j] {
                    let scene = &self.scenes[s as usize];
                    let free = match self.dim {
                        2 => navfield_math::flow::in_free_space(&[p[0], p[1]], scene),
                        _ => navfield_math::flow::in_free_space(p, scene),
                    };
                    if !free {
                        return Err(Error::Input(format!(
                            "job {j}: the equilibrium to stop at {:?} is not in the free space of world {s}",
                            x
                        )));
                    }
                }
            }
        }
        self.stops = stops;
        Ok(self)
    }

    /// The dimension of every scene, 2 or 3 (2 for a batch without scenes).
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// The worlds, indexed by `Agent::scene`.
    pub fn scenes(&self) -> &[Scene] {
        &self.scenes
    }
    /// The jobs, indexed by `Agent::job`.
    pub fn jobs(&self) -> &[Job] {
        &self.jobs
    }
    /// The agents, in the order results come back.
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }
    /// The known equilibria job `job`'s agents stop at (empty for none).
    pub fn stops(&self, job: u32) -> &[[f64; 3]] {
        &self.stops[job as usize]
    }

    /// The agents `range` of this batch, with its worlds, jobs and equilibria to stop at.
    pub fn part(&self, range: std::ops::Range<usize>) -> Batch {
        Batch {
            dim: self.dim,
            scenes: self.scenes.clone(),
            jobs: self.jobs.clone(),
            agents: self.agents[range].to_vec(),
            stops: self.stops.clone(),
        }
    }
}

/// Agents per call of a backend that names no other size (`Backend::batch_len`): plenty
/// for the CPU's threads, and a call's agents and results (about 5 MB) add little to an
/// 8192^2 map's peak memory (BENCHMARKS.md).
pub const BATCH_LEN: usize = 1 << 16;

/// Something that runs a batch to the end (every agent to its outcome) and samples fields.
pub trait Backend {
    /// A short description for reports, e.g. `cpu (2 threads)`.
    fn name(&self) -> String;
    /// What decides the results, for provenance and for refusing to mix runs: backends with
    /// the same identity give the same results bit for bit (every CPU kernel is `cpu`; a GPU
    /// is named by its adapter and API).
    fn identity(&self) -> String;
    /// One result per agent, in the batch's order.
    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>>;
    /// Runs the batches `next` gives until it gives `None`, and hands each one's results to
    /// `done`, in order: what a caller with many batches (a basin map's blocks) uses, so that
    /// a backend may run one batch while the caller stores another's results and builds the
    /// next (the GPU's does). The results are `run`'s.
    fn run_stream(
        &self,
        next: &mut dyn FnMut() -> Result<Option<Batch>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        while let Some(batch) = next()? {
            done(self.run(&batch)?)?;
        }
        Ok(())
    }
    /// Every agent's path, every `every`-th step (the start and the end always), with its
    /// result. For a few agents: pictures and trajectory files.
    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>>;
    /// The field at each point (padded to 3-D).
    fn sample(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<FieldSample>>;
    /// The field at every pixel centre of `grid`, row-major.
    fn raster(&self, scene: &Scene, field: &Field, grid: &Grid) -> Result<Vec<FieldSample>>;
    /// `h` and `grad h` (`navfield_math::jacobian::h_jacobian`) at each point (padded to
    /// 3-D), padded to 3-D, `None` outside the free space: what an equilibrium search's
    /// Levenberg–Marquardt steps evaluate, a batch of trial points at a time. The CPU's
    /// numbers are the scalar function's bit for bit; the GPU's are f32 (or f64) kernels' and
    /// agree to their precision. This default runs the scalar function point by point.
    fn h_jacobian(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<simd::HJacobian>> {
        run_range::k_problem(scene, field).map_or(Ok(()), |p| Err(Error::Input(p)))?;
        Ok(points.iter().map(|p| simd::jacobian::scalar(p, scene, field)).collect())
    }
    /// How many agents a caller that splits a large job (a basin map) should hand one `run`:
    /// enough to keep the backend busy, few enough for steady progress reports.
    fn batch_len(&self) -> usize {
        BATCH_LEN
    }
    /// Where the time of every `run` so far went, phase by phase, for a backend that times
    /// its phases (the GPU's); empty otherwise.
    fn phases(&self) -> Vec<(&'static str, std::time::Duration)> {
        Vec::new()
    }
}
