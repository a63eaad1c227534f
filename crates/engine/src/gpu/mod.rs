//! The GPU backend: `shaders/advance.wgsl` advances every agent of a batch (many worlds at
//! once) up to K steps per dispatch, in a pipeline of the batch's dimension (2-D worlds in
//! vec2 with compact records, `layout::Dim2`) and the backend's precision: f32, or f64 on
//! adapters with SHADER_F64 (`Precision`); `shaders/raster.wgsl` samples the field in f32.
//! The f64 CPU path is the reference both are tested against.

mod context;
mod jacobian;
pub mod layout;
mod stream;

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;

pub use context::{GpuContext, adapters};

use super::cpu::CpuBackend;
use super::{Backend, Batch};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::shaders::{Dimension, ObstacleBinding, Precision, advance_module, raster_module};
use crate::shaders::{NO_OBSTACLE, OUTCOME_LIVE};
use layout::{AgentRecord, Dim2, Dim3, Real, Records};
use navfield_math::field::{Field, FieldSample, Scene};
use navfield_math::flow::{AgentResult, Outcome, TracedPath};
use navfield_math::run_range;

const MIN_STEPS_PER_DISPATCH: u32 = 1;
const MAX_STEPS_PER_DISPATCH: u32 = 16_384;
/// Agents per `run` for basin maps (`Backend::batch_len`).
const GPU_BATCH_LEN: usize = 1 << 22;

/// The wgpu backend: flows in f32 or f64 (`Precision`), field samples in f32 (from the CPU
/// path in f64). Its identity names the adapter and API, so results from different GPUs
/// never mix. No usable adapter is `Error::NoGpu`; a failure of the device while it works is
/// `Error::Gpu`, never a panic; a world f32 cannot hold, or one that passes an adapter's loop
/// limit, is `Error::Input`, pointing to `--backend cpu`.
pub struct GpuBackend {
    ctx: GpuContext,
    /// The arithmetic of the advance pipelines.
    precision: Precision,
    /// The advance modules by dimension and obstacle binding, and their pipelines by module
    /// and specialization, each built when a batch first needs it (the general ones, 2-D and
    /// 3-D with obstacles from storage, at the start, so that a failure shows there).
    advance: Mutex<AdvanceCache>,
    /// Whether batches run in pipelines made for them: a one-world batch's obstacles from a
    /// uniform buffer where they fit in one, and the overrides of `Special` where the batch
    /// allows; off, every batch runs the general pipeline (storage, no overrides), which
    /// tests compare against.
    pub specialize: bool,
    raster: wgpu::ComputePipeline,
    sample: wgpu::ComputePipeline,
    /// The `jacobian` pipeline (`Backend::h_jacobian`), built when first needed.
    jacobian: Mutex<Option<wgpu::ComputePipeline>>,
    /// Agents per tile; `None` fills one storage binding.
    pub max_tile: Option<usize>,
    /// Where the time of `run` went, summed over every call (`Backend::phases`).
    phases: Mutex<Phases>,
}

#[derive(Default)]
struct AdvanceCache {
    modules: HashMap<(Dimension, ObstacleBinding), wgpu::ShaderModule>,
    pipelines: HashMap<(Dimension, ObstacleBinding, Special), wgpu::ComputePipeline>,
}

/// The phases of `GpuBackend::run` and `run_stream`, timed on the host. `upload` creates a
/// batch's and a tile's buffers and queues their contents, which travel with the next
/// submission; `dispatch` submits and waits for a submission: its kernels, the 4-byte live
/// counts and the final states of the tiles that ended (`stream`); `host` builds initial
/// states, converts final states to results and hands finished batches to the caller, split
/// into the time spent while a submission ran on the GPU (`beside`) and while none did
/// (`alone`). `kernel` is the dispatches' time on the GPU's own clock (timestamp queries at
/// the start and end of each compute pass, first start to last end per submission), where
/// the adapter has timestamp queries. The GPU runs during `dispatch` and `host beside`, so
/// the kernel takes at most their sum.
#[derive(Clone, Copy, Debug, Default)]
struct Phases {
    upload: Duration,
    dispatch: Duration,
    host_beside: Duration,
    host_alone: Duration,
    kernel: Option<Duration>,
}

/// Where a dispatch's two timestamps land in its tile's counter buffer, after the live count:
/// query resolves need an offset aligned to 256 bytes.
const STAMPS_OFFSET: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

impl GpuBackend {
    /// Runs `f`, adding its time to the phase `pick` chooses.
    fn timed<T>(&self, pick: fn(&mut Phases) -> &mut Duration, f: impl FnOnce() -> T) -> T {
        let started = Instant::now();
        let out = f();
        self.add_time(pick, started.elapsed());
        out
    }

    /// The time of the phase `pick` chooses so far.
    fn phase(&self, pick: fn(&mut Phases) -> &mut Duration) -> Duration {
        self.phases.lock().map(|mut p| *pick(&mut p)).unwrap_or_default()
    }

    /// Adds `took` to the phase `pick` chooses.
    fn add_time(&self, pick: fn(&mut Phases) -> &mut Duration, took: Duration) {
        // A poisoned lock only loses a timing.
        if let Ok(mut p) = self.phases.lock() {
            *pick(&mut p) += took;
        }
    }
}

