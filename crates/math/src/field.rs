//! The two navigation fields in f64: the reference math every backend is checked against.
//!
//! Function for function this mirrors `shaders/field.wgsl` (same names, same argument order,
//! same factored form, docs/guide/src/math.md). Worlds arrive as a `Scene`: flat arrays padded to three
//! components, the layout the GPU buffers use, with the dimension `N` a const parameter so
//! that a 2-D world does 2-D arithmetic.

use serde::{Deserialize, Serialize};

use crate::consts::{EXPONENT_CLAMP, NORM_EXP, NORM_SHIFT, PAIR_EXP, PAIR_GROUP};
use crate::world::World;

/// Which field the agent follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldKind {
    /// Gradient dynamics of the Rimon–Koditschek function (paper eq. `old_dynamics`).
    Navigation,
    /// The curvature-corrected dynamics (paper eq. `our_dynamics`).
    Corrected,
}

impl FieldKind {
    /// The name used in world files, flags and outputs (`navigation`, `corrected`); `FromStr`
    /// reads it back.
    pub fn name(self) -> &'static str {
        match self {
            FieldKind::Navigation => "navigation",
            FieldKind::Corrected => "corrected",
        }
    }

    /// The paper's choice: the navigation field carries the workspace barrier, the corrected
    /// field does not.
    pub fn default_outer_barrier(self) -> bool {
        self == FieldKind::Navigation
    }
}

impl std::str::FromStr for FieldKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "navigation" => Ok(FieldKind::Navigation),
            "corrected" => Ok(FieldKind::Corrected),
            _ => Err(format!("unknown field '{s}' (expected navigation or corrected)")),
        }
    }
}

/// A field with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// Which of the two fields.
    pub kind: FieldKind,
    /// Include the workspace barrier `beta0` in the field.
    pub outer_barrier: bool,
    /// The Rimon–Koditschek parameter `k`: the repulsion is weighted by `f0 / k`, so a larger
    /// `k` confines the obstacles' influence closer to them. Must be finite and positive;
    /// `RunSpec::resolve` and the engine's `Batch::new` check it, this struct does not.
    pub k: f64,
}

impl Field {
    /// `outer_barrier: None` takes the paper's default for the field.
    pub fn new(kind: FieldKind, outer_barrier: Option<bool>, k: f64) -> Field {
        Field { kind, outer_barrier: outer_barrier.unwrap_or(kind.default_outer_barrier()), k }
    }

    /// Why the field has no potential to draw, or `None`: only the navigation field is the
    /// gradient flow of one (`log phi_k`); the corrected field is not a gradient field.
    pub fn no_potential(&self) -> Option<String> {
        match self.kind {
            FieldKind::Navigation => None,
            FieldKind::Corrected => Some(
                "the corrected field is not the gradient of any potential, so it has no phi_k to draw; --potential draws the navigation function's (pass --field navigation)".into(),
            ),
        }
    }
}

/// One obstacle, `beta_i(x) = 1/2 (x - c)^T A (x - c) - 1/2 r^2`, padded to 3-D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleData {
    /// The centre `c_i`, padded with zeros to 3-D.
    pub center: [f64; 3],
    /// The symmetric positive definite `A_i`, padded with zeros to 3x3.
    pub a: [[f64; 3]; 3],
    /// `r_i^2`, without the 1/2 of `beta_i` (which `beta_i` applies).
    pub r2: f64,
}

/// A world flattened for evaluation. Vectors and matrices are padded with zeros to 3-D; only
/// the first `dim` components take part in the arithmetic. `from_world` builds one from a
/// validated `World`, so the invariants of validation hold (matrices symmetric positive
/// definite, obstacles disjoint and inside the workspace, target in free space); nothing here
/// re-checks them, and a scene built by hand must keep them.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The world's dimension, 2 or 3: the `N` that the evaluation functions are called with.
    pub dim: usize,
    /// The workspace centre `c0`.
    pub center0: [f64; 3],
    /// The workspace radius squared, `R0^2`.
    pub radius0_sq: f64,
    /// The target `x*` of the potential `f0`.
    pub target: [f64; 3],
    /// The potential's matrix `Q` (symmetric positive definite).
    pub q: [[f64; 3]; 3],
    /// The obstacles in the world's order: their indices are those outcomes report.
    pub obstacles: Vec<ObstacleData>,
}

