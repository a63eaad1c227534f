//! The random worlds of the paper's section "Obstacles in R^2", drawn from a seeded ChaCha8
//! stream. A world depends only on `(seed, m, trial)`: the key is the seed, the stream is
//! `m << 32 | trial`, and uniform numbers are `(next_u64 >> 11) * 2^-53`, so the same triple
//! gives the same world on every machine and with any number of threads.

pub mod fit;

use std::f64::consts::PI;

use nalgebra::DVector;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use crate::{Error, Result};
use fit::Ellipse;
use navfield_math::geometry::{Ellipsoid, disjoint};
use navfield_math::world::{
    Obstacle, ObstacleSpec, PotentialSpec, RunSpec, WorkspaceSpec, World, WorldSpec, obstacle_from_spec,
};

/// The paper's workspace radius `r_0`.
pub const R0: f64 = 20.0;

/// Obstacle centres are uniform in `[-CENTRE_HALF, CENTRE_HALF]^2`.
const CENTRE_HALF: f64 = R0 / 2.0;
/// The largest semi-axis `r` is uniform in `[R_MIN, R_MAX)`.
const R_MIN: f64 = R0 / 10.0;
const R_MAX: f64 = R0 / 5.0;
/// `mu` is uniform in `[1, MU_MAX)`; the other semi-axis is `r / sqrt(mu)`.
const MU_MAX: f64 = R0 / 2.0;

/// Draws per obstacle (or target, or start) before giving up: at the paper's densities a
/// draw is accepted within a few tries, so hitting this means `m` is far too large. The
/// generator has always had this rule, and keeping it keeps every world it ever drew.
const ITEM_DRAWS: u32 = 100_000;

/// Draws per world, for its obstacles, target and start together. Near the densest m that
/// random placement reaches, obstacle after obstacle takes tens of thousands of draws, and
/// `ITEM_DRAWS` alone would allow m times `ITEM_DRAWS`; this budget bounds the time any
/// world takes to come or be refused (under a second, with the fast overlap tests of `fit`). It is far above what worlds that come need: of
/// 400 worlds drawn at each m, the most draws any took were 1 831 at m = 20 and 382 603 at
/// m = 36, where most trials are already refused.
const WORLD_DRAWS: u32 = 2_000_000;

/// The largest m the generator could ever place: each obstacle covers more than the area
/// `pi R_MIN (R_MIN / sqrt(MU_MAX))` of the smallest it draws, and all of them lie within
/// `R_MAX` of the square of centres, a region of area `(2 CENTRE_HALF)^2 + 8 CENTRE_HALF
/// R_MAX + pi R_MAX^2`. Disjoint obstacles cannot cover more than that region, so a larger
/// m has no world at all and is refused before any draw. (193 for the paper's constants;
/// random placement jams far below it, which the draw budgets catch.)
pub fn max_obstacles() -> u32 {
    (covered_region() / smallest_obstacle()).floor() as u32
}

fn covered_region() -> f64 {
    (2.0 * CENTRE_HALF).powi(2) + 8.0 * CENTRE_HALF * R_MAX + PI * R_MAX * R_MAX
}

fn smallest_obstacle() -> f64 {
    PI * R_MIN * (R_MIN / MU_MAX.sqrt())
}

/// A random world with its start, as one trial of the study draws it.
#[derive(Clone, Debug)]
pub struct PaperWorld {
    /// The world: `m` obstacles in the disc of radius `R0` about the origin, the target and
    /// `Q`; its `[run]` table holds the start.
    pub world: World,
    /// The trial's start: a point of the free space drawn after the target, the same for
    /// every field, k and eta.
    pub start: [f64; 2],
    /// The second eigenvalue of `Q = diag(1, lambda)`.
    pub lambda: f64,
}

struct Draws {
    rng: ChaCha8Rng,
    /// Draws left of the world's `WORLD_DRAWS`.
    left: u32,
}

impl Draws {
    fn new(seed: u64, m: u32, trial: u32) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        let mut rng = ChaCha8Rng::from_seed(key);
        rng.set_stream((u64::from(m) << 32) | u64::from(trial));
        Draws { rng, left: WORLD_DRAWS }
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        lo + (hi - lo) * u
    }

    /// Takes one draw, the `tries`-th of its item, from both budgets: the refusal when
    /// either is spent.
    fn take(&mut self, tries: u32, what: impl Fn() -> String, m: u32) -> Result<()> {
        let why = if tries >= ITEM_DRAWS {
            format!("in {ITEM_DRAWS} draws")
        } else if self.left == 0 {
            format!("within the {WORLD_DRAWS} draws a world may take")
        } else {
            self.left -= 1;
            return Ok(());
        };
        Err(Error::Input(format!("could not place {} {why}: m = {m} obstacles do not fit", what())))
    }
}

