//! Every equilibrium of a field in free space, located by Newton's method and classified by
//! the Jacobian's eigenvalues (`navfield equilibria`).
//!
//! In free space `P > 0`, so the zeros of `g = P h` are the zeros of `h`, which stays finite
//! where `P` overflows; Newton's method runs on `h` with its analytic Jacobian (`jacobian`).
//! At a zero, `grad g = P grad h`: the eigenvalues of `grad h` have the signs of those of
//! `grad g`, and decide the type.
//!
//! Seeds come from a grid over the workspace, rings around every obstacle and inside the
//! workspace boundary, the gaps between near obstacles, the target, and any extra points (the
//! stall clusters of a coarse basin map, `attractors::basin_seed_map`). Each seed is driven to a zero of `h` by Levenberg–Marquardt steps,
//! which are Newton steps near a zero and gradient steps on `|h|^2` far from one, so rough seeds
//! converge; a step is taken only when it stays in free space and lowers `|h|`. Both steps
//! are unchanged when `h` and `grad h` share a factor, so each iteration first scales them by
//! one exact power of two (`common_scale`): `grad h^T grad h` would overflow past |grad h| of
//! 1e154 (a Q of 1e200, a k of 1e-160), and a 2 x 2 inverse past 1e154 came out zero, so that
//! every seed "converged" where it stood.
//!
//! The target is always an equilibrium (`h` vanishes there exactly), so every set holds it,
//! whatever the seeds do; a search that finds nothing else cannot pass for complete.
//!
//! Completeness: where the field points into the free space on every boundary (both fields
//! with the outer barrier), Poincaré–Hopf gives `sum (-1)^u = chi`, the Euler characteristic of
//! the free space (`1 - m` in 2-D, `1 + m` in 3-D, `m` obstacles), `u` the number of
//! eigenvalues with positive real part. A different sum means an equilibrium was missed.

use nalgebra::{Complex, DMatrix, DVector, SMatrix, SVector};
use rayon::prelude::*;
use serde_json::{Value, json};

use crate::{Error, Result};
use navfield_engine::simd::{HJacobian, Isa, JacobianLanes};
use navfield_math::field::{Field, Scene, norm, pow2};
use navfield_math::flow::in_free_space;
use navfield_math::geometry::{Ellipsoid, symmetric_eigenvalues};
use navfield_math::jacobian::{field_jacobian, h_jacobian};
use navfield_math::run_range::k_problem;
use navfield_math::world::World;

/// The type of an equilibrium of `x' = g(x)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// Every eigenvalue with negative real part, none complex: nearby trajectories run
    /// straight in.
    StableNode,
    /// Every eigenvalue with negative real part, some complex: nearby trajectories spiral
    /// in.
    StableFocus,
    /// Some eigenvalues with positive and some with negative real part; `u` says how many
    /// unstable directions (in 3-D, 1 or 2).
    Saddle,
    /// Every eigenvalue with positive real part, none complex: a source.
    UnstableNode,
    /// Every eigenvalue with positive real part, some complex: a source that trajectories
    /// spiral out of.
    UnstableFocus,
    /// An eigenvalue with zero real part (to rounding): a bifurcation point, whose index the
    /// eigenvalues do not decide.
    Degenerate,
}

impl Kind {
    /// The type as outputs write it (the `type` of the JSON and of `continue`'s CSV), e.g.
    /// `stable node`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::StableNode => "stable node",
            Kind::StableFocus => "stable focus",
            Kind::Saddle => "saddle",
            Kind::UnstableNode => "unstable node",
            Kind::UnstableFocus => "unstable focus",
            Kind::Degenerate => "degenerate",
        }
    }

    /// Whether it attracts (a stable node or focus): other than the target, a spurious
    /// minimum where agents are trapped.
    pub fn is_stable(self) -> bool {
        matches!(self, Kind::StableNode | Kind::StableFocus)
    }
}

/// One equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Padded to 3-D; accurate to about 1e-9 (the last Newton step was below `STEP_TOL`
    /// times the workspace radius, and Newton's error after it is of the order of its square).
    pub position: [f64; 3],
    /// The target `x*`, the equilibrium every start should reach.
    pub target: bool,
    /// Its type, from the eigenvalues of `grad h`, which have the signs of those of `grad
    /// g`.
    pub kind: Kind,
    /// The number of eigenvalues with positive real part: unstable directions.
    pub unstable: usize,
    /// Eigenvalues of `grad h`, in decreasing order of real part.
    pub eigenvalues_h: Vec<Complex<f64>>,
    /// `ln P` there: the eigenvalues of `grad g` are `P` times those of `grad h`.
    pub log_p: f64,
    /// `|h|` there.
    pub residual: f64,
}

impl Equilibrium {
    /// Eigenvalues of `grad g = P grad h`, where `P` is a finite f64.
    pub fn eigenvalues_g(&self) -> Option<Vec<Complex<f64>>> {
        let p = self.log_p.exp();
        (p.is_finite() && p > 0.0).then(|| self.eigenvalues_h.iter().map(|l| l * p).collect())
    }
}

/// Where the seeds came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SeedCounts {
    /// Points of the grid over the workspace's bounding box that lie in free space.
    pub grid: usize,
    /// Points of the rings around the obstacles and inside the workspace boundary, of the
    /// gaps between near obstacles, and the point next to the target where a small k puts a
    /// saddle, that lie in free space.
    pub rings: usize,
    /// Extra seeds given (`SearchOptions::extra_seeds`), those with finite coordinates.
    pub extra: usize,
}

impl SeedCounts {
    /// Every seed the search ran: the three kinds, and the target, which always seeds.
    pub fn total(&self) -> usize {
        self.grid + self.rings + self.extra + 1
    }
}

/// The Poincaré–Hopf check.
#[derive(Clone, Debug, PartialEq)]
pub struct Completeness {
    /// `sum (-1)^u` over the equilibria found (degenerate ones excluded).
    pub signed_count: i64,
    /// The Euler characteristic of the free space, where the identity applies.
    pub expected: Option<i64>,
    /// Why the identity does not apply, or what weakens it.
    pub note: Option<String>,
}

impl Completeness {
    /// Whether the count equals its expected value; `None` where the identity need not hold.
    pub fn holds(&self) -> Option<bool> {
        self.expected.map(|e| e == self.signed_count)
    }
}