/// One tile of agents on the GPU. `shaders/advance.wgsl` reads the moving agents from one
/// set of buffers and writes those still moving, packed, with their tile indices, to the
/// other; an agent that ends writes its final state to `finals` at its tile index. So
/// compaction costs no transfer, and only the live count crosses to the host per dispatch.
struct Tile {
    pipeline: wgpu::ComputePipeline,
    /// Two sets of agent states and their tile indices.
    agents: [wgpu::Buffer; 2],
    ids: [wgpu::Buffer; 2],
    /// Each agent's final state, by tile index; the initial (live) state until it ends.
    finals: wgpu::Buffer,
    /// The live count at offset 0, and with timestamp queries (`stamps`) each dispatch's
    /// start and end ticks at `STAMPS_OFFSET`: one read-back per dispatch either way.
    live: wgpu::Buffer,
    stamps: Option<wgpu::QuerySet>,
    params: wgpu::Buffer,
    /// `groups[c]` reads set `c` and writes set `1 - c`.
    groups: [wgpu::BindGroup; 2],
    /// The set that holds the moving agents, and how many they are.
    current: usize,
    active: usize,
    len: usize,
}

/// Each job's known equilibria to stop at (`Batch::stops`), uploaded once, relative to the
/// target of the world the job's agents run in (the shaders' coordinates): a range per job
/// and the points, each buffer with at least one entry (a binding may not be empty).
struct StopBuffers {
    ranges: wgpu::Buffer,
    points: wgpu::Buffer,
}

/// The batch's worlds, obstacles and jobs, uploaded once, and each world's target: the
/// shaders' coordinates are relative to it.
struct SceneBuffers {
    worlds: wgpu::Buffer,
    obstacles: wgpu::Buffer,
    jobs: wgpu::Buffer,
    targets: Vec<[f64; 3]>,
    /// What every job of the batch agrees on.
    special: Special,
    /// How the advance kernel may read `obstacles`: every obstacle buffer can be bound as
    /// storage, and one world's that fits a uniform binding is padded to it.
    obstacle_binding: ObstacleBinding,
}

/// What an advance pipeline is specialized to: the `SPECIAL_*` overrides of
/// shaders/scene.wgsl, each `None` where the batch's jobs differ (the job's own is read), and
/// the obstacle count of a batch's only world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
struct Special {
    kind: Option<u32>,
    outer_barrier: Option<bool>,
    stall: Option<bool>,
    obstacles: Option<u32>,
}

impl Special {
    fn of(batch: &Batch) -> Special {
        let jobs = batch.jobs();
        fn agreed<T: PartialEq>(mut values: impl Iterator<Item = T>) -> Option<T> {
            let first = values.next()?;
            values.all(|v| v == first).then_some(first)
        }
        Special {
            kind: agreed(jobs.iter().map(|j| layout::field_kind_code(j.field.kind))),
            outer_barrier: agreed(jobs.iter().map(|j| j.field.outer_barrier)),
            stall: agreed(jobs.iter().map(|j| j.flow.stall)),
            obstacles: match batch.scenes() {
                [only] => Some(only.obstacles.len() as u32),
                _ => None,
            },
        }
    }

    /// The pipeline's override values.
    fn constants(&self) -> Vec<(&'static str, f64)> {
        use crate::shaders::{SPECIAL_KIND, SPECIAL_OBSTACLES, SPECIAL_OUTER_BARRIER, SPECIAL_STALL};
        [
            (SPECIAL_KIND, self.kind),
            (SPECIAL_OUTER_BARRIER, self.outer_barrier.map(u32::from)),
            (SPECIAL_STALL, self.stall.map(u32::from)),
            (SPECIAL_OBSTACLES, self.obstacles),
        ]
        .into_iter()
        .filter_map(|(name, v)| v.map(|v| (name, f64::from(v))))
        .collect()
    }
}

impl SceneBuffers {
    /// Every entry module binds its parameters at 0 and the scene data at 1 to 3; `rest`
    /// holds its own buffers.
    fn bind(
        &self,
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        params: &wgpu::Buffer,
        rest: &[(u32, &wgpu::Buffer)],
    ) -> wgpu::BindGroup {
        let mut entries = vec![(0, params), (1, &self.worlds), (2, &self.obstacles), (3, &self.jobs)];
        entries.extend_from_slice(rest);
        bind(ctx, pipeline, &entries)
    }
}

fn module(ctx: &GpuContext, source: &str, label: &str) -> wgpu::ShaderModule {
    let desc =
        wgpu::ShaderModuleDescriptor { label: Some(label), source: wgpu::ShaderSource::Wgsl(source.into()) };
    // Every loop in shaders/ counts up to a bound read from data (steps, obstacles, stop
    // points; tests/navfield/shaders.rs checks their form), so none runs forever, and the
    // forced loop bounding would only add a 64-bit counter to every iteration of the hot
    // loops. Bounds checks stay on.
    let checks =
        wgpu::ShaderRuntimeChecks { force_loop_bounding: false, ..wgpu::ShaderRuntimeChecks::checked() };
    // SAFETY: the one requirement of `force_loop_bounding: false` is that no loop is
    // infinite, which holds as above; wgpu still validates the module.
    unsafe { ctx.device.create_shader_module_trusted(desc, checks) }
}

