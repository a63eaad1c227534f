//! The exact predicates against dense sampling.

use nalgebra::{DMatrix, DVector};
use navfield::geometry::{Ellipsoid, contact_value, disjoint, max_distance_from};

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