fn free(x: &[f64; 2], obstacles: &[Obstacle]) -> bool {
    let v = DVector::from_column_slice(x);
    obstacles.iter().all(|o| o.beta(&v) > 0.0)
}

/// The world of trial `trial` among worlds with `m` obstacles, for seed `seed`.
///
/// Draw order: each obstacle (centre x, centre y, largest semi-axis r, mu, theta in degrees),
/// redrawn while it overlaps an earlier one; then lambda; then the target, redrawn until
/// free; then the start, redrawn until free. An m above `max_obstacles()` is refused before
/// any draw; otherwise an item that takes more than `ITEM_DRAWS` draws, or a world that
/// takes more than `WORLD_DRAWS`, is refused.
pub fn paper_world(seed: u64, m: u32, trial: u32) -> Result<PaperWorld> {
    let max = max_obstacles();
    if m > max {
        return Err(Error::Input(format!(
            "m = {m} obstacles do not fit: the random generator's obstacles are disjoint, each covers an area over {:.2}, and all lie in a region of area {:.2}, so at most {max} fit",
            smallest_obstacle(),
            covered_region(),
        )));
    }
    let mut rng = Draws::new(seed, m, trial);
    let mut specs: Vec<ObstacleSpec> = Vec::new();
    let mut obstacles: Vec<Obstacle> = Vec::new();
    let mut placed: Vec<(Ellipse, Ellipsoid)> = Vec::new();
    for i in 0..m as usize {
        for tries in 0.. {
            rng.take(tries, || format!("obstacle {i}"), m)?;
            let cx = rng.uniform(-CENTRE_HALF, CENTRE_HALF);
            let cy = rng.uniform(-CENTRE_HALF, CENTRE_HALF);
            let r = rng.uniform(R_MIN, R_MAX);
            let mu = rng.uniform(1.0, MU_MAX);
            let theta_deg = rng.uniform(-90.0, 90.0);
            // A has eigenvalues 1 and mu: semi-axes r and r / sqrt(mu).
            let (a, b) = (r, r / mu.sqrt());
            let shape = Ellipse::new([cx, cy], a, b, theta_deg);
            let Some(unsure) = fit::unsure_pairs(&shape, &placed) else { continue };
            let spec = ObstacleSpec {
                center: vec![cx, cy],
                semi_axes: Some(vec![a, b]),
                rotation_deg: Some(theta_deg),
                ..Default::default()
            };
            let ob = obstacle_from_spec(i, &spec, 2).map_err(|e| Error::Internal(e.to_string()))?;
            let e = ob.ellipsoid();
            if unsure.into_iter().all(|j| disjoint(&placed[j].1, &e)) {
                placed.push((shape, e));
                specs.push(spec);
                obstacles.push(ob);
                break;
            }
        }
    }
    let lambda = loop {
        // Q must be positive definite; an exact 0 has probability 2^-53.
        let l = rng.uniform(0.0, R0);
        if l > 0.0 {
            break l;
        }
    };
    let mut draw_free = |what: &str, half: f64, inside: &dyn Fn(&[f64; 2]) -> bool| -> Result<[f64; 2]> {
        let mut tries = 0;
        loop {
            rng.take(tries, || what.to_string(), m)?;
            tries += 1;
            let p = [rng.uniform(-half, half), rng.uniform(-half, half)];
            if inside(&p) && free(&p, &obstacles) {
                return Ok(p);
            }
        }
    };
    let target = draw_free("the target", CENTRE_HALF, &|_| true)?;
    let start = draw_free("the start", R0, &|p| p[0] * p[0] + p[1] * p[1] < R0 * R0)?;

    let spec = WorldSpec {
        name: Some(format!("paper-random m={m} seed={seed} trial={trial}")),
        workspace: WorkspaceSpec { center: vec![0.0, 0.0], radius: R0 },
        potential: PotentialSpec {
            target: target.to_vec(),
            q: Some(vec![vec![1.0, 0.0], vec![0.0, lambda]]),
        },
        obstacles: specs,
        run: Some(RunSpec { start: Some(start.to_vec()), ..Default::default() }),
    };
    let world =
        World::from_spec(spec).map_err(|e| Error::Internal(format!("generated world is invalid: {e}")))?;
    Ok(PaperWorld { world, start, lambda })
}