/// The pipeline of `module`'s `entry` with the overrides `constants`.
fn pipeline(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: None,
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    })
}

fn bind(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    buffers: &[(u32, &wgpu::Buffer)],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .map(|(binding, b)| wgpu::BindGroupEntry { binding: *binding, resource: b.as_entire_binding() })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    })
}

fn uniform(ctx: &GpuContext, bytes: &[u8]) -> wgpu::Buffer {
    ctx.buffer_with("params", bytes, wgpu::BufferUsages::UNIFORM)
}

/// Why a scene's numbers, or the largest barrier and potential values over its workspace,
/// do not fit f32 (a valid f64 world may not: `A = 1e200 I`); `None` when they do.
fn beyond_f32(s: &Scene) -> Option<String> {
    // Coordinates and entries need only stay finite (a tiny one flushes harmlessly to 0);
    // the squared radii must stay normal, or the barriers vanish.
    let finite = |v: f64| v.is_finite() && v.abs() <= f64::from(f32::MAX);
    let normal = |v: f64| finite(v) && v.abs() >= f64::from(f32::MIN_POSITIVE);
    let reach = s.radius0_sq.sqrt();
    let largest = |m: &[[f64; 3]; 3]| m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    let dist = |c: &[f64; 3]| c.iter().zip(&s.center0).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
    let mut checks: Vec<(String, f64, bool)> = vec![
        ("the workspace radius squared".into(), s.radius0_sq, true),
        (
            "the potential's largest value".into(),
            3.0 * largest(&s.q) * (dist(&s.target) + reach).powi(2),
            false,
        ),
    ];
    checks.extend(s.center0.iter().chain(&s.target).map(|v| ("a coordinate".to_string(), *v, false)));
    checks.extend(s.q.iter().flatten().map(|v| ("an entry of Q".to_string(), *v, false)));
    for (i, o) in s.obstacles.iter().enumerate() {
        checks.push((format!("obstacle {i}: r^2"), o.r2, true));
        checks.extend(o.a.iter().flatten().map(|v| (format!("obstacle {i}: an entry of A"), *v, false)));
        checks.extend(o.center.iter().map(|v| (format!("obstacle {i}: a coordinate"), *v, false)));
        checks.push((
            format!("obstacle {i}: its largest beta over the workspace"),
            1.5 * largest(&o.a) * (dist(&o.center) + reach).powi(2),
            false,
        ));
    }
    checks
        .into_iter()
        .find(|(_, v, must_be_normal)| if *must_be_normal { !normal(*v) } else { !finite(*v) })
        .map(|(what, v, _)| format!("{what} is {v:e}"))
}

/// Why `field.k` is out of range for `scene` in the GPU's f32 (`run_range::k_problem_in`):
/// there k itself and the repulsion's weight `f0 / k` must fit f32, far narrower than f64.
fn f32_k_problem(scene: &Scene, field: &Field) -> Option<String> {
    const F32: run_range::Arithmetic = run_range::Arithmetic {
        name: "the GPU's f32",
        least_normal: f32::MIN_POSITIVE as f64,
        weight_exp: crate::shaders::K_WEIGHT_EXP_F32,
    };
    run_range::k_problem_in(scene, field, &F32)
        .map(|p| format!("{p}; or run it with --precision f64 or --backend cpu"))
}

/// The initial states of the batch's agents `ids`, in parallel: with the conversion of the
/// results, the host's work per agent, which a fast GPU would otherwise wait for.
fn initial_states<A: AgentRecord>(batch: &Batch, ids: &[usize]) -> Vec<A> {
    ids.par_iter()
        .map(|&i| {
            let a = &batch.agents()[i];
            let z = if batch.dim() == 3 { a.start[2] } else { 0.0 };
            let target = &batch.scenes()[a.scene as usize].target;
            A::start(&layout::relative(&[a.start[0], a.start[1], z], target), a.scene, a.job)
        })
        .collect()
}

/// `s`'s position back in world coordinates, from its world's target (`targets` by world).
fn position_of<A: AgentRecord>(s: &A, targets: &[[f64; 3]]) -> [f64; 3] {
    let p = s.position();
    let t = &targets[s.world() as usize];
    std::array::from_fn(|d| p[d] + t[d])
}

/// A tile's final states from their bytes; every agent must have ended.
fn finals_of<A: Pod + AgentRecord>(bytes: &[u8]) -> Result<Vec<A>> {
    let finals: Vec<A> = bytemuck::pod_collect_to_vec(bytes);
    match finals.iter().any(|s| s.outcome() == OUTCOME_LIVE) {
        true => Err(Error::Gpu("an agent was lost".into())),
        false => Ok(finals),
    }
}

fn result_of<A: AgentRecord>(s: &A, targets: &[[f64; 3]]) -> Result<AgentResult> {
    let outcome = Outcome::from_code(s.outcome())
        .ok_or_else(|| Error::Gpu(format!("agent finished with unknown outcome code {}", s.outcome())))?;
    Ok(AgentResult {
        outcome,
        steps: s.steps(),
        obstacle: (s.obstacle() != NO_OBSTACLE).then_some(s.obstacle()),
        position: position_of(s, targets),
    })
}

