//! Exact geometric predicates on ellipsoids, used to validate worlds and by the random
//! generator. An ellipsoid here is `{x : (x - c)^T M (x - c) <= 1}` with `M` symmetric
//! positive definite; an obstacle `beta_i <= 0` is the ellipsoid with `M = A_i / r_i^2`.

use nalgebra::{DMatrix, DVector};

/// An ellipsoid in its shape-matrix form.
#[derive(Clone, Debug)]
pub struct Ellipsoid {
    /// The centre `c`.
    pub center: DVector<f64>,
    /// `M` in `(x - c)^T M (x - c) <= 1`.
    pub shape: DMatrix<f64>,
}

impl Ellipsoid {
    /// The ellipsoid `(x - c)^T M (x - c) <= 1`. `shape` should be symmetric positive
    /// definite; it is not checked here, and the predicates answer NaN or report an overlap
    /// for one they cannot invert or factor.
    pub fn new(center: DVector<f64>, shape: DMatrix<f64>) -> Self {
        Ellipsoid { center, shape }
    }
}

/// Eigenvalues of a symmetric matrix, ascending.
pub fn symmetric_eigenvalues(m: &DMatrix<f64>) -> Vec<f64> {
    let mut ev: Vec<f64> = m.clone().symmetric_eigen().eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    ev
}

/// The Perram–Wertheim contact function
/// `F(l) = l (1 - l) d^T [(1 - l) Ma^-1 + l Mb^-1]^-1 d`, `d = cb - ca`.
fn contact_function(a_inv: &DMatrix<f64>, b_inv: &DMatrix<f64>, d: &DVector<f64>, l: f64) -> f64 {
    let m = a_inv * (1.0 - l) + b_inv * l;
    match m.cholesky() {
        Some(ch) => l * (1.0 - l) * d.dot(&ch.solve(d)),
        None => f64::NAN,
    }
}

/// `max_l F(l)` over `[0, 1]`. F is concave in `l` (Perram & Wertheim 1985), so a golden-
/// section search finds the maximum to machine precision. The ellipsoids are disjoint iff
/// the maximum exceeds 1, touch at 1, and overlap below.
pub fn contact_value(a: &Ellipsoid, b: &Ellipsoid) -> f64 {
    let (Some(a_inv), Some(b_inv)) = (a.shape.clone().try_inverse(), b.shape.clone().try_inverse()) else {
        return f64::NAN;
    };
    contact_value_of_inverses(&a_inv, &b_inv, &(&b.center - &a.center))
}

/// `contact_value` from the inverse shape matrices and `d = cb - ca`, so that a loop over
/// many pairs inverts each matrix once.
fn contact_value_of_inverses(a_inv: &DMatrix<f64>, b_inv: &DMatrix<f64>, d: &DVector<f64>) -> f64 {
    let f = |l: f64| contact_function(a_inv, b_inv, d, l);
    let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let mut x1 = hi - inv_phi * (hi - lo);
    let mut x2 = lo + inv_phi * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if hi - lo < 1e-15 {
            break;
        }
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = f(x1);
        }
    }
    f1.max(f2)
}

/// True when the two closed ellipsoids share no point.
pub fn disjoint(a: &Ellipsoid, b: &Ellipsoid) -> bool {
    contact_value(a, b) > 1.0
}

/// The largest distance from `point` to a point of the ellipsoid, exactly: the maximum of
/// the convex function `|x - point|^2` over the ellipsoid lies on its boundary, and there it
/// is a trust-region subproblem solved by its secular equation.
pub fn max_distance_from(e: &Ellipsoid, point: &DVector<f64>) -> f64 {
    let eig = e.shape.clone().symmetric_eigen();
    let n = e.center.len();
    let dvec = &e.center - point;
    // In the eigenbasis, x - point = d + y with y = sum a_k u_k v_k, |u| = 1 on the boundary.
    let a2: Vec<f64> = (0..n).map(|k| 1.0 / eig.eigenvalues[k]).collect();
    let coord: Vec<f64> = (0..n).map(|k| eig.eigenvectors.column(k).dot(&dvec)).collect();
    let b: Vec<f64> = (0..n).map(|k| a2[k].sqrt() * coord[k]).collect();
    let a2max = a2.iter().copied().fold(f64::MIN, f64::max);
    let bnorm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let g = |s: f64| -> f64 { (0..n).map(|k| (b[k] / (s - a2[k])).powi(2)).sum::<f64>() };
    // Maximize u^T D u + 2 b^T u on |u| = 1: u_k = b_k / (s - a2_k) with s >= a2max.
    let value_at = |u: &[f64]| -> f64 {
        let quad: f64 = (0..n).map(|k| a2[k] * u[k] * u[k] + 2.0 * b[k] * u[k]).sum();
        dvec.norm_squared() + quad
    };
    let tiny = a2max * 1e-13;
    let best = if bnorm == 0.0 || g(a2max + tiny) <= 1.0 {
        // Hard case: the component along the longest axes is free; put the remaining norm
        // there.
        let mut u: Vec<f64> =
            (0..n).map(|k| if a2max - a2[k] > tiny { b[k] / (a2max - a2[k]) } else { 0.0 }).collect();
        let used: f64 = u.iter().map(|v| v * v).sum();
        if let Some(k) = (0..n).find(|&k| a2max - a2[k] <= tiny) {
            u[k] = (1.0 - used).max(0.0).sqrt();
        }
        value_at(&u)
    } else {
        let (mut lo, mut hi) = (a2max, a2max + bnorm);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid) > 1.0 { lo = mid } else { hi = mid }
        }
        let u: Vec<f64> = (0..n).map(|k| b[k] / (hi - a2[k])).collect();
        value_at(&u)
    };
    best.max(0.0).sqrt()
}

