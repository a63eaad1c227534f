//! Basin maps in tiles, for maps that outgrow one machine: tile `I/N` (0-based, like a
//! sweep's shard) runs the flow from one band of rows of the full grid. Its files (the band's
//! arrays with a manifest) and `merge_tiles`, which joins a complete set of bands into the
//! map one machine computes, are `navfield_files::tiles`.
//!
//! A pixel's outcome, steps and end point depend on its centre alone, and a band uses the full
//! grid's pixel centres (never a smaller grid's, whose rounding would differ), so the bands
//! hold exactly the rows of the full map. What depends on the whole map is computed at the
//! merge, as the one-machine run does it: the trapped end points are attributed to the
//! field's equilibria (`BasinMap::attribute`, on the CPU in f64, whichever backend ran the
//! flow). That is why a tile has no attractor array.
//!
//! Refined maps (`BasinMap::refine`) are not tiled: their blocks, margins and audit reach
//! across band edges, so a band refined alone would not be the full map's rows.

use std::ops::Range;

use crate::basin::{BasinMap, run_pixels};
use crate::stops::StopPoints;
use crate::{Error, Result};
use navfield_engine::Backend;
use navfield_engine::Grid;
use navfield_math::field::{Field, Scene, beta_i};
use navfield_math::flow::{FlowParams, Outcome};
use navfield_math::world::World;

/// Tile `index` of `count`, 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Which band, from 0: below `count`.
    pub index: u32,
    /// How many bands the map is split into, at most its height.
    pub count: u32,
}

impl Tile {
    /// Parses `I/N` with `0 <= I < N`.
    pub fn parse(s: &str) -> Result<Tile> {
        let bad =
            || Error::Input(format!("--tile '{s}': expected I/N with 0 <= I < N (0-based, as --shard)"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Tile { index, count })
    }

    /// The tile's rows of a map `height` rows high: `[I H / N, (I + 1) H / N)`, so the bands
    /// differ in height by at most one row.
    pub fn rows(&self, height: u32) -> Range<u32> {
        let at = |i: u32| (u64::from(i) * u64::from(height) / u64::from(self.count)) as u32;
        at(self.index)..at(self.index + 1)
    }

    /// Refuses more tiles than rows: some would be empty.
    pub fn check(&self, grid: &Grid) -> Result<()> {
        if self.count > grid.height {
            return Err(Error::Input(format!(
                "--tile {}/{}: a map {} rows high has at most {} tiles of whole rows",
                self.index, self.count, grid.height, grid.height
            )));
        }
        Ok(())
    }
}

/// One band of rows of a basin map, computed alone.
#[derive(Clone, Debug)]
pub struct BasinTile {
    /// The full map's grid.
    pub grid: Grid,
    /// The world's dimension: how many numbers each pixel has in `finals`.
    pub dim: usize,
    /// The field the agents followed.
    pub field: Field,
    /// The flow parameters every agent ran with.
    pub flow: FlowParams,
    /// Which band of the map this is.
    pub tile: Tile,
    /// The band's rows of the full grid, `tile.rows(grid.height)`.
    pub rows: Range<u32>,
    /// The known equilibria its agents stopped at, as `BasinMap::stops`.
    pub stops: Option<StopPoints>,
    /// The band's pixels, row-major, as in `BasinMap`.
    pub labels: Vec<u8>,
    /// Steps per pixel until its outcome.
    pub steps: Vec<u32>,
    /// The obstacle entered, per pixel (`u32::MAX` for none).
    pub obstacle: Vec<u32>,
    /// Final positions, `dim` numbers per pixel.
    pub finals: Vec<f32>,
    /// `Backend::name` of the backend that ran it, for reports.
    pub backend: String,
    /// `Backend::identity`: what decides the results. A merge takes only tiles of one
    /// identity.
    pub backend_identity: String,
    /// Wall-clock seconds the band took, the search for `stops` included.
    pub wall_seconds: f64,
}

impl BasinTile {
    /// Runs the flow from the pixel centres of `tile`'s rows of `grid`; `progress(done)`
    /// after each block, counting the band's pixels.
    pub fn compute(
        world: &World,
        (field, flow): (Field, FlowParams),
        grid: Grid,
        tile: Tile,
        backend: &dyn Backend,
        progress: &dyn Fn(usize),
    ) -> Result<BasinTile> {
        BasinTile::compute_with(world, (field, flow, None), grid, tile, backend, progress)
    }