impl GpuBackend {
    /// The f32 backend.
    pub fn new() -> Result<GpuBackend> {
        GpuBackend::with_precision(Precision::F32)
    }

    /// Flows in `precision`; f64 needs an adapter with SHADER_F64, and fails with
    /// `Error::NoGpu` on one without.
    pub fn with_precision(precision: Precision) -> Result<GpuBackend> {
        let features = match precision {
            Precision::F32 => wgpu::Features::empty(),
            // 64-bit integers read the exponent off an f64's bits (shaders/f64.wgsl).
            Precision::F64 => wgpu::Features::SHADER_F64 | wgpu::Features::SHADER_INT64,
        };
        let ctx = GpuContext::new(features)?;
        let raster_module = module(&ctx, &raster_module(), "raster");
        let mut advance = AdvanceCache::default();
        for d in Dimension::ALL {
            let general = module(&ctx, &advance_module(d, precision, ObstacleBinding::Storage), "advance");
            advance.pipelines.insert(
                (d, ObstacleBinding::Storage, Special::default()),
                pipeline(&ctx, &general, "advance", &[]),
            );
            advance.modules.insert((d, ObstacleBinding::Storage), general);
        }
        let raster = pipeline(&ctx, &raster_module, "raster", &[]);
        let sample = pipeline(&ctx, &raster_module, "sample", &[]);
        ctx.wait()?;
        Ok(GpuBackend {
            ctx,
            precision,
            advance: Mutex::new(advance),
            specialize: true,
            raster,
            sample,
            jacobian: Mutex::new(None),
            max_tile: None,
            phases: Mutex::default(),
        })
    }

    /// The arithmetic of the flow kernels.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The device and adapter the backend runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// How long one wait for the GPU may take (default: `NAVFIELD_GPU_TIMEOUT_MS`, or a
    /// minute); a longer one fails with `Error::Gpu`.
    pub fn set_timeout(&mut self, timeout: std::time::Duration) {
        self.ctx.timeout = timeout;
    }

    /// How long one dispatch should take (default: `NAVFIELD_GPU_DISPATCH_MS`, else 20 ms, or
    /// 200 ms on a software adapter).
    pub fn set_dispatch_target(&mut self, target: std::time::Duration) {
        self.ctx.dispatch_target = target;
    }

    fn batch_buffers<R: Records>(&self, batch: &Batch) -> Result<(SceneBuffers, StopBuffers)> {
        if R::Real::PRECISION == Precision::F32 {
            // Agents come grouped by world and job (as `Batch::new` checks them in f64).
            let mut last = None;
            for a in batch.agents() {
                if last != Some((a.scene, a.job)) {
                    last = Some((a.scene, a.job));
                    let field = &batch.jobs()[a.job as usize].field;
                    if let Some(problem) = f32_k_problem(&batch.scenes()[a.scene as usize], field) {
                        return Err(Error::Input(problem));
                    }
                }
            }
        }
        let scenes: Vec<&Scene> = batch.scenes().iter().collect();
        let jobs: Vec<R::Job> = batch.jobs().iter().map(R::job).collect();
        let mut buffers = self.scene_buffers::<R>(&scenes, &jobs)?;
        buffers.special = Special::of(batch);
        // `Batch::with_stops` holds a job with points to one world.
        let mut world_of: Vec<Option<u32>> = vec![None; jobs.len()];
        for a in batch.agents() {
            world_of[a.job as usize].get_or_insert(a.scene);
        }
        let mut ranges = Vec::with_capacity(jobs.len());
        // `array<Vec>` of the module's dimension (shaders/scene.wgsl).
        let stride = R::DIMENSION.point_stride();
        let mut points: Vec<R::Real> = Vec::new();
        for j in 0..jobs.len() as u32 {
            let stops = batch.stops(j);
            ranges
                .push(layout::StopRange { start: (points.len() / stride) as u32, count: stops.len() as u32 });
            let target = world_of[j as usize].map_or([0.0; 3], |w| buffers.targets[w as usize]);
            for p in stops {
                let r = layout::relative(p, &target);
                points.extend((0..stride).map(|d| r.get(d).map_or(R::Real::default(), |&v| Real::of(v))));
            }
        }
        if points.len() / stride > self.ctx.max_binding_elems(stride * size_of::<R::Real>()) {
            return Err(Error::Input(format!(
                "{} equilibria to stop at exceed one GPU storage binding",
                points.len() / stride
            )));
        }
        if points.is_empty() {
            points.resize(stride, R::Real::default());
        }
        let stops = StopBuffers {
            ranges: self.ctx.storage_buffer("stop ranges", bytemuck::cast_slice(&ranges)),
            points: self.ctx.storage_buffer("stop points", bytemuck::cast_slice(&points)),
        };
        Ok((buffers, stops))
    }