fn pad(v: &[f64]) -> [f64; 3] {
    let mut out = [0.0; 3];
    out[..v.len()].copy_from_slice(v);
    out
}

fn pad_matrix(m: &nalgebra::DMatrix<f64>) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate().take(m.nrows()) {
        for (j, v) in row.iter_mut().enumerate().take(m.ncols()) {
            *v = m[(i, j)];
        }
    }
    out
}

impl Scene {
    /// Flattens a validated world, squaring its radii.
    pub fn from_world(w: &World) -> Scene {
        Scene {
            dim: w.dim,
            center0: pad(w.center0.as_slice()),
            radius0_sq: w.radius0 * w.radius0,
            target: pad(w.target.as_slice()),
            q: pad_matrix(&w.q),
            obstacles: w
                .obstacles
                .iter()
                .map(|o| ObstacleData {
                    center: pad(o.center.as_slice()),
                    a: pad_matrix(&o.a),
                    r2: o.r * o.r,
                })
                .collect(),
        }
    }
}

fn sub<const N: usize>(x: &[f64; N], c: &[f64; 3]) -> [f64; N] {
    std::array::from_fn(|d| x[d] - c[d])
}

fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for d in 0..N {
        s += a[d] * b[d];
    }
    s
}

fn mat_vec<const N: usize>(m: &[[f64; 3]; 3], v: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| {
        let mut s = 0.0;
        for j in 0..N {
            s += m[i][j] * v[j];
        }
        s
    })
}

/// The Euclidean norm `|v|`, as the step's `|h|` takes it: `sqrt(v . v)` wherever the sum of
/// squares is a normal f64, else `scaled_norm`. In worlds of ordinary size the first branch is
/// always taken; the second keeps `|h|` right where its square leaves f64's range (a `Q` of
/// 1e200, or a tiny `k`, give `|h|` beyond 1e154).
pub fn norm<const N: usize>(v: &[f64; N]) -> f64 {
    let ss = dot(v, v);
    if ss.is_normal() { ss.sqrt() } else { scaled_norm(v) }
}

/// The largest component of a vector (of absolute values, as `scaled_norm` passes it).
pub fn largest<const N: usize>(v: &[f64; N]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |m, &c| m.max(c))
}

/// `|v|` with `v` first scaled by a power of two, exactly, chosen from its largest component
/// `m`: by `2^-NORM_SHIFT` when `m > 2^NORM_EXP`, by `2^NORM_SHIFT` when `m < 2^-NORM_EXP`,
/// not at all between. The squares of the scaled components then neither overflow nor
/// underflow, and where the plain sum of squares does not either, both give the same bits. 0
/// for the zero vector; infinite when a component is.
pub fn scaled_norm<const N: usize>(v: &[f64; N]) -> f64 {
    let m = largest(&v.map(f64::abs));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let scale = if m > pow2(NORM_EXP) {
        pow2(-NORM_SHIFT)
    } else if m < pow2(-NORM_EXP) {
        pow2(NORM_SHIFT)
    } else {
        1.0
    };
    let scaled: [f64; N] = std::array::from_fn(|d| v[d] * scale);
    dot(&scaled, &scaled).sqrt() / scale
}

/// `beta0(x) = R0^2 - |x - c0|^2`, positive inside the workspace.
pub fn beta0<const N: usize>(x: &[f64; N], scene: &Scene) -> f64 {
    let d = sub(x, &scene.center0);
    scene.radius0_sq - dot(&d, &d)
}