/// Every equilibrium found, with what the search did.
#[derive(Clone, Debug)]
pub struct EquilibriumSet {
    /// The world's dimension: how many coordinates of each position count.
    pub dim: usize,
    /// The field searched, with its k and outer barrier.
    pub field: Field,
    /// The world's number of obstacles `m`, which decides the expected Euler
    /// characteristic.
    pub obstacles: usize,
    /// The target first, then stable spurious equilibria, saddles (by `u`), unstable and
    /// degenerate ones; within a type, by distance to the target.
    pub equilibria: Vec<Equilibrium>,
    /// Where the seeds came from.
    pub seeds: SeedCounts,
    /// Seeds whose Newton iteration converged to a zero in free space.
    pub converged: usize,
    /// The Poincaré–Hopf completeness check over `equilibria`.
    pub check: Completeness,
    /// Wall-clock seconds the search took.
    pub wall_seconds: f64,
}

/// How densely to seed.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchOptions {
    /// Grid points per side over the workspace's bounding box.
    pub grid: usize,
    /// More seeds (padded to 3-D), e.g. stall clusters of a basin map.
    pub extra_seeds: Vec<[f64; 3]>,
}

impl SearchOptions {
    /// The grid `navfield equilibria` uses: 48 per side in 2-D, 16 in 3-D, besides the rings.
    pub fn for_dim(dim: usize) -> SearchOptions {
        SearchOptions { grid: if dim == 2 { 48 } else { 16 }, extra_seeds: Vec::new() }
    }
}

impl SearchOptions {
    /// Refuses a grid of no points, or of more than `MAX_GRID_SEEDS` in `dim` dimensions.
    pub fn check(&self, dim: usize) -> Result<()> {
        let cells = (self.grid as u64).saturating_pow(dim as u32);
        if self.grid == 0 || cells > MAX_GRID_SEEDS {
            return Err(Error::Input(format!(
                "a seed grid (--grid, grid) of {} per side is {cells} points in {dim}-D; at least 1 and at most {MAX_GRID_SEEDS} are allowed",
                self.grid
            )));
        }
        Ok(())
    }
}

/// A Newton step shorter than this times the workspace radius ends the iteration.
pub(crate) const STEP_TOL: f64 = 1e-11;
/// Zeros closer than this times the workspace radius are one equilibrium.
const SAME_TOL: f64 = 1e-7;
/// Levenberg–Marquardt iterations per seed, at most.
const MAX_ITERATIONS: usize = 200;
/// A seed whose `|h|` has not halved in this many iterations is given up: it creeps along
/// a valley of `|h|` towards a minimum that is no zero. Before this rule 1.6% of the seeds
/// of m = 7 paper worlds ran the full `MAX_ITERATIONS` and took a fifth of the iterations;
/// with it the equilibria of 80 such searches and of 1104 near the births and deaths of
/// spurious minima (m = 2..7) came out the same to 1e-8 (BENCHMARKS.md).
const STALL_ITERATIONS: usize = 20;
/// Damping beyond this means no step lowers `|h|`: a local minimum of `|h|` that is no zero.
const MAX_DAMPING: f64 = 1e12;
/// An eigenvalue whose real part is below this times the largest modulus counts as zero.
const ZERO_EIGENVALUE: f64 = 1e-10;
/// Rings around each obstacle, as multiples of its size, crowded near its surface: equilibria
/// sit close to it for large k, and in the narrow gaps between nearly touching obstacles.
const RING_SCALES: [f64; 8] = [1.0002, 1.001, 1.003, 1.01, 1.03, 1.1, 1.3, 1.7];
/// Pairs of obstacles whose contact value (the square of the factor by which both must grow
/// about their centres to touch) is below this get seeds in their gap: a saddle sits there,
/// and a gap narrower than the innermost ring (2e-4 of the size) has no ring seed in it.
const GAP_CONTACT: f64 = 4.0;
/// Seeds along the segment across a gap, as fractions of it.
const GAP_FRACTIONS: [f64; 5] = [0.1, 0.3, 0.5, 0.7, 0.9];
/// Bisection steps for a gap's contact point: enough to reach the rounding of f64.
const GAP_BISECTIONS: usize = 64;
/// Rings inside the workspace boundary, as fractions of its radius.
const BOUNDARY_SCALES: [f64; 2] = [0.9, 0.98];
/// Directions per ring: around a circle in 2-D, on a sphere in 3-D.
const RING_DIRECTIONS_2D: usize = 64;
const RING_DIRECTIONS_3D: usize = 96;
/// The most grid seeds a search takes: Newton's iterations cost about 20 s per million seeds
/// on two cores, so this bounds a search to minutes and its memory to a few hundred MiB.
const MAX_GRID_SEEDS: u64 = 10_000_000;

/// True when `x` has the scene's dimension and lies in free space.
fn is_free(x: &[f64], scene: &Scene) -> bool {
    match (scene.dim, x) {
        (2, &[a, b]) => in_free_space(&[a, b], scene),
        (3, &[a, b, c]) => in_free_space(&[a, b, c], scene),
        _ => false,
    }
}