    /// Every job starts here: a device lost since the last one fails now, before any call
    /// that wgpu would answer with a panic.
    fn scene_buffers<R: Records>(&self, scenes: &[&Scene], jobs: &[R::Job]) -> Result<SceneBuffers> {
        self.ctx.check()?;
        let mut worlds = Vec::with_capacity(scenes.len());
        let mut obstacles = Vec::new();
        for (i, s) in scenes.iter().enumerate() {
            if let Some(problem) = beyond_f32(s).filter(|_| R::Real::PRECISION == Precision::F32) {
                return Err(Error::Input(format!(
                    "world {i}: {problem}, beyond what the GPU's f32 arithmetic holds; run it with --backend cpu"
                )));
            }
            worlds.push(R::world(s, obstacles.len() as u32));
            obstacles.extend(s.obstacles.iter().map(|o| R::obstacle(o, &s.target)));
        }
        for (what, n, size) in [
            ("worlds", worlds.len(), size_of::<R::World>()),
            ("obstacles", obstacles.len(), size_of::<R::Obstacle>()),
        ] {
            if n > self.ctx.max_binding_elems(size) {
                return Err(Error::Input(format!("{n} {what} exceed one GPU storage binding")));
            }
        }
        // Uniform for one world, where every lane reads the same obstacle: a GPU's constant
        // cache serves lanes reading different addresses one address at a time, which a batch
        // of many worlds would do.
        let mut obstacle_bytes = bytemuck::cast_slice::<R::Obstacle, u8>(&obstacles).to_vec();
        let fits = self.ctx.uniform_elems(size_of::<R::Obstacle>());
        let obstacle_binding = if scenes.len() == 1 && obstacles.len() <= fits {
            obstacle_bytes.resize(fits * size_of::<R::Obstacle>(), 0);
            ObstacleBinding::Uniform(fits as u32)
        } else {
            ObstacleBinding::Storage
        };
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::UNIFORM;
        Ok(SceneBuffers {
            worlds: self.ctx.storage_buffer("worlds", bytemuck::cast_slice(&worlds)),
            obstacles: self.ctx.buffer_with("obstacles", &obstacle_bytes, usage),
            jobs: self.ctx.storage_buffer("jobs", bytemuck::cast_slice(jobs)),
            targets: scenes.iter().map(|s| s.target).collect(),
            special: Special::default(),
            obstacle_binding,
        })
    }

    fn tile_len(&self, elem: usize) -> usize {
        let fit = self.ctx.max_binding_elems(elem).min(self.ctx.tile_limit.unwrap_or(usize::MAX)).max(1);
        self.max_tile.map_or(fit, |t| t.clamp(1, fit))
    }

    /// The advance pipeline for `R`'s records and `scenes`: its obstacle binding and what
    /// its jobs agree on.
    fn advance_pipeline<R: Records>(&self, scenes: &SceneBuffers) -> Result<wgpu::ComputePipeline> {
        let (binding, special) = if self.specialize {
            (scenes.obstacle_binding, scenes.special)
        } else {
            (ObstacleBinding::Storage, Special::default())
        };
        let mut cache = self.advance.lock().map_err(|_| Error::Gpu("pipeline cache poisoned".into()))?;
        let AdvanceCache { modules, pipelines } = &mut *cache;
        let (ctx, dim) = (&self.ctx, R::DIMENSION);
        if let Some(p) = pipelines.get(&(dim, binding, special)) {
            return Ok(p.clone());
        }
        let module = modules
            .entry((dim, binding))
            .or_insert_with(|| module(ctx, &advance_module(dim, self.precision, binding), "advance"));
        let p = pipeline(ctx, module, "advance", &special.constants());
        pipelines.insert((dim, binding, special), p.clone());
        Ok(p)
    }

    /// The buffers and bind groups that advance one tile of agents.
    fn tile<R: Records>(
        &self,
        (scenes, stops): &(SceneBuffers, StopBuffers),
        states: &[R::Agent],
    ) -> Result<Tile> {
        let ctx = &self.ctx;
        let pipeline = self.advance_pipeline::<R>(scenes)?;
        let bytes = std::mem::size_of_val(states) as u64;
        let ids: Vec<u32> = (0..states.len() as u32).collect();
        let agents =
            [ctx.storage_buffer("agents", bytemuck::cast_slice(states)), ctx.storage_empty("agents", bytes)];
        let ids = [
            ctx.storage_buffer("agent ids", bytemuck::cast_slice(&ids)),
            ctx.storage_empty("agent ids", (ids.len() * 4) as u64),
        ];
        let finals = ctx.storage_buffer("final states", bytemuck::cast_slice(states));
        let stamps = ctx.timestamp_period.map(|_| {
            ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("dispatch timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            })
        });
        let live = ctx.buffer_with(
            "live",
            &[0u8; (STAMPS_OFFSET + 16) as usize],
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        );
        let params = uniform(ctx, bytemuck::bytes_of(&layout::AdvanceParams::zeroed()));
        let group = |c: usize| {
            let own = [
                (4, &agents[c]),
                (5, &live),
                (6, &stops.ranges),
                (7, &stops.points),
                (8, &ids[c]),
                (9, &agents[1 - c]),
                (10, &ids[1 - c]),
                (11, &finals),
            ];
            scenes.bind(ctx, &pipeline, &params, &own)
        };
        let groups = [group(0), group(1)];
        Ok(Tile {
            pipeline,
            agents,
            ids,
            finals,
            live,
            stamps,
            params,
            groups,
            current: 0,
            active: states.len(),
            len: states.len(),
        })
    }

    /// Encodes into `enc` one dispatch of up to `steps` steps for the tile's moving agents,
    /// its parameters and zeroed live count queued to travel with the submission.
    fn encode_advance(&self, enc: &mut wgpu::CommandEncoder, tile: &Tile, steps: u32) {
        let ctx = &self.ctx;
        let (gx, gy, row_width) = ctx.dispatch_size(tile.active);
        let p = layout::AdvanceParams { count: tile.active as u32, steps, row_width, _pad0: 0 };
        ctx.queue.write_buffer(&tile.params, 0, bytemuck::bytes_of(&p));
        ctx.queue.write_buffer(&tile.live, 0, &[0u8; 4]);
        {
            let timestamp_writes = tile.stamps.as_ref().map(|query_set| wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(0),
                end_of_pass_write_index: Some(1),
            });
            let mut pass =
                enc.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes });
            pass.set_pipeline(&tile.pipeline);
            pass.set_bind_group(0, &tile.groups[tile.current], &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        if let Some(q) = &tile.stamps {
            enc.resolve_query_set(q, 0..2, &tile.live, STAMPS_OFFSET);
        }
    }