/// `beta_i(x) = 1/2 (x - c_i)^T A_i (x - c_i) - 1/2 r_i^2`, positive outside obstacle i.
pub fn beta_i<const N: usize>(x: &[f64; N], ob: &ObstacleData) -> f64 {
    obstacle_terms(x, ob).2
}

/// `x - c_i`, `A_i (x - c_i)` and `beta_i` of one obstacle: what its term of the field needs.
fn obstacle_terms<const N: usize>(x: &[f64; N], ob: &ObstacleData) -> ([f64; N], [f64; N], f64) {
    let d = sub(x, &ob.center);
    let ad = mat_vec(&ob.a, &d);
    let b = 0.5 * (dot(&d, &ad) - ob.r2);
    (d, ad, b)
}

/// `f0(x) = (x - x*)^T Q (x - x*)`.
pub fn f0<const N: usize>(x: &[f64; N], scene: &Scene) -> f64 {
    let d = sub(x, &scene.target);
    dot(&d, &mat_vec(&scene.q, &d))
}

/// A product of positive factors as `mantissa * 2^exponent`, the mantissa brought back into
/// `[1, 2)` by exact power-of-two rescaling, so that the product neither overflows nor
/// underflows however many factors it has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScaledProduct {
    /// The significand: in `[1, 2)` right after `normalize`; between normalizations it
    /// carries up to `PAIR_GROUP` unnormalized factors.
    pub mantissa: f64,
    /// The power of two the mantissa is scaled by.
    pub exponent: i32,
}

impl ScaledProduct {
    /// The empty product, where a product of factors starts.
    pub const ONE: ScaledProduct = ScaledProduct { mantissa: 1.0, exponent: 0 };
}

/// `2^e` for a normal exponent (`-1022 <= e <= 1023`), exact.
pub const fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// A pair of factors shares one division when its product lies within `[PAIR_MIN, PAIR_MAX]`:
/// this is `2^PAIR_EXP`.
pub const PAIR_MAX: f64 = pow2(PAIR_EXP);
/// The lower end of the shared-division range, `2^-PAIR_EXP` (see `PAIR_MAX`).
pub const PAIR_MIN: f64 = pow2(-PAIR_EXP);

const FRACTION_BITS: u64 = (1 << 52) - 1;

/// Moves the mantissa's binary exponent into `exponent`, read off its bits: exact, with no
/// branch and no loop. The mantissa must be positive and normal, as products of factors of
/// sensible size are; another one reads as its sign-less fraction bits at its exponent
/// field (a zero as `2^-1023`), which only matters where `eps / P` is 0 or infinite anyway.
pub fn normalize(p: ScaledProduct) -> ScaledProduct {
    let bits = p.mantissa.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    ScaledProduct {
        mantissa: f64::from_bits((bits & FRACTION_BITS) | (1023 << 52)),
        exponent: p.exponent + (biased - 1023),
    }
}

/// Multiplies a factor into the running product.
pub fn scaled_mul(p: ScaledProduct, factor: f64) -> ScaledProduct {
    normalize(ScaledProduct { mantissa: p.mantissa * factor, exponent: p.exponent })
}

/// `1 / (a b)` when `a b` lies within `[2^-PAIR_EXP, 2^PAIR_EXP]`: then `1/a = b / (a b)` and
/// `1/b = a / (a b)` cost one division for two, and `PAIR_GROUP` such reciprocals multiply
/// into a normalized product without leaving the normal range. `None` otherwise (a factor
/// out of every realistic range, or not positive), and the pair is divided factor by factor.
pub fn pair_reciprocal(a: f64, b: f64) -> Option<f64> {
    let p = a * b;
    (PAIR_MIN..=PAIR_MAX).contains(&p).then(|| 1.0 / p)
}

