//! Basin-of-attraction maps: where the flow from every pixel of a grid (`navfield_engine::Grid`)
//! ends, and the spurious attractors its stalled agents gather at.

use crate::stops::StopPoints;
use crate::{Error, Result};
use navfield_engine::Grid;
use navfield_engine::{Agent, Backend, Batch, Job};
use navfield_math::consts::OUTCOME_INVALID_START;
use navfield_math::field::{Field, Scene};
use navfield_math::flow::{AgentResult, FlowParams, Outcome};
use navfield_math::world::World;

/// End points of stalled agents closer than this many step sizes belong to one attractor:
/// a trapped agent oscillates within a few steps of its minimum.
const CLUSTER_RADIUS_ETAS: f64 = 25.0;

/// Probes of a candidate attractor start this many step sizes from it.
const PROBE_ETAS: f64 = 10.0;

/// Unit directions to probe around a point: 8 in the plane in 2-D, the 6 axis and 8 diagonal
/// directions in 3-D.
fn probe_directions(dim: usize, axes: (usize, usize)) -> Vec<[f64; 3]> {
    if dim == 2 {
        return (0..8)
            .map(|j| {
                let a = std::f64::consts::FRAC_PI_4 * j as f64 + 0.3;
                let mut d = [0.0; 3];
                d[axes.0] = a.cos();
                d[axes.1] = a.sin();
                d
            })
            .collect();
    }
    let mut v = Vec::new();
    for i in 0..3 {
        for s in [1.0, -1.0] {
            let mut d = [0.0; 3];
            d[i] = s;
            v.push(d);
        }
    }
    let c = 1.0 / 3f64.sqrt();
    for sx in [c, -c] {
        for sy in [c, -c] {
            for sz in [c, -c] {
                v.push([sx, sy, sz]);
            }
        }
    }
    v
}

/// A spurious attractor: where stalled agents gather.
#[derive(Clone, Debug, PartialEq)]
pub struct Attractor {
    /// 1, 2, ... by decreasing basin size; the target is attractor 0. Only points that take
    /// back most agents started around them count: a saddle's stable manifold does not.
    pub id: u32,
    /// The mean end point of its stalled agents, padded to 3-D.
    pub position: [f64; 3],
    /// How many pixels of the map stalled in it: its basin's size, which orders the ids. In
    /// a refined map an inherited pixel counts with its source.
    pub pixels: usize,
}

/// Where the flow from every pixel centre ends.
#[derive(Clone, Debug)]
pub struct BasinMap {
    /// The pixels, whose centres are the agents' starts: `width x height` over a box of one
    /// plane of the world (in 2-D, the x-y plane).
    pub grid: Grid,
    /// The world's dimension, 2 or 3: how many numbers each pixel has in `finals`.
    pub dim: usize,
    /// The field the agents followed, with its k and outer barrier.
    pub field: Field,
    /// The flow parameters every agent ran with; their step size eta also sets the radius
    /// within which stalled end points form one attractor.
    pub flow: FlowParams,
    /// Outcome codes, row-major from the top-left.
    pub labels: Vec<u8>,
    /// Attractor id per pixel: 0 for the target, 1.. for spurious ones, -1 for none.
    pub attractor: Vec<i32>,
    /// Steps each pixel's agent took until its outcome was decided; 0 for a pixel a refined
    /// map inherited, which ran no flow of its own.
    pub steps: Vec<u32>,
    /// Obstacle entered, per pixel (`u32::MAX` for none).
    pub obstacle: Vec<u32>,
    /// Final positions, `dim` numbers per pixel.
    pub finals: Vec<f32>,
    /// The spurious attractors, in order of id (decreasing basin size); the target, id 0,
    /// is not among them.
    pub attractors: Vec<Attractor>,
    /// `Backend::name` of the backend that ran the flow, for reports; `backend_identity` is
    /// what decides the results.
    pub backend: String,
    /// `Backend::identity`: what decides the results.
    pub backend_identity: String,
    /// Wall-clock seconds the map took, the search for `stops` included; for a map merged
    /// from tiles, the tiles' seconds and the merge's.
    pub wall_seconds: f64,
    /// How the map was refined (`BasinMap::refine`); `None` when every pixel was computed.
    pub refinement: Option<crate::refinement::Refinement>,
    /// The known equilibria its agents stopped at (`stops`); `None`: the paper's flow.
    pub stops: Option<StopPoints>,
}