/// The power of two, exactly, that brings the largest entry of `grad h` into `[1, 2)`
/// (clamped to `2^-1000..2^1000`, which keeps it a normal number), or 1 where no entry is a
/// finite non-zero number. Multiplying `h` and `grad h` by it changes no Newton or
/// Levenberg–Marquardt step and no eigenvalue's sign, and keeps `grad h^T grad h` finite.
pub(crate) fn common_scale<'a>(jacobian: impl IntoIterator<Item = &'a f64>) -> f64 {
    let m = jacobian.into_iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(m.is_finite() && m > 0.0) {
        return 1.0;
    }
    let exponent = ((m.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    pow2((-exponent).clamp(-1000, 1000))
}

/// `|v|` for a 2-D or 3-D vector, without overflow or underflow (`field::norm`).
pub(crate) fn safe_norm(v: &[f64]) -> f64 {
    match *v {
        [a, b] => norm(&[a, b]),
        [a, b, c] => norm(&[a, b, c]),
        _ => f64::NAN,
    }
}

/// The Newton step `-(grad h)^-1 h`, from `h` and `grad h` scaled by `common_scale`, or
/// `None` where `grad h` is singular.
pub(crate) fn newton_step(h: &DVector<f64>, j: &DMatrix<f64>) -> Option<DVector<f64>> {
    let s = common_scale(j.iter());
    Some(-((j * s).try_inverse()? * (h * s)))
}

/// Eigenvalues of `grad h`, computed on it scaled by `common_scale` and scaled back: the
/// eigen-solver squares entries, which overflow past 1e154.
pub(crate) fn eigenvalues(j: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let s = common_scale(j.iter());
    (j * s).complex_eigenvalues().iter().map(|l| l / s).collect()
}

/// `h`, `grad h` and `ln P` at `x`, or `None` where `x` is not a point of the free space.
pub(crate) fn h_and_jacobian(
    x: &[f64],
    scene: &Scene,
    field: &Field,
) -> Option<(DVector<f64>, DMatrix<f64>, f64)> {
    fn pack<const N: usize>(
        fj: navfield_math::jacobian::FactoredJacobian<N>,
    ) -> (DVector<f64>, DMatrix<f64>, f64) {
        (DVector::from_column_slice(&fj.h), DMatrix::from_fn(N, N, |i, k| fj.jh[i][k]), fj.log_p)
    }
    match (scene.dim, x) {
        (2, &[a, b]) => field_jacobian(&[a, b], scene, field).map(pack),
        (3, &[a, b, c]) => field_jacobian(&[a, b, c], scene, field).map(pack),
        _ => None,
    }
}

/// Drives `x0` to a zero of `h` in free space, or `None` when the iteration leaves no way
/// down (`|h|` has a local minimum that is no zero), stops halving `|h|`
/// (`STALL_ITERATIONS`) or runs out of iterations.
pub fn newton(x0: &[f64], scene: &Scene, field: &Field) -> Option<Vec<f64>> {
    if x0.len() != scene.dim {
        return None;
    }
    match *x0 {
        [a, b] => newton_fixed([a, b], scene, field).map(|z| z.to_vec()),
        [a, b, c] => newton_fixed([a, b, c], scene, field).map(|z| z.to_vec()),
        _ => None,
    }
}

/// `h` and `grad h` at `x` as fixed-size vector and matrix, `None` outside the free space.
fn h_and_grad<const N: usize>(
    x: &SVector<f64, N>,
    scene: &Scene,
    field: &Field,
) -> Option<(SVector<f64, N>, SMatrix<f64, N, N>)> {
    let (h, jh) = h_jacobian(&(*x).into(), scene, field)?;
    Some((SVector::from(h), SMatrix::from_fn(|i, k| jh[i][k])))
}

/// `newton` in `N` dimensions, on the stack: a search runs it for thousands of seeds at
/// every k, and heap-allocated matrices took half of its time.
fn newton_fixed<const N: usize>(x0: [f64; N], scene: &Scene, field: &Field) -> Option<[f64; N]> {
    let tol = STEP_TOL * scene.radius0_sq.sqrt().max(1.0);
    let mut x = SVector::<f64, N>::from(x0);
    let (mut h, mut j) = h_and_grad(&x, scene, field)?;
    let mut damping = 1e-3;
    let size = |v: &SVector<f64, N>| norm(&v.data.0[0]);
    let mut stall = Stall::new();
    for _ in 0..MAX_ITERATIONS {
        let s = common_scale(j.iter());
        let (hs, js) = (h * s, j * s);
        if let Some(inv) = js.try_inverse() {
            let step = -(inv * hs);
            if size(&step) < tol {
                let x1 = x + step;
                return in_free_space(&x1.into(), scene).then(|| x1.into());
            }
        }
        let jtj = js.transpose() * js;
        let grad = js.transpose() * hs;
        let floor = 1e-12 * jtj.diagonal().max();
        let r = size(&h);
        if stall.stalls(r) {
            return None;
        }
        loop {
            let mut a = jtj;
            for i in 0..N {
                a[(i, i)] += damping * jtj[(i, i)].max(floor);
            }
            if let Some(c) = a.cholesky() {
                let x1 = x - c.solve(&grad);
                // Outside the free space there is no h: the step is too long.
                if let Some((h1, j1)) = h_and_grad(&x1, scene, field)
                    && size(&h1) < r
                {
                    (x, h, j) = (x1, h1, j1);
                    damping = (damping * 0.1).max(1e-12);
                    break;
                }
            }
            damping *= 10.0;
            if damping > MAX_DAMPING {
                return None;
            }
        }
    }
    None
}

/// `STALL_ITERATIONS`' rule: `|h|` at the last halving, and the iterations since.
#[derive(Clone, Copy, Debug)]
struct Stall {
    best: f64,
    since: usize,
}

impl Stall {
    fn new() -> Stall {
        Stall { best: f64::INFINITY, since: 0 }
    }

    /// Takes an iteration's `|h|`; true when the seed is to be given up.
    fn stalls(&mut self, r: f64) -> bool {
        if r <= 0.5 * self.best {
            (self.best, self.since) = (r, 0);
        } else {
            self.since += 1;
        }
        self.since == STALL_ITERATIONS
    }
}

/// `newton_fixed` as a state machine, so that many seeds can advance together: each waits
/// for `h` and `grad h` at its `trial` point, which a batched evaluation (the SIMD kernel, a
/// backend's `h_jacobian`) gives for all of them at once. The same steps, damping rules,
/// acceptance and tolerance as `newton_fixed`, in the same order of operations: with `h`
/// and `grad h` equal to `h_jacobian`'s bit for bit, the zeros are too.
#[derive(Clone, Debug)]
struct Lm<const N: usize> {
    /// The point whose `h` and `grad h` the seed waits for: the seed itself, then each trial
    /// step.
    trial: SVector<f64, N>,
    /// Whether the seed's own evaluation came back.
    started: bool,
    x: SVector<f64, N>,
    h: SVector<f64, N>,
    j: SMatrix<f64, N, N>,
    jtj: SMatrix<f64, N, N>,
    grad: SVector<f64, N>,
    floor: f64,
    r: f64,
    damping: f64,
    iterations: usize,
    stall: Stall,
}

/// A seed's end: `Some(zero)` or `None`, as `newton_fixed` returns.
type LmEnd<const N: usize> = Option<[f64; N]>;

impl<const N: usize> Lm<N> {
    fn new(x0: [f64; N]) -> Self {
        let z = SVector::zeros();
        Lm {
            trial: SVector::from(x0),
            started: false,
            x: z,
            h: z,
            j: SMatrix::zeros(),
            jtj: SMatrix::zeros(),
            grad: z,
            floor: 0.0,
            r: 0.0,
            damping: 1e-3,
            iterations: 0,
            stall: Stall::new(),
        }
    }

    /// The trial point, padded to 3-D.
    fn point(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        p[..N].copy_from_slice(self.trial.as_slice());
        p
    }

    /// Takes `h` and `grad h` at the trial point (`None` outside the free space); `Some(end)`
    /// when the seed is done, `None` when it waits on a new trial point.
    fn advance(
        &mut self,
        at_trial: Option<(SVector<f64, N>, SMatrix<f64, N, N>)>,
        scene: &Scene,
        tol: f64,
    ) -> Option<LmEnd<N>> {
        if !self.started {
            self.started = true;
            let Some((h, j)) = at_trial else { return Some(None) };
            (self.x, self.h, self.j) = (self.trial, h, j);
            return self.iterate(scene, tol);
        }
        if let Some((h1, j1)) = at_trial
            && lm_size(&h1) < self.r
        {
            (self.x, self.h, self.j) = (self.trial, h1, j1);
            self.damping = (self.damping * 0.1).max(1e-12);
            return self.iterate(scene, tol);
        }
        self.damping *= 10.0;
        if self.damping > MAX_DAMPING {
            return Some(None);
        }
        self.propose()
    }

    /// The start of one of `newton_fixed`'s iterations: the Newton step's test, then the
    /// damped system.
    fn iterate(&mut self, scene: &Scene, tol: f64) -> Option<LmEnd<N>> {
        if self.iterations == MAX_ITERATIONS {
            return Some(None);
        }
        self.iterations += 1;
        let s = common_scale(self.j.iter());
        let (hs, js) = (self.h * s, self.j * s);
        if let Some(inv) = js.try_inverse() {
            let step = -(inv * hs);
            if lm_size(&step) < tol {
                let x1 = self.x + step;
                return Some(in_free_space(&x1.into(), scene).then(|| x1.into()));
            }
        }
        self.jtj = js.transpose() * js;
        self.grad = js.transpose() * hs;
        self.floor = 1e-12 * self.jtj.diagonal().max();
        self.r = lm_size(&self.h);
        if self.stall.stalls(self.r) {
            return Some(None);
        }
        self.propose()
    }

    /// The next trial point at the current damping (raised where the system has no Cholesky
    /// factor), or the end where damping runs out.
    fn propose(&mut self) -> Option<LmEnd<N>> {
        loop {
            let mut a = self.jtj;
            for i in 0..N {
                a[(i, i)] += self.damping * self.jtj[(i, i)].max(self.floor);
            }
            if let Some(c) = a.cholesky() {
                self.trial = self.x - c.solve(&self.grad);
                return None;
            }
            self.damping *= 10.0;
            if self.damping > MAX_DAMPING {
                return Some(None);
            }
        }
    }
}

/// `|v|`, as `newton_fixed` takes it.
fn lm_size<const N: usize>(v: &SVector<f64, N>) -> f64 {
    norm(&v.data.0[0])
}

/// `h` and `grad h` at points padded to 3-D, a batch at a time: `out` gets one entry per point.
type Evaluate<'a> = dyn FnMut(&[[f64; 3]], &mut Vec<HJacobian>) -> Result<()> + 'a;

/// Seeds a round of `lm_batch` keeps in flight: a few vectors of the SIMD kernel's lanes.
const LM_ACTIVE: usize = 4 * navfield_engine::simd::LANES;

/// `newton_fixed` for every seed, `active` of them in flight at a time: each round evaluates
/// the trial points of the seeds in flight in one call of `eval`, and a seed that ends
/// makes room for the next. One end per seed, in the seeds' order; the same ends as
/// `newton_fixed`'s where `eval` gives `h_jacobian`'s numbers.
fn lm_batch<const N: usize>(
    seeds: &[[f64; N]],
    scene: &Scene,
    tol: f64,
    active: usize,
    eval: &mut Evaluate<'_>,
) -> Result<Vec<LmEnd<N>>> {
    let mut ends: Vec<Option<LmEnd<N>>> = vec![None; seeds.len()];
    let mut flight: Vec<(usize, Lm<N>)> = Vec::with_capacity(active);
    let mut next = 0;
    let mut points = Vec::with_capacity(active);
    let mut values = Vec::with_capacity(active);
    loop {
        while flight.len() < active.max(1) && next < seeds.len() {
            flight.push((next, Lm::new(seeds[next])));
            next += 1;
        }
        if flight.is_empty() {
            break;
        }
        points.clear();
        points.extend(flight.iter().map(|(_, s)| s.point()));
        eval(&points, &mut values)?;
        if values.len() != points.len() {
            return Err(Error::Internal(format!("{} values of h for {} points", values.len(), points.len())));
        }
        let mut n = 0;
        flight.retain_mut(|(i, lm)| {
            let at =
                values[n].map(|(h, j)| (SVector::from_fn(|a, _| h[a]), SMatrix::from_fn(|a, b| j[a][b])));
            n += 1;
            match lm.advance(at, scene, tol) {
                Some(end) => {
                    ends[*i] = Some(end);
                    false
                }
                None => true,
            }
        });
    }
    Ok(ends.into_iter().map(|e| e.expect("every seed ends")).collect())
}

/// `newton` for every seed (each of the scene's dimension, else `None`), batched on the SIMD
/// kernel in f64 lanes: `newton`'s ends bit for bit, in the seeds' order.
pub fn newton_batch(seeds: &[Vec<f64>], scene: &Scene, field: &Field) -> Result<Vec<Option<Vec<f64>>>> {
    let lanes = JacobianLanes::new(scene, field, Isa::best())?;
    let fits: Vec<Vec<f64>> = seeds.iter().filter(|x| x.len() == scene.dim).cloned().collect();
    fn boxed<const N: usize>(ends: Vec<LmEnd<N>>) -> Vec<Option<Vec<f64>>> {
        ends.into_iter().map(|e| e.map(|z| z.to_vec())).collect()
    }
    let ends = match scene.dim {
        2 => boxed(lm_lanes::<2>(&fits, scene, &lanes)?),
        _ => boxed(lm_lanes::<3>(&fits, scene, &lanes)?),
    };
    let mut ends = ends.into_iter();
    Ok(seeds.iter().map(|x| if x.len() == scene.dim { ends.next().flatten() } else { None }).collect())
}

/// The fewest obstacles for which `find_equilibria` batches its seeds on the SIMD kernel
/// (measured on one core, medians of 5: 2-D m = 2 and 3 took 12 ms one seed at a time and
/// 15-16 ms batched, 3-D m = 3 38 and 45 ms; m = 4 to 7 took 1.3 to 2.3 times less batched).
const LANES_FROM_OBSTACLES: usize = 4;

/// Seeds per task of the CPU's batched search: rayon balances seeds that run to the
/// iteration limit against seeds that converge at once.
const LM_PART: usize = 128;

/// The ends of `newton` for `seeds` (all of the scene's dimension `N`), batched on the SIMD
/// kernel in f64 lanes, parts of the seeds in parallel: `newton`'s ends bit for bit.
fn lm_lanes<const N: usize>(
    seeds: &[Vec<f64>],
    scene: &Scene,
    lanes: &JacobianLanes,
) -> Result<Vec<LmEnd<N>>> {
    let tol = STEP_TOL * scene.radius0_sq.sqrt().max(1.0);
    let fixed: Vec<[f64; N]> = seeds.iter().map(|x| std::array::from_fn(|d| x[d])).collect();
    let parts: Vec<Vec<LmEnd<N>>> = fixed
        .par_chunks(LM_PART)
        .map(|part| {
            lm_batch(part, scene, tol, LM_ACTIVE, &mut |p, out| {
                lanes.h_jacobian(p, out);
                Ok(())
            })
        })
        .collect::<Result<_>>()?;
    Ok(parts.concat())
}

/// Type and number of unstable directions from the eigenvalues of the Jacobian.
pub fn classify(eigenvalues: &[Complex<f64>]) -> (Kind, usize) {
    let scale = eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let zero = ZERO_EIGENVALUE * scale;
    let unstable = eigenvalues.iter().filter(|l| l.re > zero).count();
    if scale == 0.0 || eigenvalues.iter().any(|l| l.re.abs() <= zero) {
        return (Kind::Degenerate, unstable);
    }
    let rotating = eigenvalues.iter().any(|l| l.im.abs() > zero);
    let kind = match (unstable, rotating) {
        (0, false) => Kind::StableNode,
        (0, true) => Kind::StableFocus,
        (u, false) if u == eigenvalues.len() => Kind::UnstableNode,
        (u, true) if u == eigenvalues.len() => Kind::UnstableFocus,
        _ => Kind::Saddle,
    };
    (kind, unstable)
}

/// The Euler characteristic of a ball with `m` disjoint ellipsoidal holes in `dim` dimensions.
pub fn euler_characteristic(dim: usize, m: usize) -> i64 {
    if dim == 2 { 1 - m as i64 } else { 1 + m as i64 }
}

/// Points of the unit circle (2-D) or a Fibonacci sphere (3-D).
fn directions(dim: usize) -> Vec<[f64; 3]> {
    if dim == 2 {
        return (0..RING_DIRECTIONS_2D)
            .map(|j| {
                let a = std::f64::consts::TAU * (j as f64 + 0.25) / RING_DIRECTIONS_2D as f64;
                [a.cos(), a.sin(), 0.0]
            })
            .collect();
    }
    let n = RING_DIRECTIONS_3D as f64;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..RING_DIRECTIONS_3D)
        .map(|j| {
            let z = 1.0 - (2.0 * j as f64 + 1.0) / n;
            let rho = (1.0 - z * z).sqrt();
            let a = golden * j as f64;
            [rho * a.cos(), rho * a.sin(), z]
        })
        .collect()
}

/// The ends of a segment across the gap between obstacles `a` and `b`, one on each surface,
/// where their contact value is below `GAP_CONTACT`; `None` for pairs farther apart.
///
/// The point `x(l)` that minimises `(1 - l) q_a + l q_b` (the shape forms `q = (x - c)^T M
/// (x - c)`) runs from `c_a` to `c_b` as `l` goes from 0 to 1, and where `q_a = q_b` it is the
/// contact point of Perram and Wertheim: the two grown level sets `q = K` touch there, and
/// for disjoint obstacles (`K > 1`) it lies outside both, in the gap. `q_b - q_a` decreases
/// along the way (it is the derivative of the concave contact function), so bisection on its
/// sign finds it to rounding, where a search for the maximum of the contact function itself
/// would stop at the square root of the rounding: in a gap of 1e-7 that is the whole gap.
fn gap_segment(a: &Ellipsoid, b: &Ellipsoid) -> Option<(DVector<f64>, DVector<f64>)> {
    let q = |e: &Ellipsoid, x: &DVector<f64>| {
        let y = x - &e.center;
        y.dot(&(&e.shape * &y))
    };
    let point = |l: f64| {
        let m = &a.shape * (1.0 - l) + &b.shape * l;
        let rhs = &a.shape * &a.center * (1.0 - l) + &b.shape * &b.center * l;
        m.cholesky().map(|c| c.solve(&rhs))
    };
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..GAP_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        let x = point(mid)?;
        if q(b, &x) > q(a, &x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let x = point(0.5 * (lo + hi))?;
    let (qa, qb) = (q(a, &x), q(b, &x));
    if !(qa > 1.0 && qb > 1.0 && qa.max(qb) < GAP_CONTACT) {
        return None;
    }
    Some((&a.center + (&x - &a.center) / qa.sqrt(), &b.center + (&x - &b.center) / qb.sqrt()))
}

/// Seeds across the gap between every pair of near obstacles (`gap_segment`), at
/// `GAP_FRACTIONS` of the segment from one surface to the other.
fn gap_seeds(world: &World) -> Vec<Vec<f64>> {
    let shapes: Vec<Ellipsoid> = world.obstacles.iter().map(|o| o.ellipsoid()).collect();
    // The largest semi-axis. Pairs whose centres are more than twice the sum apart have a
    // contact value above 4, so they are passed over without a bisection.
    let reach: Vec<f64> = shapes.iter().map(|e| 1.0 / symmetric_eigenvalues(&e.shape)[0].sqrt()).collect();
    let mut seeds = Vec::new();
    for a in 0..shapes.len() {
        for b in a + 1..shapes.len() {
            if (&shapes[b].center - &shapes[a].center).norm() > 2.0 * (reach[a] + reach[b]) {
                continue;
            }
            if let Some((pa, pb)) = gap_segment(&shapes[a], &shapes[b]) {
                for t in GAP_FRACTIONS {
                    seeds.push((&pa + (&pb - &pa) * t).as_slice().to_vec());
                }
            }
        }
    }
    seeds
}

/// A seed at the saddle that a small k puts next to the target, where no grid or ring point
/// comes near: at `k = 1e-10` it is 1.6e-9 from the target of worlds/eight.toml.
///
/// Near the target `h(x* + d u) = d L u + d^2 (f0(u) / k) R` to leading order, with `L =
/// grad h(x*)` (`-2 Q`, or `-I` for the corrected field) and `R` the repulsion there, so
/// `h` vanishes along `u = -L^-1 R` at `d = |L u| / ((f0(u) / k) |R|)`. The repulsion's
/// part of `h` is `2 (h_k - h_2k)` (it is `f0 / k` times a function of `x` alone), taken at
/// an offset `rho` small against the obstacles. The point with its distance `d`; `None` where
/// a value is missing.
fn target_saddle(world: &World, scene: &Scene, field: &Field) -> Option<(Vec<f64>, f64)> {
    let target = world.target.clone();
    let (_, l, _) = h_and_jacobian(target.as_slice(), scene, field)?;
    let rho = 1e-6 * world.radius0;
    let repulsion = |u: &DVector<f64>| -> Option<DVector<f64>> {
        let x = &target + u * rho;
        let (h1, ..) = h_and_jacobian(x.as_slice(), scene, field)?;
        let (h2, ..) = h_and_jacobian(x.as_slice(), scene, &Field { k: 2.0 * field.k, ..*field })?;
        Some((h1 - h2) * 2.0)
    };
    let mut e0 = DVector::zeros(world.dim);
    e0[0] = 1.0;
    let r = repulsion(&e0)?;
    let u = newton_step(&r, &l)?;
    let u = &u / safe_norm(u.as_slice());
    let d = safe_norm((&l * &u).as_slice()) * rho * rho / safe_norm(repulsion(&u)?.as_slice());
    d.is_finite().then(|| ((&target + u * d).as_slice().to_vec(), d))
}

/// The grid seeds and the ring seeds of a world (with the gap seeds), free points only.
pub(crate) fn seeds(world: &World, scene: &Scene, options: &SearchOptions) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let dim = world.dim;
    let (c0, r0) = (world.center0.as_slice(), world.radius0);
    let g = options.grid;
    let cells = g.pow(dim as u32);
    let grid: Vec<Vec<f64>> = (0..cells)
        .map(|n| {
            (0..dim)
                .map(|d| {
                    let i = (n / g.pow(d as u32)) % g;
                    c0[d] - r0 + 2.0 * r0 * (i as f64 + 0.5) / g as f64
                })
                .collect()
        })
        .filter(|x: &Vec<f64>| is_free(x, scene))
        .collect();
    let dirs = directions(dim);
    let mut rings = Vec::new();
    for ob in &world.obstacles {
        // The surface is c + r A^(-1/2) u over unit vectors u.
        let eig = nalgebra::SymmetricEigen::new(ob.a.clone());
        let inv_sqrt = &eig.eigenvectors
            * DMatrix::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
            * eig.eigenvectors.transpose();
        for u in &dirs {
            let s = &inv_sqrt * DVector::from_column_slice(&u[..dim]) * ob.r;
            for scale in RING_SCALES {
                rings.push((0..dim).map(|d| ob.center[d] + scale * s[d]).collect());
            }
        }
    }
    for u in &dirs {
        for scale in BOUNDARY_SCALES {
            rings.push((0..dim).map(|d| c0[d] + scale * r0 * u[d]).collect());
        }
    }
    rings.extend(gap_seeds(world));
    rings.retain(|x: &Vec<f64>| is_free(x, scene));
    (grid, rings)
}

/// The type and number of unstable directions at `z`, or `None` outside the free space.
fn type_at(z: &[f64], scene: &Scene, field: &Field) -> Option<(Kind, usize)> {
    let (_, j, _) = h_and_jacobian(z, scene, field)?;
    Some(classify(&eigenvalues(&j)))
}

/// The target's type: `grad h` is `-2 Q` or `-I` there.
const TARGET_TYPE: (Kind, usize) = (Kind::StableNode, 0);

/// Whether zeros `a` and `b`, of types `ta` and `tb`, are one equilibrium: within `SAME_TOL`
/// workspace radii, with the same number of unstable directions unless one is degenerate
/// (there the count turns on rounding). The count keeps the saddle that a small k puts
/// within 1e-9 of the target apart from it.
fn same_zero(a: &[f64], ta: (Kind, usize), b: &[f64], tb: (Kind, usize), world: &World) -> bool {
    let same = SAME_TOL * world.radius0.max(1.0);
    let types = ta.1 == tb.1 || ta.0 == Kind::Degenerate || tb.0 == Kind::Degenerate;
    types && a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>() < same * same
}

/// The equilibrium at `z`, a zero of `h` in free space that `newton` found: its type from
/// the eigenvalues there. A stable zero within `SAME_TOL` workspace radii of the target is
/// the target itself (a stable node: `grad h` is `-2 Q` or `-I` there), where `h` vanishes
/// exactly (`f0 = 0` and `grad f0 = 0`).
pub fn equilibrium_at(z: Vec<f64>, world: &World, scene: &Scene, field: &Field) -> Result<Equilibrium> {
    let dim = world.dim;
    let target = world.target.as_slice();
    let outside = || Error::Internal("a zero of the search is not in free space".into());
    let at_target = same_zero(&z, type_at(&z, scene, field).ok_or_else(outside)?, target, TARGET_TYPE, world);
    let z = if at_target { target.to_vec() } else { z };
    let (h, j, log_p) = h_and_jacobian(&z, scene, field).ok_or_else(outside)?;
    let mut eigenvalues_h = eigenvalues(&j);
    eigenvalues_h.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
    let (kind, unstable) = classify(&eigenvalues_h);
    let mut position = [0.0; 3];
    position[..dim].copy_from_slice(&z);
    Ok(Equilibrium {
        position,
        target: at_target,
        kind,
        unstable,
        eigenvalues_h,
        log_p,
        residual: safe_norm(h.as_slice()),
    })
}

/// Seeds per block of the search: about 10 ms of Newton solves on two cores.
const SEED_BLOCK: usize = 1024;

/// Finds the equilibria of `field` in `world`'s free space. A k outside the range rule
/// (`run_range::k_problem`) is refused: there `h` is no number everywhere.
///
/// The seeds' Levenberg–Marquardt iterations run batched (`lm_batch`) on the SIMD CPU
/// kernel in f64 lanes (`engine::simd::JacobianLanes`), whose `h` and `grad h` are
/// `h_jacobian`'s bit for bit: the zeros are those of `newton` seed by seed.
pub fn find_equilibria(world: &World, field: &Field, options: &SearchOptions) -> Result<EquilibriumSet> {
    search(world, field, options, Runner::Lanes)
}

/// `find_equilibria` with each seed's `newton` run one at a time on the scalar path, as the
/// search ran before it was batched: the reference the batched search is tested against.
pub fn find_equilibria_serial(
    world: &World,
    field: &Field,
    options: &SearchOptions,
) -> Result<EquilibriumSet> {
    search(world, field, options, Runner::Serial)
}

/// `find_equilibria` with the seeds' iterations batched on `backend` (its `h_jacobian`),
/// every block of seeds one batch per round. On a CPU backend (identity `cpu`, numbers equal
/// to `h_jacobian`'s bit for bit) the zeros are `find_equilibria`'s exactly. On another
/// (the GPU's f32 kernel) the iteration stops at a looser step (`LOOSE_STEP_TOL`) and each
/// point it ends at is polished by `newton` in f64 on the CPU, so that the zeros are f64
/// zeros to the same 1e-9.
pub fn find_equilibria_on(
    world: &World,
    field: &Field,
    options: &SearchOptions,
    backend: &dyn navfield_engine::Backend,
) -> Result<EquilibriumSet> {
    search(world, field, options, Runner::Backend(backend))
}

/// How a search runs its seeds' iterations.
#[derive(Clone, Copy)]
enum Runner<'a> {
    /// Batched on the SIMD kernel's f64 lanes.
    Lanes,
    /// `newton` seed by seed.
    Serial,
    /// Batched on a backend's `h_jacobian`.
    Backend(&'a dyn navfield_engine::Backend),
}

/// A step below this times the workspace radius ends the batched iteration on a backend
/// whose `h` is not f64's (the GPU's f32): f32's rounding keeps steps far above `STEP_TOL`,
/// and the f64 polish (`newton`) takes the point the rest of the way.
const LOOSE_STEP_TOL: f64 = 1e-5;

/// The zeros that `newton` finds from `seeds`, in the seeds' order (`None` where it finds
/// none): on the SIMD kernel's lanes, or on `backend`.
fn block_zeros(
    seeds: &[Vec<f64>],
    scene: &Scene,
    field: &Field,
    lanes: &JacobianLanes,
    runner: Runner<'_>,
) -> Result<Vec<Option<Vec<f64>>>> {
    fn boxed<const N: usize>(ends: Vec<LmEnd<N>>) -> Vec<Option<Vec<f64>>> {
        ends.into_iter().map(|e| e.map(|z| z.to_vec())).collect()
    }
    let backend = match runner {
        // With few obstacles `h` and `grad h` cost little beside the steps' own algebra, and
        // batching them gains less than its bookkeeping costs: `newton` seed by seed, the
        // same zeros bit for bit.
        Runner::Lanes if scene.obstacles.len() < LANES_FROM_OBSTACLES => {
            return Ok(seeds.par_iter().map(|x| newton(x, scene, field)).collect());
        }
        Runner::Lanes => {
            return Ok(match scene.dim {
                2 => boxed(lm_lanes::<2>(seeds, scene, lanes)?),
                _ => boxed(lm_lanes::<3>(seeds, scene, lanes)?),
            });
        }
        Runner::Serial => return Ok(seeds.par_iter().map(|x| newton(x, scene, field)).collect()),
        Runner::Backend(b) => b,
    };
    let exact = backend.identity() == "cpu";
    let tol = if exact { STEP_TOL } else { LOOSE_STEP_TOL } * scene.radius0_sq.sqrt().max(1.0);
    let mut eval = |p: &[[f64; 3]], out: &mut Vec<HJacobian>| {
        *out = backend.h_jacobian(scene, field, p)?;
        Ok(())
    };
    fn fixed<const N: usize>(seeds: &[Vec<f64>]) -> Vec<[f64; N]> {
        seeds.iter().map(|x| std::array::from_fn(|d| x[d])).collect()
    }
    let ends = match scene.dim {
        2 => boxed(lm_batch::<2>(&fixed(seeds), scene, tol, seeds.len(), &mut eval)?),
        _ => boxed(lm_batch::<3>(&fixed(seeds), scene, tol, seeds.len(), &mut eval)?),
    };
    if exact {
        return Ok(ends);
    }
    Ok(ends.into_par_iter().map(|z| z.and_then(|z| newton(&z, scene, field))).collect())
}

fn search(
    world: &World,
    field: &Field,
    options: &SearchOptions,
    runner: Runner<'_>,
) -> Result<EquilibriumSet> {
    let started = std::time::Instant::now();
    let scene = Scene::from_world(world);
    let dim = world.dim;
    if let Some(why) = k_problem(&scene, field) {
        return Err(Error::Input(why));
    }
    options.check(dim)?;
    let (grid, rings) = seeds(world, &scene, options);
    let target: Vec<f64> = world.target.as_slice().to_vec();
    let extra: Vec<Vec<f64>> = options
        .extra_seeds
        .iter()
        .map(|p| p[..dim].to_vec())
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .collect();
    let saddle = target_saddle(world, &scene, field);
    // Where the saddle's offset rounds away, it cannot be told from the target.
    let unresolved = saddle.as_ref().and_then(|(x, d)| (x.as_slice() == target.as_slice()).then_some(*d));
    let near_target: Vec<Vec<f64>> =
        saddle.map(|(x, _)| x).into_iter().filter(|x| x != &target && is_free(x, &scene)).collect();
    let counts = SeedCounts { grid: grid.len(), rings: rings.len() + near_target.len(), extra: extra.len() };
    let all: Vec<Vec<f64>> =
        std::iter::once(target.clone()).chain(grid).chain(rings).chain(near_target).chain(extra).collect();
    // In blocks of seeds, in order (the zeros are those of one pass over all seeds), asking
    // between blocks whether the caller wants to stop (`interrupt::check`: the explorer
    // ends a search that a newer request made stale).
    let mut zeros: Vec<(Vec<f64>, (Kind, usize))> = Vec::new();
    let lanes = JacobianLanes::new(&scene, field, Isa::best())?;
    for block in all.chunks(SEED_BLOCK) {
        navfield_engine::interrupt::check()?;
        let ends = block_zeros(block, &scene, field, &lanes, runner)?;
        zeros.par_extend(
            ends.into_par_iter().flatten().filter_map(|z| type_at(&z, &scene, field).map(|t| (z, t))),
        );
    }
    let converged = zeros.len();
    // The target first: it is an equilibrium whether or not a seed's iteration ends there.
    let mut distinct: Vec<(Vec<f64>, (Kind, usize))> = vec![(target.clone(), TARGET_TYPE)];
    for (z, t) in zeros {
        if !distinct.iter().any(|(p, v)| same_zero(p, *v, &z, t, world)) {
            distinct.push((z, t));
        }
    }
    let mut equilibria: Vec<Equilibrium> =
        distinct.into_iter().map(|(z, _)| equilibrium_at(z, world, &scene, field)).collect::<Result<_>>()?;
    let distance = |e: &Equilibrium| (0..dim).map(|d| (e.position[d] - target[d]).powi(2)).sum::<f64>();
    equilibria.sort_by(|a, b| {
        (!a.target, a.kind != Kind::Degenerate && !a.kind.is_stable(), a.kind == Kind::Degenerate, a.unstable)
            .cmp(&(
                !b.target,
                b.kind != Kind::Degenerate && !b.kind.is_stable(),
                b.kind == Kind::Degenerate,
                b.unstable,
            ))
            .then(distance(a).total_cmp(&distance(b)))
    });
    let signed_count: i64 = equilibria
        .iter()
        .filter(|e| e.kind != Kind::Degenerate)
        .map(|e| if e.unstable % 2 == 0 { 1 } else { -1 })
        .sum();
    let degenerate = equilibria.iter().filter(|e| e.kind == Kind::Degenerate).count();
    let notes: Vec<String> = [
        (degenerate > 0).then(|| {
            format!("{degenerate} degenerate equilibria (an eigenvalue with zero real part) are left out of the count: k is at or near a bifurcation")
        }),
        unresolved.map(|d| {
            format!("k puts a saddle {d:.3e} from the target, below the spacing of f64 at the target's coordinates: it cannot be told from the target, so the count lacks its -1")
        }),
    ]
    .into_iter()
    .flatten()
    .collect();
    let check = if field.outer_barrier {
        Completeness {
            signed_count,
            expected: Some(euler_characteristic(dim, world.obstacles.len())),
            note: (!notes.is_empty()).then(|| notes.join("; ")),
        }
    } else {
        Completeness {
            signed_count,
            expected: None,
            note: Some(format!(
                "without the outer barrier the {} field need not point into the free space on the workspace boundary, so the sum of (-1)^u need not equal the Euler characteristic {}",
                field.kind.name(),
                euler_characteristic(dim, world.obstacles.len())
            )),
        }
    };
    Ok(EquilibriumSet {
        dim,
        field: *field,
        obstacles: world.obstacles.len(),
        equilibria,
        seeds: counts,
        converged,
        check,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

fn complex_list(v: &[Complex<f64>]) -> Value {
    Value::Array(v.iter().map(|l| json!([l.re, l.im])).collect())
}

impl EquilibriumSet {
    /// How many equilibria are stable (the target included), saddles, unstable, degenerate.
    pub fn counts(&self) -> [(&'static str, usize); 5] {
        let n = |f: &dyn Fn(&Equilibrium) -> bool| self.equilibria.iter().filter(|e| f(e)).count();
        [
            ("stable", n(&|e| e.kind.is_stable())),
            ("spurious_stable", n(&|e| e.kind.is_stable() && !e.target)),
            ("saddle", n(&|e| e.kind == Kind::Saddle)),
            ("unstable", n(&|e| matches!(e.kind, Kind::UnstableNode | Kind::UnstableFocus))),
            ("degenerate", n(&|e| e.kind == Kind::Degenerate)),
        ]
    }

    /// The JSON record: the equilibria (position, target flag, type, u, eigenvalues of
    /// `grad g` and of `grad h` as `[re, im]` pairs, `ln P`, `|h|`), the counts, the
    /// Poincaré–Hopf check and what the search did.
    pub fn to_json(&self) -> Value {
        let dim = self.dim;
        let list: Vec<Value> = self
            .equilibria
            .iter()
            .map(|e| {
                json!({
                    "position": &e.position[..dim],
                    "target": e.target,
                    "type": e.kind.name(),
                    "unstable": e.unstable,
                    "eigenvalues": e.eigenvalues_g().map(|v| complex_list(&v)),
                    "eigenvalues_h": complex_list(&e.eigenvalues_h),
                    "log_p": e.log_p,
                    "residual_h": e.residual,
                })
            })
            .collect();
        let counts: serde_json::Map<String, Value> =
            self.counts().iter().map(|(k, v)| ((*k).to_string(), (*v).into())).collect();
        json!({
            "equilibria": list,
            "counts": counts,
            "poincare_hopf": {
                "signed_count": self.check.signed_count,
                "expected": self.check.expected,
                "holds": self.check.holds(),
                "note": self.check.note,
            },
            "search": {
                "seeds": { "grid": self.seeds.grid, "rings": self.seeds.rings, "extra": self.seeds.extra, "total": self.seeds.total() },
                "converged": self.converged,
                "wall_seconds": self.wall_seconds,
            },
        })
    }
}