/// `eps / P` from `1/P = mantissa * 2^exponent`, without forming `P`: the exponent is applied
/// in two exact halves. It underflows to 0 harmlessly where `P` is huge.
pub fn eps_over_p(eps: f64, inv_p: ScaledProduct) -> f64 {
    let e = inv_p.exponent.clamp(-EXPONENT_CLAMP, EXPONENT_CLAMP);
    let half = e >> 1;
    eps * inv_p.mantissa * pow2(half) * pow2(e - half)
}

/// Adds the repulsive term of one obstacle with reciprocal `q = 1 / beta_i`: `A_i (x - c_i) q`
/// for the navigation field, `(x - c_i) q` for the corrected one.
fn add_repulsion<const N: usize>(
    rep: &mut [f64; N],
    terms: &([f64; N], [f64; N], f64),
    q: f64,
    kind: FieldKind,
) {
    let v = match kind {
        FieldKind::Navigation => &terms.1,
        FieldKind::Corrected => &terms.0,
    };
    for i in 0..N {
        rep[i] += v[i] * q;
    }
}

/// The field in factored form `g = P h` (docs/guide/src/math.md, "Factored evaluation"):
/// returns `h` and `1/P`. Valid in free space, where every factor of `P` is positive.
///
/// The factors' reciprocals are taken two obstacles at a time (`pair_reciprocal`, one
/// division per pair), and `1/P` is their product, normalized after every `PAIR_GROUP` pairs;
/// an odd last obstacle and the workspace factor are divided alone. The fast CPU kernel does
/// exactly these operations in this order.
pub fn field_h<const N: usize>(x: &[f64; N], scene: &Scene, field: &Field) -> ([f64; N], ScaledProduct) {
    let f = f0(x, scene);
    let mut inv_p = ScaledProduct::ONE;
    // `rep` collects the repulsive sum in brackets, `h` the attractive term.
    let mut rep = [0.0; N];
    let pairs = scene.obstacles.chunks_exact(2);
    let last = pairs.remainder();
    let count = pairs.len();
    for (n, pair) in pairs.enumerate() {
        let (ta, tb) = (obstacle_terms(x, &pair[0]), obstacle_terms(x, &pair[1]));
        let (a, b) = (ta.2, tb.2);
        let (qa, qb) = match pair_reciprocal(a, b) {
            Some(r) => {
                inv_p.mantissa *= r;
                (b * r, a * r)
            }
            None => {
                let (qa, qb) = (1.0 / a, 1.0 / b);
                inv_p = scaled_mul(scaled_mul(normalize(inv_p), qa), qb);
                (qa, qb)
            }
        };
        if n % PAIR_GROUP == PAIR_GROUP - 1 || n + 1 == count {
            inv_p = normalize(inv_p);
        }
        add_repulsion(&mut rep, &ta, qa, field.kind);
        add_repulsion(&mut rep, &tb, qb, field.kind);
    }
    for ob in last {
        let t = obstacle_terms(x, ob);
        let q = 1.0 / t.2;
        inv_p = scaled_mul(inv_p, q);
        add_repulsion(&mut rep, &t, q, field.kind);
    }
    if field.outer_barrier {
        let q0 = 1.0 / beta0(x, scene);
        let d0 = sub(x, &scene.center0);
        for d in 0..N {
            match field.kind {
                // grad beta0 / beta0 = -2 (x - c0) / beta0
                FieldKind::Navigation => rep[d] += -2.0 * d0[d] * q0,
                FieldKind::Corrected => rep[d] -= d0[d] * q0,
            }
        }
        inv_p = scaled_mul(inv_p, q0);
    }
    let mut h: [f64; N] = match field.kind {
        // -grad f0 = -2 Q (x - x*)
        FieldKind::Navigation => {
            let qd = mat_vec(&scene.q, &sub(x, &scene.target));
            std::array::from_fn(|d| -2.0 * qd[d])
        }
        FieldKind::Corrected => std::array::from_fn(|d| -(x[d] - scene.target[d])),
    };
    let coef = f * (1.0 / field.k);
    for d in 0..N {
        h[d] += coef * rep[d];
    }
    (h, inv_p)
}