/// What the flow did from a run of consecutive pixels of a grid, in pixel order.
pub(crate) struct Pixels {
    pub labels: Vec<u8>,
    pub steps: Vec<u32>,
    /// The obstacle entered (`u32::MAX` for none).
    pub obstacle: Vec<u32>,
    /// `dim` numbers per pixel.
    pub finals: Vec<f32>,
}

/// A batch of agents in one scene on one job, stopping at `stops` where given.
pub(crate) fn one_job_batch(
    scene: &Scene,
    job: Job,
    stops: Option<&StopPoints>,
    agents: Vec<Agent>,
) -> Result<Batch> {
    let batch = Batch::new(vec![scene.clone()], vec![job], agents)?;
    match stops {
        None => Ok(batch),
        Some(s) => batch.with_stops(vec![s.points.clone()]),
    }
}

/// The batch of one job's agents from the centres of the pixels `pixels` of `grid`.
pub(crate) fn pixel_batch(
    scene: &Scene,
    job: Job,
    stops: Option<&StopPoints>,
    grid: &Grid,
    pixels: impl Iterator<Item = usize>,
) -> Result<Batch> {
    let agents = pixels.map(|i| Agent { scene: 0, job: 0, start: grid.pixel_centre(i) }).collect();
    one_job_batch(scene, job, stops, agents)
}

/// Runs the flow from the pixel centres `pixels` of `grid`, in blocks of the backend's
/// `batch_len`, streamed (`Backend::run_stream`: a block's results are stored while the next
/// runs); `progress(done)` after each block. A pixel's result depends on its centre alone, so
/// a band of rows run on its own gives the same numbers as the whole grid (tiles rely on it).
pub(crate) fn run_pixels(
    scene: &Scene,
    (field, flow, stops): (Field, FlowParams, Option<&StopPoints>),
    grid: &Grid,
    dim: usize,
    pixels: std::ops::Range<usize>,
    backend: &dyn Backend,
    progress: &dyn Fn(usize),
) -> Result<Pixels> {
    let n = pixels.len();
    let mut out = Pixels {
        labels: Vec::with_capacity(n),
        steps: Vec::with_capacity(n),
        obstacle: Vec::with_capacity(n),
        finals: Vec::with_capacity(n * dim),
    };
    let block = backend.batch_len();
    let mut firsts = pixels.clone().step_by(block);
    let mut next = || -> Result<Option<Batch>> {
        let Some(first) = firsts.next() else { return Ok(None) };
        pixel_batch(scene, Job { field, flow }, stops, grid, first..(first + block).min(pixels.end)).map(Some)
    };
    let mut done = |results: Vec<AgentResult>| -> Result<()> {
        for r in results {
            out.labels.push(r.outcome.code() as u8);
            out.steps.push(r.steps);
            out.obstacle.push(r.obstacle.unwrap_or(u32::MAX));
            out.finals.extend(r.position[..dim].iter().map(|&v| v as f32));
        }
        progress(out.labels.len());
        Ok(())
    };
    backend.run_stream(&mut next, &mut done)?;
    Ok(out)
}

/// A pixel's attractor before the stalled end points are clustered: 0 where it reached the
/// target, -1 elsewhere (`BasinMap::find_attractors` numbers the rest).
pub fn initial_attractor(label: u8) -> i32 {
    if u32::from(label) == Outcome::Converged.code() { 0 } else { -1 }
}

impl BasinMap {
    /// Runs the flow from every pixel centre of `grid`; `progress(done)` after each block.
    pub fn compute(
        world: &World,
        field: Field,
        flow: FlowParams,
        grid: Grid,
        backend: &dyn Backend,
        progress: &dyn Fn(usize),
    ) -> Result<BasinMap> {
        BasinMap::compute_with(world, field, flow, grid, None, backend, progress)
    }