    /// How much of the tile's live buffer a dispatch reads back: the count, and the
    /// timestamps where there are any.
    fn live_size(tile: &Tile) -> u64 {
        if tile.stamps.is_some() { STAMPS_OFFSET + 16 } else { 4 }
    }

    /// Takes the read-back of a dispatch's live buffer: the moving agents, so many, are now in
    /// the tile's other set. Returns the dispatch's start and end ticks where timestamped.
    fn take_live(&self, tile: &mut Tile, bytes: &[u8]) -> Result<Option<(u64, u64)>> {
        let word =
            |at: usize| bytes.get(at..at + 8).map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default()));
        let stamps =
            match (tile.stamps.is_some(), word(STAMPS_OFFSET as usize), word(STAMPS_OFFSET as usize + 8)) {
                (true, Some(start), Some(end)) => Some((start, end)),
                _ => None,
            };
        let count: [u8; 4] = bytes
            .get(..4)
            .and_then(|b| b.try_into().ok())
            .ok_or_else(|| Error::Gpu("live counter".into()))?;
        let live = u32::from_le_bytes(count) as usize;
        if live > tile.active {
            return Err(Error::Gpu(format!("{live} agents live after a dispatch of {}", tile.active)));
        }
        tile.current = 1 - tile.current;
        tile.active = live;
        Ok(stamps)
    }

    /// Adds the GPU's time from the first start to the last end of `stamps` to the `kernel`
    /// phase, and returns it; `None` without timestamp queries.
    fn kernel_span(&self, stamps: impl Iterator<Item = (u64, u64)>) -> Option<Duration> {
        let period = self.ctx.timestamp_period?;
        let (start, end) = stamps.fold(None, |span: Option<(u64, u64)>, (s, e)| match span {
            None => Some((s, e)),
            Some((s0, e0)) => Some((s0.min(s), e0.max(e))),
        })?;
        let took = Duration::from_nanos((end.saturating_sub(start) as f64 * f64::from(period)) as u64);
        if let Ok(mut p) = self.phases.lock() {
            *p.kernel.get_or_insert_default() += took;
        }
        Some(took)
    }

    /// One dispatch of up to `steps` steps for the tile's moving agents, waited for; returns
    /// how many are still moving.
    fn advance_once(&self, tile: &mut Tile, steps: u32) -> Result<usize> {
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        self.encode_advance(&mut enc, tile, steps);
        let bytes = self.ctx.submit_and_read(enc, &tile.live, GpuBackend::live_size(tile))?;
        let stamps = self.take_live(tile, &bytes)?;
        self.kernel_span(stamps.into_iter());
        Ok(tile.active)
    }

    fn read_states<A: Pod>(&self, buffer: &wgpu::Buffer, count: usize) -> Result<Vec<A>> {
        let bytes = self.ctx.read_back(buffer, (count * size_of::<A>()) as u64)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// The moving agents' states and their tile indices.
    fn read_moving<A: Pod>(&self, tile: &Tile) -> Result<Vec<(usize, A)>> {
        if tile.active == 0 {
            return Ok(Vec::new());
        }
        let states: Vec<A> = self.read_states(&tile.agents[tile.current], tile.active)?;
        let ids: Vec<u32> = self.read_states(&tile.ids[tile.current], tile.active)?;
        Ok(ids.into_iter().map(|i| i as usize).zip(states).collect())
    }

    /// The tile's final states, read back once, when all have ended.
    fn read_finals<A: Pod + AgentRecord>(&self, tile: &Tile) -> Result<Vec<A>> {
        finals_of(&self.ctx.read_back(&tile.finals, GpuBackend::finals_size::<A>(tile))?)
    }

    /// The bytes of a tile's final states.
    fn finals_size<A>(tile: &Tile) -> u64 {
        (tile.len * size_of::<A>()) as u64
    }

    /// The most steps one dispatch of `batch` may take: `MAX_STEPS_PER_DISPATCH`, or fewer
    /// where the adapter limits an invocation's loop iterations. The loops of one step in
    /// shaders/advance.wgsl and field.wgsl: the step loop, the obstacle pairs in `field_h`
    /// and the known equilibria in `at_known_equilibrium`, each counted one more for the
    /// test that ends it; once per dispatch, `in_free_space`'s loop over the obstacles.
    /// A batch whose one step alone passes the limit fails with `Error::Input`.
    fn max_steps_per_dispatch(&self, batch: &Batch) -> Result<u32> {
        let Some(limit) = self.ctx.loop_limit else { return Ok(MAX_STEPS_PER_DISPATCH) };
        let obstacles = batch.scenes().iter().map(|s| s.obstacles.len()).max().unwrap_or(0) as u32;
        let stops = (0..batch.jobs().len() as u32).map(|j| batch.stops(j).len()).max().unwrap_or(0) as u32;
        let per_step = 1 + (obstacles / 2 + 1) + (stops + 1);
        // One step of margin per step, and the dispatch's own loop once more.
        let once = obstacles + 2;
        match limit.saturating_sub(once) / (per_step + 1) {
            0 => Err(self.beyond_loop_limit(obstacles, stops)),
            k => Ok(k.min(MAX_STEPS_PER_DISPATCH)),
        }
    }

    fn beyond_loop_limit(&self, obstacles: u32, stops: u32) -> Error {
        Error::Input(format!(
            "a world of {obstacles} obstacles with {stops} equilibria to stop at takes more loop iterations \
             per step than {} allows a shader; run it with --backend cpu",
            self.ctx.info.name
        ))
    }

    fn run_samples(
        &self,
        scene: &Scene,
        field: &Field,
        n: usize,
        raster: Option<&Grid>,
        points: &[[f64; 3]],
    ) -> Result<Vec<FieldSample>> {
        let ctx = &self.ctx;
        // One loop over the obstacles per invocation.
        if self.ctx.loop_limit.is_some_and(|limit| scene.obstacles.len() as u64 + 2 > u64::from(limit)) {
            return Err(self.beyond_loop_limit(scene.obstacles.len() as u32, 0));
        }
        if let Some(problem) = f32_k_problem(scene, field) {
            return Err(Error::Input(problem));
        }
        // Pictures are few and cheap: every world through the 3-D records, in f32.
        let job = Dim3::<f32>::job(&super::Job { field: *field, flow: Default::default() });
        let scenes = self.scene_buffers::<Dim3<f32>>(&[scene], &[job])?;
        let elem = size_of::<layout::FieldSample>();
        let tile = self.tile_len(elem.max(16));
        let mut out = Vec::with_capacity(n);
        for first in (0..n).step_by(tile) {
            let count = tile.min(n - first);
            let (gx, gy, row_width) = ctx.dispatch_size(count);
            let mut p = layout::RasterParams {
                count: count as u32,
                row_width,
                first: first as u32,
                ..Default::default()
            };
            if let Some(g) = raster {
                let origin = layout::relative(&g.origin, &scene.target);
                let (tu, tv) = (scene.target[g.axes.0], scene.target[g.axes.1]);
                p.origin = [origin[0] as f32, origin[1] as f32, origin[2] as f32];
                p.width = g.width;
                p.height = g.height;
                p.u_min = (g.u_range.0 - tu) as f32;
                p.u_max = (g.u_range.1 - tu) as f32;
                p.v_min = (g.v_range.0 - tv) as f32;
                p.v_max = (g.v_range.1 - tv) as f32;
                p.axis_u = g.axes.0 as u32;
                p.axis_v = g.axes.1 as u32;
            }
            let params = uniform(ctx, bytemuck::bytes_of(&p));
            let samples = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("samples"),
                size: (count * elem) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let (pipe, group) = match raster {
                Some(_) => {
                    let g = scenes.bind(ctx, &self.raster, &params, &[(5, &samples)]);
                    (&self.raster, g)
                }
                None => {
                    let pts: Vec<[f32; 4]> = points[first..first + count]
                        .iter()
                        .map(|x| {
                            let r = layout::relative(x, &scene.target);
                            [r[0] as f32, r[1] as f32, r[2] as f32, 0.0]
                        })
                        .collect();
                    let pbuf = ctx.storage_buffer("points", bytemuck::cast_slice(&pts));
                    let g = scenes.bind(ctx, &self.sample, &params, &[(4, &pbuf), (5, &samples)]);
                    (&self.sample, g)
                }
            };
            let mut enc = ctx.device.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(pipe);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            let bytes = ctx.submit_and_read(enc, &samples, (count * elem) as u64)?;
            let got: &[layout::FieldSample] = bytemuck::cast_slice(&bytes);
            out.extend(got.iter().map(|s| {
                if s.free == 0 {
                    FieldSample {
                        free: false,
                        direction: [f64::NAN; 3],
                        log_norm: f64::NAN,
                        log_phi: f64::NAN,
                    }
                } else {
                    FieldSample {
                        free: true,
                        direction: [
                            f64::from(s.direction[0]),
                            f64::from(s.direction[1]),
                            f64::from(s.direction[2]),
                        ],
                        log_norm: f64::from(s.log_norm),
                        log_phi: f64::from(s.log_phi),
                    }
                }
            }));
        }
        Ok(out)
    }
}