    /// `compute`, every agent stopping at `stops` where given, as `BasinMap::compute_with`.
    pub fn compute_with(
        world: &World,
        (field, flow, stops): (Field, FlowParams, Option<StopPoints>),
        grid: Grid,
        tile: Tile,
        backend: &dyn Backend,
        progress: &dyn Fn(usize),
    ) -> Result<BasinTile> {
        let started = std::time::Instant::now();
        // The same checks as the whole map's, against the same grid.
        let dim = BasinMap::empty(world, field, flow, grid, (backend.name(), backend.identity()))?.dim;
        tile.check(&grid)?;
        let rows = tile.rows(grid.height);
        let w = grid.width as usize;
        let pixels = rows.start as usize * w..rows.end as usize * w;
        let scene = Scene::from_world(world);
        let run = run_pixels(&scene, (field, flow, stops.as_ref()), &grid, dim, pixels, backend, progress)?;
        let search = stops.as_ref().map_or(0.0, |s| s.search_seconds);
        Ok(BasinTile {
            grid,
            dim,
            field,
            flow,
            tile,
            rows,
            stops,
            labels: run.labels,
            steps: run.steps,
            obstacle: run.obstacle,
            finals: run.finals,
            backend: backend.name(),
            backend_identity: backend.identity(),
            wall_seconds: started.elapsed().as_secs_f64() + search,
        })
    }
}

/// A band's arrays as a merge reads them from a tile's files, each `rows x W` pixels
/// (`finals`: `dim` numbers a pixel).
pub struct BandArrays<'a> {
    /// Outcome codes.
    pub labels: &'a [u8],
    /// Steps per pixel.
    pub steps: &'a [u32],
    /// The obstacle entered (`u32::MAX` for none).
    pub obstacle: &'a [u32],
    /// End points.
    pub finals: &'a [f32],
}

/// Relative slack for f32 end points and an f32 flow's rounding, per step and at the end:
/// 8 times the f32 epsilon.
const F32_SLACK: f64 = 1.0 / (1u64 << 20) as f64;

/// Relative slack of the free-space test at a pixel centre: a GPU tests its start in f32,
/// relative to the target, so a centre this close to an obstacle's or the workspace's edge
/// (relative to the terms of `beta`) may be called either side of it.
const EDGE_SLACK: f64 = 1.0 / (1u64 << 12) as f64;

/// Where a pixel centre lies, as any backend's start test sees it.
#[derive(PartialEq)]
enum Side {
    Free,
    Outside,
    /// Too close to an edge for an f32 test to be sure.
    Edge,
}

/// The side of the free space's edge `x` lies on, with `EDGE_SLACK`.
fn side(x: &[f64; 3], scene: &Scene) -> Side {
    let dim = scene.dim;
    let dist2 = |c: &[f64; 3]| (0..dim).map(|d| (x[d] - c[d]).powi(2)).sum::<f64>();
    // Each test as (value, size of its terms): beta0 = R0^2 - |x - c0|^2, and beta_i with its
    // quadratic form q = 2 beta_i + r_i^2.
    let d0 = dist2(&scene.center0);
    let mut tests = vec![(scene.radius0_sq - d0, scene.radius0_sq + d0)];
    for ob in &scene.obstacles {
        let b = match dim {
            2 => beta_i(&[x[0], x[1]], ob),
            _ => beta_i(x, ob),
        };
        tests.push((b, (2.0 * b + ob.r2).abs() + ob.r2));
    }
    if tests.iter().any(|&(b, size)| b < -EDGE_SLACK * size) {
        Side::Outside
    } else if tests.iter().all(|&(b, size)| b > EDGE_SLACK * size) {
        Side::Free
    } else {
        Side::Edge
    }
}