    /// `compute`, every agent stopping at `stops` where given (`stops`; `StopPoints::find`
    /// locates them). The map's `wall_seconds` include the search's.
    pub fn compute_with(
        world: &World,
        field: Field,
        flow: FlowParams,
        grid: Grid,
        stops: Option<StopPoints>,
        backend: &dyn Backend,
        progress: &dyn Fn(usize),
    ) -> Result<BasinMap> {
        let started = std::time::Instant::now();
        let scene = Scene::from_world(world);
        let mut map = BasinMap::empty(world, field, flow, grid, backend)?;
        map.stops = stops;
        let pixels = 0..grid.len();
        let run =
            run_pixels(&scene, (field, flow, map.stops.as_ref()), &grid, map.dim, pixels, backend, progress)?;
        map.attractor = run.labels.iter().map(|&l| initial_attractor(l)).collect();
        (map.labels, map.steps, map.obstacle, map.finals) = (run.labels, run.steps, run.obstacle, run.finals);
        map.find_attractors(&scene, backend)?;
        map.wall_seconds = started.elapsed().as_secs_f64() + map.search_seconds();
        Ok(map)
    }

    /// How long locating the known equilibria took, where the map stops at them.
    pub(crate) fn search_seconds(&self) -> f64 {
        self.stops.as_ref().map_or(0.0, |s| s.search_seconds)
    }

    /// A map of `grid` with no pixels yet, once the grid is checked against the world.
    pub fn empty(
        world: &World,
        field: Field,
        flow: FlowParams,
        grid: Grid,
        backend: &dyn Backend,
    ) -> Result<BasinMap> {
        grid.check()?;
        if world.dim == 2 && (grid.axes != (0, 1) || grid.origin[2] != 0.0) {
            return Err(Error::Input("a 2-D world's grid lies in the x-y plane".into()));
        }
        let n = grid.len();
        let dim = world.dim;
        Ok(BasinMap {
            grid,
            dim,
            field,
            flow,
            labels: Vec::with_capacity(n),
            attractor: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            obstacle: Vec::with_capacity(n),
            finals: Vec::with_capacity(n * dim),
            attractors: Vec::new(),
            backend: backend.name(),
            backend_identity: backend.identity(),
            wall_seconds: 0.0,
            refinement: None,
            stops: None,
        })
    }

    /// Numbers the spurious attractors from the stalled pixels' end points: `attractor` must
    /// hold 0 for converged pixels and -1 for the others.
    pub fn find_attractors(&mut self, scene: &Scene, backend: &dyn Backend) -> Result<()> {
        self.cluster_stalled();
        self.keep_stable_attractors(scene, backend)
    }