/// `h / |h|` where `|h|` is infinite: the limit along the infinite components, each
/// `±1 / sqrt(count)`.
pub fn infinite_direction<const N: usize>(h: &[f64; N]) -> [f64; N] {
    let u: [f64; N] = std::array::from_fn(|d| if h[d].is_infinite() { h[d].signum() } else { 0.0 });
    let n = norm(&u);
    u.map(|c| c / n)
}

/// The paper's normalized step `x + eta g / (|g| + eps)`, written as
/// `x + eta h / (|h| + eps / P)`.
///
/// Where `|h|` overflows (a component of `h` is infinite: under the range rule for `k`, only
/// where a term of the repulsion exceeds 2^200, a sliver at an obstacle's surface), the step
/// takes the limit of `h / |h|`, the direction of the infinite components, not `0 * inf`.
pub fn normalized_step<const N: usize>(x: &[f64; N], h: &[f64; N], eps_p: f64, eta: f64) -> [f64; N] {
    let n = norm(h);
    if n == f64::INFINITY {
        let u = infinite_direction(h);
        return std::array::from_fn(|d| x[d] + eta * u[d]);
    }
    let s = eta / (n + eps_p);
    std::array::from_fn(|d| x[d] + s * h[d])
}

/// `log phi_k` of the Rimon–Koditschek function `phi_k = f0 / (f0^k + B)^(1/k)`, in log space
/// so that large `k` neither overflows nor underflows: `log phi_k = -softplus(log B - k log f0) / k`,
/// which is `log f0 - logaddexp(k log f0, log B) / k` without its cancellation. `B` carries
/// `beta0` when the field's outer barrier is on.
pub fn log_phi<const N: usize>(x: &[f64; N], scene: &Scene, field: &Field) -> f64 {
    let lf = f0(x, scene).ln();
    let mut lb = 0.0;
    for ob in &scene.obstacles {
        lb += beta_i(x, ob).ln();
    }
    if field.outer_barrier {
        lb += beta0(x, scene).ln();
    }
    let z = lb - field.k * lf;
    let softplus = if z > 0.0 { z + (-z).exp().ln_1p() } else { z.exp().ln_1p() };
    -softplus / field.k
}

/// What a picture needs at one point: the field's direction, `log |g|` and `log phi_k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldSample {
    /// False outside the free space, where the other values are NaN.
    pub free: bool,
    /// `g / |g|`, padded to 3-D.
    pub direction: [f64; 3],
    /// `log |g|` (natural log), as `log |h| + log P`: finite even where `|g|` itself
    /// over- or underflows f64.
    pub log_norm: f64,
    /// `log phi_k` of the Rimon–Koditschek function (`log_phi`), with the field's `k` and
    /// outer barrier. Computed for either field kind, though only the navigation field is its
    /// gradient flow (`Field::no_potential`).
    pub log_phi: f64,
}

/// The field's direction and `log |g| = log |h| - log (1/P)` at `x`, and `log phi_k`.
pub fn field_sample<const N: usize>(x: &[f64; N], scene: &Scene, field: &Field) -> FieldSample {
    let free = beta0(x, scene) > 0.0 && scene.obstacles.iter().all(|ob| beta_i(x, ob) > 0.0);
    if !free {
        return FieldSample { free, direction: [f64::NAN; 3], log_norm: f64::NAN, log_phi: f64::NAN };
    }
    let (h, inv_p) = field_h(x, scene, field);
    let n = norm(&h);
    let unit = if n == f64::INFINITY { infinite_direction(&h) } else { h.map(|c| c / n) };
    let mut direction = [0.0; 3];
    direction[..N].copy_from_slice(&unit);
    let log_norm = n.ln() - (inv_p.mantissa.ln() + inv_p.exponent as f64 * std::f64::consts::LN_2);
    FieldSample { free, direction, log_norm, log_phi: log_phi(x, scene, field) }
}
