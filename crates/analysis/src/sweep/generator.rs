//! The random worlds of the paper's section "Obstacles in R^2", drawn from a seeded ChaCha8
//! stream. A world depends only on `(seed, m, trial)`: the key is the seed, the stream is
//! `m << 32 | trial`, and uniform numbers are `(next_u64 >> 11) * 2^-53`, so the same triple
//! gives the same world on every machine and with any number of threads.

use nalgebra::DVector;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use crate::{Error, Result};
use navfield_math::world::{
    Obstacle, ObstacleSpec, PotentialSpec, RunSpec, WorkspaceSpec, World, WorldSpec, obstacle_from_spec,
};

/// The paper's workspace radius `r_0`.
pub const R0: f64 = 20.0;

/// Draws per obstacle (or target, or start) before giving up: at the paper's densities a
/// draw is accepted within a few tries, so hitting this means `m` is far too large.
const MAX_DRAWS: u32 = 100_000;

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

struct Draws(ChaCha8Rng);

impl Draws {
    fn new(seed: u64, m: u32, trial: u32) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&seed.to_le_bytes());
        let mut rng = ChaCha8Rng::from_seed(key);
        rng.set_stream((u64::from(m) << 32) | u64::from(trial));
        Draws(rng)
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        lo + (hi - lo) * u
    }
}

fn free(x: &[f64; 2], obstacles: &[Obstacle]) -> bool {
    let v = DVector::from_column_slice(x);
    obstacles.iter().all(|o| o.beta(&v) > 0.0)
}

fn exhausted(what: &str, m: u32) -> Error {
    Error::Input(format!("could not place {what} in {MAX_DRAWS} draws: m = {m} obstacles do not fit"))
}

/// The world of trial `trial` among worlds with `m` obstacles, for seed `seed`.
///
/// Draw order: each obstacle (centre x, centre y, largest semi-axis r, mu, theta in degrees),
/// redrawn while it overlaps an earlier one; then lambda; then the target, redrawn until
/// free; then the start, redrawn until free.
pub fn paper_world(seed: u64, m: u32, trial: u32) -> Result<PaperWorld> {
    let mut rng = Draws::new(seed, m, trial);
    let mut specs: Vec<ObstacleSpec> = Vec::new();
    let mut obstacles: Vec<Obstacle> = Vec::new();
    for i in 0..m as usize {
        let mut placed = false;
        for _ in 0..MAX_DRAWS {
            let cx = rng.uniform(-R0 / 2.0, R0 / 2.0);
            let cy = rng.uniform(-R0 / 2.0, R0 / 2.0);
            let r = rng.uniform(R0 / 10.0, R0 / 5.0);
            let mu = rng.uniform(1.0, R0 / 2.0);
            let theta_deg = rng.uniform(-90.0, 90.0);
            // A has eigenvalues 1 and mu: semi-axes r and r / sqrt(mu).
            let spec = ObstacleSpec {
                center: vec![cx, cy],
                semi_axes: Some(vec![r, r / mu.sqrt()]),
                rotation_deg: Some(theta_deg),
                ..Default::default()
            };
            let ob = obstacle_from_spec(i, &spec, 2).map_err(|e| Error::Internal(e.to_string()))?;
            let e = ob.ellipsoid();
            if obstacles.iter().all(|o| navfield_math::geometry::disjoint(&o.ellipsoid(), &e)) {
                specs.push(spec);
                obstacles.push(ob);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(exhausted(&format!("obstacle {i}"), m));
        }
    }
    let lambda = loop {
        // Q must be positive definite; an exact 0 has probability 2^-53.
        let l = rng.uniform(0.0, R0);
        if l > 0.0 {
            break l;
        }
    };
    let mut draw_free = |what: &str, half: f64, inside: &dyn Fn(&[f64; 2]) -> bool| {
        for _ in 0..MAX_DRAWS {
            let p = [rng.uniform(-half, half), rng.uniform(-half, half)];
            if inside(&p) && free(&p, &obstacles) {
                return Ok(p);
            }
        }
        Err(exhausted(what, m))
    };
    let target = draw_free("the target", R0 / 2.0, &|_| true)?;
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