impl GpuBackend {
    fn trace_in<R: Records>(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        let every = every.max(1);
        let max_steps = self.max_steps_per_dispatch(batch)?;
        let buffers = self.batch_buffers::<R>(batch)?;
        let mut out = Vec::with_capacity(batch.agents().len());
        let all: Vec<usize> = (0..batch.agents().len()).collect();
        for ids in all.chunks(self.tile_len(size_of::<R::Agent>())) {
            let states: Vec<R::Agent> = initial_states(batch, ids);
            let mut paths: Vec<TracedPath> =
                states.iter().map(|s| vec![(0, position_of(s, &buffers.0.targets))]).collect();
            let mut tile = self.tile::<R>(&buffers, &states)?;
            while tile.active > 0 {
                // `every` steps, in dispatches of at most `max_steps`.
                let mut left = every;
                while left > 0 && tile.active > 0 {
                    let k = left.min(max_steps);
                    self.advance_once(&mut tile, k)?;
                    left -= k;
                }
                for (j, s) in self.read_moving::<R::Agent>(&tile)? {
                    if paths[j].last().is_none_or(|(t, _)| *t != s.steps()) {
                        paths[j].push((s.steps(), position_of(&s, &buffers.0.targets)));
                    }
                }
            }
            for (mut path, s) in paths.into_iter().zip(self.read_finals::<R::Agent>(&tile)?) {
                if path.last().is_none_or(|(t, _)| *t != s.steps()) {
                    path.push((s.steps(), position_of(&s, &buffers.0.targets)));
                }
                out.push((path, result_of(&s, &buffers.0.targets)?));
            }
        }
        Ok(out)
    }
}