/// Refuses arrays that cannot be the rows `rows` of `grid` run with `flow` in `world`: what a
/// tile's manifest states about them (which rows they are, what they hold) is checked
/// against facts the arrays must satisfy, each derived from the world and the grid:
/// * every label is an outcome's code;
/// * a pixel is `invalid-start` exactly where its centre is outside the free space (but for
///   centres on an edge, which an f32 test may call either way), with 0 steps;
/// * an obstacle is named exactly for the pixels that entered one, and is one of the world's;
/// * no pixel took more than `max-steps` steps, and `step-limit` is exactly `max-steps`;
/// * a `converged` pixel ends within `tol` of the target;
/// * no pixel ended farther from its own centre than its steps reach (each moves at most
///   `eta`).
///
/// So a band filed under another band's rows is refused wherever its pixels show where they
/// started (the invalid starts, a short flow). Returns the pixel and the fact, as a phrase.
pub fn check_band(
    world: &World,
    grid: &Grid,
    rows: Range<u32>,
    flow: &FlowParams,
    band: &BandArrays,
) -> std::result::Result<(), String> {
    let dim = world.dim;
    let w = grid.width as usize;
    let pixels = (rows.end - rows.start) as usize * w;
    if [band.labels.len(), band.steps.len(), band.obstacle.len(), band.finals.len() / dim] != [pixels; 4]
        || !band.finals.len().is_multiple_of(dim)
    {
        return Err(format!("its arrays do not hold the {pixels} pixels of rows {rows:?}"));
    }
    let scene = Scene::from_world(world);
    let first = rows.start as usize * w;
    let target = scene.target;
    let at = |i: usize| format!("pixel (row {}, col {})", (first + i) / w, (first + i) % w);
    for (i, &label) in band.labels.iter().enumerate() {
        let Some(outcome) = Outcome::from_code(u32::from(label)) else {
            return Err(format!("{}: label {label} is no outcome's code (0 to 5)", at(i)));
        };
        let (steps, obstacle) = (band.steps[i], band.obstacle[i]);
        let name = outcome.name();
        if (obstacle != u32::MAX) != (outcome == Outcome::Obstacle) {
            return Err(format!("{}: outcome {name} with obstacle {obstacle}", at(i)));
        }
        if obstacle != u32::MAX && obstacle as usize >= world.obstacles.len() {
            return Err(format!("{}: obstacle {obstacle}, of a world with {}", at(i), world.obstacles.len()));
        }
        if steps > flow.max_steps || (outcome == Outcome::StepLimit && steps != flow.max_steps) {
            return Err(format!("{}: {name} after {steps} steps, with max-steps {}", at(i), flow.max_steps));
        }
        let start = grid.pixel_centre(first + i);
        match (side(&start, &scene), outcome == Outcome::InvalidStart) {
            (Side::Free, true) => {
                return Err(format!(
                    "{}: invalid-start, yet its centre is in free space: not a pixel of rows {rows:?}",
                    at(i)
                ));
            }
            (Side::Outside, false) => {
                return Err(format!(
                    "{}: {name}, yet its centre is outside the free space: not a pixel of rows {rows:?}",
                    at(i)
                ));
            }
            _ if outcome == Outcome::InvalidStart && steps != 0 => {
                return Err(format!("{}: invalid-start after {steps} steps", at(i)));
            }
            _ => {}
        }
        let end = &band.finals[i * dim..(i + 1) * dim];
        let scale = (0..dim)
            .map(|d| start[d].abs().max(f64::from(end[d]).abs()).max(target[d].abs()))
            .fold(flow.eta, f64::max);
        let distance =
            |to: &[f64; 3]| (0..dim).map(|d| (f64::from(end[d]) - to[d]).powi(2)).sum::<f64>().sqrt();
        // Both tests fail a NaN end point too.
        let off = distance(&target);
        if outcome == Outcome::Converged
            && (off.is_nan() || off > flow.tol * (1.0 + F32_SLACK) + scale * F32_SLACK)
        {
            return Err(format!(
                "{}: converged, yet its end point lies {:.6e} from the target (tol {})",
                at(i),
                distance(&target),
                flow.tol
            ));
        }
        let moved = distance(&start);
        let reach =
            f64::from(steps) * flow.eta * (1.0 + F32_SLACK) + (f64::from(steps) + 1.0) * scale * F32_SLACK;
        if moved.is_nan() || moved > reach {
            return Err(format!(
                "{}: its end point lies {moved:.6e} from its pixel centre, which its {steps} steps of eta {} cannot reach: not a pixel of rows {rows:?}",
                at(i),
                flow.eta
            ));
        }
    }
    Ok(())
}