/// The semi-axes of the ellipsoid, ascending.
pub fn semi_axes(e: &Ellipsoid) -> Vec<f64> {
    let mut axes: Vec<f64> = symmetric_eigenvalues(&e.shape).iter().map(|m| 1.0 / m.sqrt()).collect();
    axes.sort_by(f64::total_cmp);
    axes
}

/// The first pair `(i, j)`, `i < j`, in lexicographic order whose ellipsoids are not disjoint
/// (contact value not above 1, or not a number), with its contact value: the pair the loop
/// over all pairs would report first, found in about `n log n` time. A broad phase lists the
/// pairs whose bounding boxes meet (`near_pairs`); every other pair is disjoint, so only the
/// near ones get the exact Perram–Wertheim test.
pub fn first_overlap(es: &[Ellipsoid]) -> Option<(usize, usize, f64)> {
    let inverses: Vec<Option<DMatrix<f64>>> = es.iter().map(|e| e.shape.clone().try_inverse()).collect();
    near_pairs_of(es, &inverses).into_iter().find_map(|(i, j)| {
        let contact = match (&inverses[i], &inverses[j]) {
            (Some(a_inv), Some(b_inv)) => {
                contact_value_of_inverses(a_inv, b_inv, &(&es[j].center - &es[i].center))
            }
            _ => f64::NAN,
        };
        (contact.is_nan() || contact <= 1.0).then_some((i, j, contact))
    })
}

/// The pairs `(i, j)`, `i < j`, ascending, whose axis-aligned bounding boxes meet: a superset
/// of the pairs that are not disjoint. An ellipsoid whose shape cannot be inverted is paired
/// with every other one, so that the exact test reports it.
pub fn near_pairs(es: &[Ellipsoid]) -> Vec<(usize, usize)> {
    let inverses: Vec<Option<DMatrix<f64>>> = es.iter().map(|e| e.shape.clone().try_inverse()).collect();
    near_pairs_of(es, &inverses)
}

fn near_pairs_of(es: &[Ellipsoid], inverses: &[Option<DMatrix<f64>>]) -> Vec<(usize, usize)> {
    let Some(dim) = es.first().map(|e| e.center.len()) else { return Vec::new() };
    // The box's half-width along axis k is the support of the ellipsoid, sqrt((M^-1)_kk),
    // widened by a relative margin far above the rounding of M^-1, so that rounding never
    // drops a touching pair. A box that is not finite covers everything.
    let boxes: Vec<(Vec<f64>, Vec<f64>)> = es
        .iter()
        .zip(inverses)
        .map(|(e, inv)| {
            let half = |k: usize| match inv {
                Some(m) if m[(k, k)].is_finite() && m[(k, k)] >= 0.0 => m[(k, k)].sqrt() * (1.0 + 1e-6),
                _ => f64::INFINITY,
            };
            let lo = (0..dim)
                .map(|k| e.center[k] - half(k))
                .map(|v| if v.is_nan() { f64::NEG_INFINITY } else { v });
            let hi =
                (0..dim).map(|k| e.center[k] + half(k)).map(|v| if v.is_nan() { f64::INFINITY } else { v });
            (lo.collect(), hi.collect())
        })
        .collect();
    // Sweep along the axis where the centres spread most, so that few boxes share a slab.
    let spread = |k: usize| {
        let (lo, hi) = es.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), e| {
            (lo.min(e.center[k]), hi.max(e.center[k]))
        });
        hi - lo
    };
    let axis = (0..dim).max_by(|&a, &b| spread(a).total_cmp(&spread(b))).unwrap_or(0);
    let mut order: Vec<usize> = (0..es.len()).collect();
    order.sort_by(|&a, &b| boxes[a].0[axis].total_cmp(&boxes[b].0[axis]));
    let meet = |a: usize, b: usize| {
        (0..dim).all(|k| boxes[a].0[k] <= boxes[b].1[k] && boxes[b].0[k] <= boxes[a].1[k])
    };
    let mut pairs = Vec::new();
    for (p, &a) in order.iter().enumerate() {
        for &b in &order[p + 1..] {
            if boxes[b].0[axis] > boxes[a].1[axis] {
                break;
            }
            if meet(a, b) {
                pairs.push((a.min(b), a.max(b)));
            }
        }
    }
    pairs.sort_unstable();
    pairs
}