impl Backend for GpuBackend {
    /// f32 results keep the identity they had before f64 existed, so that earlier outputs
    /// still resume and merge with new ones; f64 results say so, and never mix with them.
    fn identity(&self) -> String {
        match self.precision {
            Precision::F32 => format!("gpu: {} ({:?})", self.ctx.info.name, self.ctx.info.backend),
            Precision::F64 => format!("gpu f64: {} ({:?})", self.ctx.info.name, self.ctx.info.backend),
        }
    }

    fn name(&self) -> String {
        format!("gpu ({}, {:?}, {})", self.ctx.info.name, self.ctx.info.backend, self.precision)
    }

    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>> {
        let mut out = None;
        self.stream(batch, None, &mut |r| {
            out = Some(r);
            Ok(())
        })?;
        out.ok_or_else(|| Error::Gpu("a batch's results never came".into()))
    }

    /// Tiles of consecutive batches run side by side, and the host's work beside the GPU's
    /// (`stream`).
    fn run_stream(
        &self,
        next: &mut dyn FnMut() -> Result<Option<Batch>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        match next()? {
            Some(first) => self.stream(&first, Some(next), done),
            None => Ok(()),
        }
    }

    /// Dispatches of exactly `every` steps, every state read back after each: meant for a
    /// few agents.
    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        match (batch.dim(), self.precision) {
            (2, Precision::F32) => self.trace_in::<Dim2<f32>>(batch, every),
            (2, Precision::F64) => self.trace_in::<Dim2<f64>>(batch, every),
            (_, Precision::F32) => self.trace_in::<Dim3<f32>>(batch, every),
            (_, Precision::F64) => self.trace_in::<Dim3<f64>>(batch, every),
        }
    }

    /// In f64, field values come from the f64 CPU path: Vulkan has no f64 log or exp, and
    /// values for pictures and `eval` cost little beside flows.
    fn sample(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<FieldSample>> {
        match self.precision {
            Precision::F32 => self.run_samples(scene, field, points.len(), None, points),
            Precision::F64 => CpuBackend::default().sample(scene, field, points),
        }
    }

    /// In the backend's precision (f32, or f64), from `shaders/jacobian.wgsl`.
    fn h_jacobian(
        &self,
        scene: &Scene,
        field: &Field,
        points: &[[f64; 3]],
    ) -> Result<Vec<crate::simd::HJacobian>> {
        run_range::k_problem(scene, field).map_or(Ok(()), |p| Err(Error::Input(p)))?;
        self.run_h_jacobian(scene, field, points)
    }

    fn raster(&self, scene: &Scene, field: &Field, grid: &Grid) -> Result<Vec<FieldSample>> {
        grid.check()?;
        match self.precision {
            Precision::F32 => self.run_samples(scene, field, grid.len(), Some(grid), &[]),
            Precision::F64 => CpuBackend::default().raster(scene, field, grid),
        }
    }

    /// Basin maps hand the GPU this many agents per call: an H100 holds 135-270 thousand
    /// resident threads, and a call's slowest agents idle the rest of the card.
    fn batch_len(&self) -> usize {
        GPU_BATCH_LEN
    }

    fn phases(&self) -> Vec<(&'static str, Duration)> {
        let p = self.phases.lock().map(|p| *p).unwrap_or_default();
        let mut v = vec![
            ("upload", p.upload),
            ("dispatch", p.dispatch),
            ("host beside the GPU", p.host_beside),
            ("host alone", p.host_alone),
        ];
        v.extend(p.kernel.map(|k| ("kernel (GPU clock)", k)));
        v
    }
}
