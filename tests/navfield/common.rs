//! Helpers shared by the tests: seeded draws and an independent transcription of the
//! paper's equations in their direct product form.

use nalgebra::DVector;
use navfield::sweep::paper_world;
use navfield::{Field, FieldKind, World};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

pub struct Draws(ChaCha8Rng);

impl Draws {
    pub fn new(seed: u64) -> Self {
        Draws(ChaCha8Rng::seed_from_u64(seed))
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A uniform point of the free space, at least `margin` (in beta units) away from every
/// barrier.
pub fn free_point(world: &World, rng: &mut Draws, margin: f64) -> DVector<f64> {
    loop {
        let x = DVector::from_fn(world.dim, |d, _| {
            rng.uniform(world.center0[d] - world.radius0, world.center0[d] + world.radius0)
        });
        if world.beta0(&x) > margin && world.obstacles.iter().all(|o| o.beta(&x) > margin) {
            return x;
        }
    }
}

pub fn to3(x: &DVector<f64>) -> [f64; 3] {
    let mut p = [0.0; 3];
    p[..x.len()].copy_from_slice(x.as_slice());
    p
}

/// The paper's fields exactly as written, with products formed directly:
/// navigation `-B grad f0 + (f0/k) grad B`, corrected `-beta (x - x*) + (f0/k) sum barbeta_i (x - c_i)`
/// (and the outer-barrier variants of docs/guide/src/math.md).
pub fn direct_field(world: &World, field: &Field, x: &DVector<f64>) -> DVector<f64> {
    let d = x - &world.target;
    let f0 = d.dot(&(&world.q * &d));
    let betas: Vec<f64> = world.obstacles.iter().map(|o| o.beta(x)).collect();
    let beta: f64 = betas.iter().product();
    let barbeta =
        |i: usize| -> f64 { betas.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, b)| b).product() };
    let beta0 = world.beta0(x);
    let k = field.k;
    match (field.kind, field.outer_barrier) {
        (FieldKind::Navigation, outer) => {
            let grad_f0 = &world.q * &d * 2.0;
            let mut grad_beta = DVector::zeros(world.dim);
            for (i, o) in world.obstacles.iter().enumerate() {
                grad_beta += &o.a * (x - &o.center) * barbeta(i);
            }
            let (b, grad_b) = if outer {
                let grad_beta0 = (x - &world.center0) * -2.0;
                (beta * beta0, &grad_beta * beta0 + grad_beta0 * beta)
            } else {
                (beta, grad_beta)
            };
            -grad_f0 * b + grad_b * (f0 / k)
        }
        (FieldKind::Corrected, false) => {
            let mut rep = DVector::zeros(world.dim);
            for (i, o) in world.obstacles.iter().enumerate() {
                rep += (x - &o.center) * barbeta(i);
            }
            -&d * beta + rep * (f0 / k)
        }
        (FieldKind::Corrected, true) => {
            let mut rep = DVector::zeros(world.dim);
            for (i, o) in world.obstacles.iter().enumerate() {
                rep += (x - &o.center) * barbeta(i);
            }
            -&d * (beta * beta0) + (rep * beta0 - (x - &world.center0) * beta) * (f0 / k)
        }
    }
}

/// Every field variant: both fields, outer barrier on and off.
pub fn all_fields(k: f64) -> Vec<Field> {
    let mut v = Vec::new();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        for outer in [false, true] {
            v.push(Field::new(kind, Some(outer), k));
        }
    }
    v
}

/// A few random 2-D paper worlds and the shipped 3-D world.
pub fn test_worlds() -> Vec<World> {
    let mut worlds: Vec<World> =
        (0..4).map(|t| paper_world(11, 2 + t, t).expect("paper world").world).collect();
    worlds.push(
        navfield::input::load_world(std::path::Path::new("worlds/ellipsoids3d.toml")).expect("3-D world"),
    );
    worlds
}

/// The navfield binary: `NAVFIELD_BIN` where it is set (`scripts/gpu-check.sh` runs the tests on
/// a machine where the path cargo baked in does not exist), else the one cargo built.
pub fn navfield_bin() -> std::path::PathBuf {
    std::env::var_os("NAVFIELD_BIN").map_or_else(|| env!("CARGO_BIN_EXE_navfield").into(), Into::into)
}