    /// Groups the end points of stalled agents into attractors, numbered by basin size. A
    /// pixel's cluster is kept in `attractor` itself (its index + 1 until the clusters are
    /// numbered), not in lists of members: at 8192² those would take 8 bytes per stalled pixel.
    fn cluster_stalled(&mut self) {
        let radius = CLUSTER_RADIUS_ETAS * self.flow.eta;
        let dim = self.dim;
        // (representative, sum of positions, members)
        let mut clusters: Vec<([f64; 3], [f64; 3], usize)> = Vec::new();
        for i in 0..self.labels.len() {
            if u32::from(self.labels[i]) != navfield_math::consts::OUTCOME_STALLED {
                continue;
            }
            let mut p = [0.0; 3];
            for d in 0..dim {
                p[d] = f64::from(self.finals[i * dim + d]);
            }
            let near = clusters.iter().position(|(rep, _, _)| {
                (0..3).map(|d| (rep[d] - p[d]).powi(2)).sum::<f64>() < radius * radius
            });
            let c = match near {
                Some(c) => {
                    let (_, sum, members) = &mut clusters[c];
                    (0..3).for_each(|d| sum[d] += p[d]);
                    *members += 1;
                    c
                }
                None => {
                    clusters.push((p, p, 1));
                    clusters.len() - 1
                }
            };
            self.attractor[i] = c as i32 + 1;
        }
        // Largest basin first; ties keep the order of first appearance (a stable sort).
        let mut order: Vec<usize> = (0..clusters.len()).collect();
        order.sort_by_key(|&c| std::cmp::Reverse(clusters[c].2));
        let mut id_of = vec![0i32; clusters.len()];
        for (k, &c) in order.iter().enumerate() {
            id_of[c] = k as i32 + 1;
        }
        for v in &mut self.attractor {
            if *v > 0 {
                *v = id_of[*v as usize - 1];
            }
        }
        self.attractors = order
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                let (_, sum, members) = clusters[c];
                let n = members as f64;
                Attractor { id: k as u32 + 1, position: sum.map(|s| s / n), pixels: members }
            })
            .collect();
    }

    /// Drops the clusters that are not attractors: agents can also come to rest on the
    /// stable manifold of a saddle (a start exactly on a symmetry axis stays on it). Each
    /// cluster is probed from points `PROBE_ETAS` step sizes around it; an attractor takes
    /// most of them back. Pixels of dropped clusters stay `stalled`, with attractor -1.
    fn keep_stable_attractors(&mut self, scene: &Scene, backend: &dyn Backend) -> Result<()> {
        if self.attractors.is_empty() {
            return Ok(());
        }
        let rho = PROBE_ETAS * self.flow.eta;
        let dirs = probe_directions(self.dim, self.grid.axes);
        let mut agents = Vec::new();
        let mut owner = Vec::new();
        for (k, a) in self.attractors.iter().enumerate() {
            for d in &dirs {
                let start: [f64; 3] = std::array::from_fn(|i| a.position[i] + rho * d[i]);
                let free = match self.dim {
                    2 => navfield_math::flow::in_free_space(&[start[0], start[1]], scene),
                    _ => navfield_math::flow::in_free_space(&start, scene),
                };
                if free {
                    agents.push(Agent { scene: 0, job: 0, start });
                    owner.push(k);
                }
            }
        }
        let job = Job { field: self.field, flow: self.flow };
        let results = backend.run(&one_job_batch(scene, job, self.stops.as_ref(), agents)?)?;
        let radius = CLUSTER_RADIUS_ETAS * self.flow.eta;
        let mut tried = vec![0usize; self.attractors.len()];
        let mut back = vec![0usize; self.attractors.len()];
        for (r, &k) in results.iter().zip(&owner) {
            tried[k] += 1;
            let p = &self.attractors[k].position;
            let d2: f64 = (0..3).map(|i| (r.position[i] - p[i]).powi(2)).sum();
            if r.outcome == Outcome::Stalled && d2 < radius * radius {
                back[k] += 1;
            }
        }
        let old = std::mem::take(&mut self.attractors);
        let mut renumber = vec![-1i32; old.len() + 1];
        for (k, mut a) in old.into_iter().enumerate() {
            if tried[k] > 0 && 2 * back[k] > tried[k] {
                a.id = self.attractors.len() as u32 + 1;
                renumber[k + 1] = a.id as i32;
                self.attractors.push(a);
            }
        }
        for v in &mut self.attractor {
            if *v > 0 {
                *v = renumber[*v as usize];
            }
        }
        Ok(())
    }

    /// Pixels whose centre is in free space (every outcome but `invalid-start`).
    pub fn free_pixels(&self) -> usize {
        self.labels.iter().filter(|&&l| u32::from(l) != OUTCOME_INVALID_START).count()
    }

    /// Each outcome's share of the free-space pixels (so `invalid-start` is always 0).
    pub fn fractions(&self) -> Vec<(Outcome, f64)> {
        let free = self.free_pixels().max(1) as f64;
        Outcome::ALL
            .iter()
            .map(|&o| {
                let n = if o == Outcome::InvalidStart {
                    0
                } else {
                    self.labels.iter().filter(|&&l| u32::from(l) == o.code()).count()
                };
                (o, n as f64 / free)
            })
            .collect()
    }

    /// The fraction of free-space pixels in an attractor's basin.
    pub fn attractor_fraction(&self, a: &Attractor) -> f64 {
        a.pixels as f64 / self.free_pixels().max(1) as f64
    }

    /// The steps taken over all pixels: the map's work (the attractors' probes not
    /// counted). A refined map counts only the pixels it ran, so against the exact map's
    /// figure it measures the saving.
    pub fn agent_steps(&self) -> u64 {
        self.steps.iter().map(|&s| u64::from(s)).sum()
    }
}
