//! The exact predicates against dense sampling.

use nalgebra::{DMatrix, DVector};
use navfield::geometry::{Ellipsoid, contact_value, disjoint, first_overlap, max_distance_from, near_pairs};

use crate::common::Draws;

fn ellipse(center: [f64; 2], axes: [f64; 2], angle: f64) -> Ellipsoid {
    let (s, c) = angle.sin_cos();
    let rot = DMatrix::from_row_slice(2, 2, &[c, s, -s, c]);
    let scale = DMatrix::from_diagonal(&DVector::from_vec(vec![
        1.0 / (axes[0] * axes[0]),
        1.0 / (axes[1] * axes[1]),
    ]));
    Ellipsoid::new(DVector::from_vec(center.to_vec()), rot.transpose() * scale * rot)
}

/// `n` points on the boundary of `e`, as offsets from its centre: `L u` with `L = M^(-1/2)`.
fn boundary(e: &Ellipsoid, n: usize) -> Vec<[f64; 2]> {
    let eig = e.shape.clone().symmetric_eigen();
    let l = &eig.eigenvectors
        * DMatrix::from_diagonal(&eig.eigenvalues.map(|v| 1.0 / v.sqrt()))
        * eig.eigenvectors.transpose();
    (0..n)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / n as f64;
            [l[(0, 0)] * t.cos() + l[(0, 1)] * t.sin(), l[(1, 0)] * t.cos() + l[(1, 1)] * t.sin()]
        })
        .collect()
}

/// `(x - c)^T M (x - c)`: at most 1 inside the ellipse.
fn level(e: &Ellipsoid, x: [f64; 2]) -> f64 {
    let d = [x[0] - e.center[0], x[1] - e.center[1]];
    let m = &e.shape;
    d[0] * (m[(0, 0)] * d[0] + m[(0, 1)] * d[1]) + d[1] * (m[(1, 0)] * d[0] + m[(1, 1)] * d[1])
}

struct Sampled {
    e: Ellipsoid,
    pts: Vec<[f64; 2]>,
}

impl Sampled {
    fn new(e: Ellipsoid, n: usize) -> Self {
        let pts = boundary(&e, n);
        Sampled { e, pts }
    }
    fn at(&self, c: [f64; 2]) -> Sampled {
        Sampled {
            e: Ellipsoid::new(DVector::from_vec(c.to_vec()), self.e.shape.clone()),
            pts: self.pts.clone(),
        }
    }
    fn hits(&self, other: &Ellipsoid) -> bool {
        self.pts.iter().any(|p| level(other, [self.e.center[0] + p[0], self.e.center[1] + p[1]]) <= 1.0)
    }
    fn center(&self) -> [f64; 2] {
        [self.e.center[0], self.e.center[1]]
    }
}

/// Overlap by sampling boundary points of each ellipse (and containment of centres).
fn sampled_overlap(a: &Sampled, b: &Sampled) -> bool {
    level(&b.e, a.center()) <= 1.0 || level(&a.e, b.center()) <= 1.0 || a.hits(&b.e) || b.hits(&a.e)
}

