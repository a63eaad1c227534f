//! Grids of points over a world (pixel centres of a picture, starts of a basin map) and
//! basin-of-attraction maps: where the flow from every pixel ends.

use crate::consts::{MIN_PIXEL_SPACING_ULPS, OUTCOME_INVALID_START};
use crate::engine::{Agent, Backend, Batch, Job};
use crate::error::{Error, Result};
use crate::field::{Field, Scene};
use crate::flow::{AgentResult, FlowParams, Outcome};
use crate::output::OutputSet;
use crate::provenance::{Provenance, field_record, flow_record};
use crate::stops::StopPoints;
use crate::world::World;

/// `width x height` pixel centres on the plane through `origin` spanned by coordinate axes
/// `axes.0` (columns, left to right) and `axes.1` (rows, top to bottom: row 0 is the largest
/// value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub origin: [f64; 3],
    pub axes: (usize, usize),
    pub u_range: (f64, f64),
    pub v_range: (f64, f64),
    pub width: u32,
    pub height: u32,
}

impl Grid {
    /// A grid over the box `[xmin, xmax] x [ymin, ymax]` of the x-y plane.
    pub fn planar(xmin: f64, xmax: f64, ymin: f64, ymax: f64, width: u32, height: u32) -> Result<Grid> {
        let g = Grid {
            origin: [0.0; 3],
            axes: (0, 1),
            u_range: (xmin, xmax),
            v_range: (ymin, ymax),
            width,
            height,
        };
        g.check()?;
        Ok(g)
    }