fn max_sampled_distance(e: &Ellipsoid, p: &DVector<f64>) -> f64 {
    boundary(e, 100_000)
        .iter()
        .map(|q| ((e.center[0] + q[0] - p[0]).powi(2) + (e.center[1] + q[1] - p[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

fn random_ellipse(rng: &mut Draws, center: [f64; 2], thin: bool) -> Ellipsoid {
    let long = rng.uniform(0.5, 4.0);
    let short = if thin { long * rng.uniform(0.005, 0.05) } else { long * rng.uniform(0.1, 1.0) };
    ellipse(center, [long, short], rng.uniform(-3.2, 3.2))
}

#[test]
fn perram_wertheim_agrees_with_dense_sampling_on_1000_pairs() {
    let mut rng = Draws::new(1);
    const DENSE: usize = 20_000;
    let mut coarse_misses = 0;
    let mut near_touching = 0;
    for case in 0..1000 {
        let thin = case % 2 == 0;
        let a = random_ellipse(&mut rng, [0.0, 0.0], thin);
        let b0 = random_ellipse(&mut rng, [0.0, 0.0], thin || case % 3 == 0);
        let angle = rng.uniform(0.0, std::f64::consts::TAU);
        let dir = [angle.cos(), angle.sin()];
        let (a_dense, b_dense) = (Sampled::new(a.clone(), DENSE), Sampled::new(b0.clone(), DENSE));
        let near = case % 4 < 2;
        let s = if near {
            // Near touching: the contact distance by bisection on the dense sampling, then a
            // relative offset of 1e-3 to either side.
            let (mut lo, mut hi) = (0.0, 10.0);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if sampled_overlap(&a_dense, &b_dense.at([mid * dir[0], mid * dir[1]])) {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            near_touching += 1;
            hi * if case % 2 == 0 { 1.0 + 1e-3 } else { 1.0 - 1e-3 }
        } else {
            rng.uniform(0.0, 8.0)
        };
        let c = [s * dir[0], s * dir[1]];
        let b = b_dense.at(c);
        let truth = !sampled_overlap(&a_dense, &b);
        assert_eq!(disjoint(&a, &b.e), truth, "case {case}: contact value {}", contact_value(&a, &b.e));
        assert_eq!(disjoint(&b.e, &a), truth, "case {case}: not symmetric");
        let coarse = !sampled_overlap(&Sampled::new(a.clone(), 16), &Sampled::new(b0.clone(), 16).at(c));
        if near && coarse != truth {
            coarse_misses += 1;
        }
    }
    // The near-touching pairs are hard: 16 boundary samples get many of them wrong.
    assert!(
        coarse_misses > near_touching / 10,
        "coarse sampling missed only {coarse_misses} of {near_touching}"
    );
}

#[test]
fn spheres_touch_exactly_at_the_sum_of_radii() {
    for (r1, r2) in [(1.0, 2.0), (3.0, 0.25)] {
        let sphere = |c: f64, r: f64| {
            Ellipsoid::new(DVector::from_vec(vec![c, 0.0, 0.0]), DMatrix::identity(3, 3) / (r * r))
        };
        let gap = r1 + r2;
        assert!(disjoint(&sphere(0.0, r1), &sphere(gap * (1.0 + 1e-9), r2)));
        assert!(!disjoint(&sphere(0.0, r1), &sphere(gap * (1.0 - 1e-9), r2)));
    }
}

#[test]
fn max_distance_from_a_point_agrees_with_sampling() {
    let mut rng = Draws::new(2);
    for case in 0..300 {
        let c = [rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)];
        let e = random_ellipse(&mut rng, c, case % 2 == 0);
        let p = DVector::from_vec(vec![rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)]);
        let sampled = max_sampled_distance(&e, &p);
        let exact = max_distance_from(&e, &p);
        assert!(
            exact >= sampled - 1e-12 && exact - sampled < 1e-6 * exact,
            "case {case}: {exact} vs {sampled}"
        );
    }
    // The hard case of the secular equation: the point on the long axis's perpendicular.
    let e = ellipse([0.0, 0.0], [3.0, 1.0], 0.0);
    let p = DVector::from_vec(vec![0.0, 0.5]);
    let (d, sampled) = (max_distance_from(&e, &p), max_sampled_distance(&e, &p));
    assert!((d - sampled).abs() < 1e-6, "{d} vs {sampled}");
}

/// A random ellipsoid in `dim` dimensions centred at `c`, semi-axes from `axes` (sometimes
/// thin), randomly rotated.
fn random_ellipsoid(rng: &mut Draws, c: &[f64], thin: bool) -> Ellipsoid {
    let dim = c.len();
    let long = rng.uniform(0.3, 2.0);
    let axes: Vec<f64> = (0..dim)
        .map(|_| if thin { long * rng.uniform(0.001, 0.05) } else { long * rng.uniform(0.2, 1.0) })
        .collect();
    // A random orthonormal basis: QR of a random matrix.
    let q = DMatrix::from_fn(dim, dim, |_, _| rng.uniform(-1.0, 1.0)).qr().q();
    let scale = DMatrix::from_diagonal(&DVector::from_iterator(dim, axes.iter().map(|a| 1.0 / (a * a))));
    let shape = &q * scale * q.transpose();
    Ellipsoid::new(DVector::from_column_slice(c), (&shape + shape.transpose()) * 0.5)
}

/// `b` moved along `dir` from `a`'s centre to where the two touch, then by a relative
/// `offset` (positive: apart).
fn touching(a: &Ellipsoid, b: &Ellipsoid, dir: &DVector<f64>, offset: f64) -> Ellipsoid {
    let at = |s: f64| Ellipsoid::new(&a.center + dir * s, b.shape.clone());
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if contact_value(a, &at(mid)) <= 1.0 { lo = mid } else { hi = mid }
    }
    at(hi * (1.0 + offset))
}

/// The all-pairs loop that validation ran before the broad phase.
fn first_overlap_all_pairs(es: &[Ellipsoid]) -> Option<(usize, usize)> {
    for i in 0..es.len() {
        for j in i + 1..es.len() {
            let c = contact_value(&es[i], &es[j]);
            if c.is_nan() || c <= 1.0 {
                return Some((i, j));
            }
        }
    }
    None
}

#[test]
fn the_broad_phase_finds_the_same_first_overlap_as_all_pairs() {
    let mut rng = Draws::new(3);
    let (mut with_overlap, mut without, mut near_cases) = (0, 0, 0);
    for world in 0..300 {
        let dim = 2 + world / 2 % 2;
        let n = 10 + world % 40;
        // Half the worlds sparse, with near-touching pairs only on the disjoint side, so that
        // many worlds have no overlap; the other half dense.
        let sparse = world % 2 == 0;
        let spacing = if sparse { rng.uniform(8.0, 20.0) } else { rng.uniform(2.0, 8.0) };
        let side = spacing * (n as f64).powf(1.0 / dim as f64);
        let mut es: Vec<Ellipsoid> = Vec::new();
        for k in 0..n {
            let thin = (world + k) % 5 == 0;
            if k > 0 && (world + k) % 4 == 0 {
                // Near touching an earlier one, on either side of contact by 1e-7.
                let j = (rng.uniform(0.0, k as f64) as usize).min(k - 1);
                let dir = DVector::from_fn(dim, |_, _| rng.uniform(-1.0, 1.0)).normalize();
                let b = random_ellipsoid(&mut rng, &vec![0.0; dim], thin);
                let offset = if sparse || (world + k) % 8 == 0 { 1e-7 } else { -1e-7 };
                es.push(touching(&es[j], &b, &dir, offset));
                near_cases += 1;
            } else {
                let c: Vec<f64> = (0..dim).map(|_| rng.uniform(0.0, side)).collect();
                es.push(random_ellipsoid(&mut rng, &c, thin));
            }
        }
        let truth = first_overlap_all_pairs(&es);
        let found = first_overlap(&es).map(|(i, j, _)| (i, j));
        assert_eq!(found, truth, "world {world}");
        // Every pair that is not disjoint is among the broad phase's near pairs.
        let near = near_pairs(&es);
        for i in 0..n {
            for j in i + 1..n {
                if !disjoint(&es[i], &es[j]) {
                    assert!(near.binary_search(&(i, j)).is_ok(), "world {world}: pair ({i}, {j}) missed");
                }
            }
        }
        if truth.is_some() { with_overlap += 1 } else { without += 1 }
    }
    // Both verdicts occur often enough for the comparison to mean something.
    assert!(with_overlap > 50 && without > 30, "{with_overlap} worlds overlap, {without} do not");
    assert!(near_cases > 1000, "{near_cases}");
}

#[test]
fn the_broad_phase_pairs_boxes_that_meet_and_no_others() {
    // Unit circles on a line, 2.5 apart: only neighbours' boxes could meet, and they do not;
    // at 1.9 apart every neighbour pair is near (and overlaps).
    for (gap, expected) in [(2.5, 0), (1.9, 9)] {
        let es: Vec<Ellipsoid> = (0..10)
            .map(|i| Ellipsoid::new(DVector::from_vec(vec![i as f64 * gap, 0.0]), DMatrix::identity(2, 2)))
            .collect();
        let near = near_pairs(&es);
        assert_eq!(near.len(), expected, "{near:?}");
        assert!(near.iter().all(|&(i, j)| j == i + 1));
    }
    assert!(near_pairs(&[]).is_empty() && first_overlap(&[]).is_none());
}