    pub fn check(&self) -> Result<()> {
        let (u0, u1) = self.u_range;
        let (v0, v1) = self.v_range;
        if !(u0.is_finite() && u1.is_finite() && v0.is_finite() && v1.is_finite() && u0 < u1 && v0 < v1) {
            return Err(Error::Input(format!("the box {u0:?},{u1:?},{v0:?},{v1:?} is empty or not finite")));
        }
        if self.width == 0 || self.height == 0 {
            return Err(Error::Input("the resolution must be at least 1x1".into()));
        }
        for (lo, hi, pixels) in [(u0, u1, self.width), (v0, v1, self.height)] {
            let span = hi - lo;
            if !span.is_finite() {
                return Err(Error::Input(format!("the box {u0:?},{u1:?},{v0:?},{v1:?} is too wide for f64")));
            }
            let magnitude = lo.abs().max(hi.abs());
            let ulp = magnitude.next_up() - magnitude;
            let spacing = span / f64::from(pixels);
            if spacing < MIN_PIXEL_SPACING_ULPS * ulp {
                return Err(Error::Input(format!(
                    "the box {u0:?},{u1:?},{v0:?},{v1:?} is too narrow for {}x{} pixels: a pixel spacing of \
                     {spacing:.3e} is below {MIN_PIXEL_SPACING_ULPS} ulps ({ulp:.3e} each) of its coordinates",
                    self.width, self.height
                )));
            }
        }
        if self.axes.0 == self.axes.1 || self.axes.0 > 2 || self.axes.1 > 2 {
            return Err(Error::Input("a grid needs two different axes".into()));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The centre of pixel `i` (row-major from the top-left).
    pub fn pixel_centre(&self, i: usize) -> [f64; 3] {
        let (col, row) = ((i % self.width as usize) as f64, (i / self.width as usize) as f64);
        self.centre_at(col, row)
    }

    /// The centre of pixel `(col, row)`, by the same rule for a column or row just outside
    /// the grid (-1, or `width` and `height`).
    pub fn centre_at(&self, col: f64, row: f64) -> [f64; 3] {
        let mut x = self.origin;
        let (u0, u1) = self.u_range;
        let (v0, v1) = self.v_range;
        x[self.axes.0] = u0 + (col + 0.5) * (u1 - u0) / self.width as f64;
        x[self.axes.1] = v1 - (row + 0.5) * (v1 - v0) / self.height as f64;
        x
    }

    /// Every pixel centre, row-major.
    pub fn points(&self) -> Vec<[f64; 3]> {
        (0..self.len()).map(|i| self.pixel_centre(i)).collect()
    }
}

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
    pub pixels: usize,
}

/// Where the flow from every pixel centre ends.
#[derive(Clone, Debug)]
pub struct BasinMap {
    pub grid: Grid,
    pub dim: usize,
    pub field: Field,
    pub flow: FlowParams,
    /// Outcome codes, row-major from the top-left.
    pub labels: Vec<u8>,
    /// Attractor id per pixel: 0 for the target, 1.. for spurious ones, -1 for none.
    pub attractor: Vec<i32>,
    pub steps: Vec<u32>,
    /// Obstacle entered, per pixel (`u32::MAX` for none).
    pub obstacle: Vec<u32>,
    /// Final positions, `dim` numbers per pixel.
    pub finals: Vec<f32>,
    pub attractors: Vec<Attractor>,
    pub backend: String,
    /// `Backend::identity`: what decides the results.
    pub backend_identity: String,
    pub wall_seconds: f64,
    /// How the map was refined (`BasinMap::refine`); `None` when every pixel was computed.
    pub refinement: Option<crate::refine::Refinement>,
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
pub(crate) fn initial_attractor(label: u8) -> i32 {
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
    pub(crate) fn empty(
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
    pub(crate) fn find_attractors(&mut self, scene: &Scene, backend: &dyn Backend) -> Result<()> {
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
            if u32::from(self.labels[i]) != crate::consts::OUTCOME_STALLED {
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
                    2 => crate::flow::in_free_space(&[start[0], start[1]], scene),
                    _ => crate::flow::in_free_space(&start, scene),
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

    pub fn agent_steps(&self) -> u64 {
        self.steps.iter().map(|&s| u64::from(s)).sum()
    }
}

impl Grid {
    /// The same grid with its box widened about its centre along one axis so that pixels
    /// are square: a non-square resolution or box never stretches the world in a picture.
    pub fn with_square_pixels(self) -> Grid {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let (du, dv) = ((self.u_range.1 - self.u_range.0) / w, (self.v_range.1 - self.v_range.0) / h);
        let widen = |(lo, hi): (f64, f64), half: f64| {
            let mid = 0.5 * (lo + hi);
            (mid - half, mid + half)
        };
        let mut g = self;
        if du < dv {
            g.u_range = widen(g.u_range, 0.5 * dv * w);
        } else if dv < du {
            g.v_range = widen(g.v_range, 0.5 * du * h);
        }
        g
    }

    /// The grid as outputs record it: box, resolution, axes, origin (`dim` numbers) and the
    /// pixel-centre rule.
    pub fn record(&self, dim: usize) -> serde_json::Value {
        let axis = |a: usize| ["x", "y", "z"][a];
        serde_json::json!({
            "box": [self.u_range.0, self.u_range.1, self.v_range.0, self.v_range.1],
            "resolution": [self.width, self.height],
            "axes": [axis(self.axes.0), axis(self.axes.1)],
            "origin": &self.origin[..dim],
            "pixel_centers": "pixel (col, row) is the start u = umin + (col + 0.5)(umax - umin)/W, v = vmax - (row + 0.5)(vmax - vmin)/H; row 0 is the top (largest v); the other coordinates are those of origin",
        })
    }
}

/// The files `--npy PREFIX` writes: the five arrays and their manifest.
pub fn npy_files(prefix: &str) -> [std::path::PathBuf; 6] {
    ["labels.npy", "attractor.npy", "steps.npy", "final.npy", "computed.npy", "manifest.json"]
        .map(|what| std::path::PathBuf::from(format!("{prefix}.{what}")))
}

impl BasinMap {
    /// Stages `PREFIX.labels.npy` (u8, H x W), `PREFIX.attractor.npy` (i32),
    /// `PREFIX.steps.npy` (u32), `PREFIX.final.npy` (f32, H x W x n), `PREFIX.computed.npy`
    /// (u8: 1 where the pixel's own flow was run, 0 where a refined map inherited its label;
    /// see `refine`), row 0 at the top, and `PREFIX.manifest.json`: the summary (with
    /// `record`, what made the map) and each array's file, dtype, shape and SHA-256. All must
    /// have been declared.
    pub fn stage_npy(&self, outputs: &mut OutputSet, prefix: &str, record: Provenance) -> Result<()> {
        let (h, w) = (u64::from(self.grid.height), u64::from(self.grid.width));
        let files = npy_files(prefix);
        let hw = [h, w];
        let hwn = [h, w, self.dim as u64];
        let hashes = [
            outputs.write_npy(&files[0], &self.labels, &hw)?,
            outputs.write_npy(&files[1], &self.attractor, &hw)?,
            outputs.write_npy(&files[2], &self.steps, &hw)?,
            outputs.write_npy(&files[3], &self.finals, &hwn)?,
            outputs.write_npy_from(&files[4], self.computed_flags(), &hw)?,
        ];
        let dtypes = ["uint8", "int32", "uint32", "float32", "uint8"];
        let arrays: serde_json::Map<String, serde_json::Value> = [
            "labels",
            "attractor",
            "steps",
            "final",
            "computed",
        ]
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let shape: &[u64] = if i == 3 { &hwn } else { &hw };
            let file = files[i].file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            (
                (*name).to_string(),
                serde_json::json!({ "file": file, "dtype": dtypes[i], "shape": shape, "sha256": hashes[i] }),
            )
        })
        .collect();
        let manifest = self.summary(record.with("output", "basin arrays").with("arrays", arrays));
        outputs.write_json(&files[5], &manifest)
    }

    /// The JSON summary: `record` (version, command, world: see `provenance`), the field and
    /// flow parameters, the backend, the grid, timing, fractions and attractors, how the
    /// map was refined (`null` when every pixel was computed) and the known equilibria its
    /// agents stopped at (`null` for none).
    pub fn summary(&self, record: Provenance) -> serde_json::Value {
        let g = &self.grid;
        let fractions: serde_json::Map<String, serde_json::Value> =
            self.fractions().into_iter().map(|(o, f)| (o.name().to_string(), f.into())).collect();
        let attractors: Vec<serde_json::Value> = self
            .attractors
            .iter()
            .map(|a| {
                serde_json::json!({
                    "id": a.id,
                    "position": &a.position[..self.dim],
                    "fraction": self.attractor_fraction(a),
                    "pixels": a.pixels,
                })
            })
            .collect();
        record
            .extend(field_record(&self.field))
            .extend(flow_record(&self.flow))
            .extend(serde_json::json!({
                "backend": self.backend,
                "backend_identity": self.backend_identity,
                "grid": g.record(self.dim),
                "wall_seconds": self.wall_seconds,
                "agent_steps": self.agent_steps(),
                "pixels": self.labels.len(),
                "free_pixels": self.free_pixels(),
                "fractions": fractions,
                "attractors": attractors,
                "refinement": self.refinement.as_ref().map(|r| r.record()),
                "stop_at_equilibria": self.stops.as_ref().map(|s| s.record(self.dim, self.flow.tol)),
            }))
            .value()
    }
}
