//! The factored f64 fields against the paper's formulas.

use nalgebra::DVector;
use navfield::field::{
    ScaledProduct, beta_i, eps_over_p, field_h, log_phi, normalized_step, pair_reciprocal, scaled_mul,
};
use navfield::{Field, FieldKind, Scene};

use crate::common::{Draws, all_fields, direct_field, free_point, test_worlds};

fn h_and_p(scene: &Scene, field: &Field, x: &DVector<f64>) -> (DVector<f64>, ScaledProduct) {
    match x.len() {
        2 => {
            let (h, p) = field_h::<2>(&[x[0], x[1]], scene, field);
            (DVector::from_column_slice(&h), p)
        }
        _ => {
            let (h, p) = field_h::<3>(&[x[0], x[1], x[2]], scene, field);
            (DVector::from_column_slice(&h), p)
        }
    }
}

fn value(p: ScaledProduct) -> f64 {
    p.mantissa * 2f64.powi(p.exponent)
}

fn log_phi_at(scene: &Scene, field: &Field, x: &DVector<f64>) -> f64 {
    match x.len() {
        2 => log_phi::<2>(&[x[0], x[1]], scene, field),
        _ => log_phi::<3>(&[x[0], x[1], x[2]], scene, field),
    }
}

#[test]
fn the_factored_form_equals_the_direct_product_form() {
    let mut rng = Draws::new(5);
    let mut checked = 0;
    for world in test_worlds() {
        let scene = Scene::from_world(&world);
        for field in all_fields(rng.uniform(2.0, 60.0)) {
            for _ in 0..500 {
                let x = free_point(&world, &mut rng, 0.0);
                let g = direct_field(&world, &field, &x);
                let (h, inv_p) = h_and_p(&scene, &field, &x);
                let g_factored = h / value(inv_p);
                let err = (&g_factored - &g).norm() / g.norm();
                assert!(err < 1e-11, "{:?} at {x}: relative error {err}", field);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 5 * 4 * 500);
}

#[test]
fn the_normalized_step_equals_the_papers_formula() {
    let mut rng = Draws::new(6);
    for world in test_worlds() {
        let scene = Scene::from_world(&world);
        for field in all_fields(20.0) {
            for _ in 0..300 {
                let x = free_point(&world, &mut rng, 0.0);
                let (eta, eps) = (0.01, 10f64.powf(rng.uniform(-6.0, 1.0)));
                let g = direct_field(&world, &field, &x);
                let paper = &x + &g * (eta / (g.norm() + eps));
                let (h, inv_p) = h_and_p(&scene, &field, &x);
                let ours: Vec<f64> = match x.len() {
                    2 => normalized_step::<2>(&[x[0], x[1]], &[h[0], h[1]], eps_over_p(eps, inv_p), eta)
                        .to_vec(),
                    _ => normalized_step::<3>(
                        &[x[0], x[1], x[2]],
                        &[h[0], h[1], h[2]],
                        eps_over_p(eps, inv_p),
                        eta,
                    )
                    .to_vec(),
                };
                let step_err = (DVector::from_vec(ours) - &paper).norm() / eta;
                assert!(step_err < 1e-11, "{field:?}: step differs by {step_err} of eta");
            }
        }
    }
}

#[test]
fn the_navigation_field_is_parallel_to_minus_grad_phi() {
    let mut rng = Draws::new(7);
    for world in test_worlds() {
        let scene = Scene::from_world(&world);
        for outer in [true, false] {
            let field = Field::new(FieldKind::Navigation, Some(outer), rng.uniform(2.0, 30.0));
            for _ in 0..200 {
                let x = free_point(&world, &mut rng, 0.5);
                let (h, _) = h_and_p(&scene, &field, &x);
                let delta = 1e-6;
                let grad = DVector::from_fn(world.dim, |d, _| {
                    let mut xp = x.clone();
                    let mut xm = x.clone();
                    xp[d] += delta;
                    xm[d] -= delta;
                    (log_phi_at(&scene, &field, &xp) - log_phi_at(&scene, &field, &xm)) / (2.0 * delta)
                });
                let cos = -h.dot(&grad) / (h.norm() * grad.norm());
                assert!(cos > 1.0 - 1e-6, "{field:?} at {x}: cos = {cos}");
            }
        }
    }
}

#[test]
fn log_phi_matches_the_direct_formula_where_it_is_finite() {
    let world = navfield::input::load_world(std::path::Path::new("worlds/spheres.toml")).unwrap();
    let scene = Scene::from_world(&world);
    let mut rng = Draws::new(8);
    for k in [1.0, 4.0, 10.0] {
        let field = Field::new(FieldKind::Navigation, None, k);
        for _ in 0..200 {
            let x = free_point(&world, &mut rng, 0.0);
            let d = &x - &world.target;
            let f0 = d.dot(&(&world.q * &d));
            let b: f64 = world.obstacles.iter().map(|o| o.beta(&x)).product::<f64>() * world.beta0(&x);
            let phi = f0 / (f0.powf(k) + b).powf(1.0 / k);
            let ours = log_phi_at(&scene, &field, &x);
            assert!((ours - phi.ln()).abs() < 1e-10, "k {k}: {ours} vs {}", phi.ln());
        }
    }
}

#[test]
fn the_scaled_product_neither_overflows_nor_underflows() {
    // 400 factors of 1e10 (or 1e-10) overflow (underflow) f64 as a plain product; the scaled
    // one stays exact, with its mantissa in [1, 2).
    for (factor, saturated) in [(1e10, f64::INFINITY), (1e-10, 0.0)] {
        let mut p = ScaledProduct::ONE;
        for _ in 0..400 {
            p = scaled_mul(p, factor);
            assert!((1.0..2.0).contains(&p.mantissa), "{p:?}");
        }
        let log2 = p.mantissa.log2() + p.exponent as f64;
        assert!((log2 - 400.0 * factor.log2()).abs() < 1e-9, "{log2}");
        // `eps / P` from `1/P`: infinite where P is 1e-4000, 0 where it is 1e4000.
        assert_eq!(eps_over_p(1e-4, p), saturated);
    }
    // Where the plain product is finite, eps / P agrees with it, subnormal results included.
    for factors in [&[3e5, 2e-7, 8e30, 1e-40, 5e12][..], &[1e-150, 1e-150, 1e-3][..], &[1e150, 1e157][..]] {
        let mut inv_p = ScaledProduct::ONE;
        let mut plain = 1.0f64;
        for &f in factors {
            inv_p = scaled_mul(inv_p, 1.0 / f);
            plain *= f;
        }
        let (ours, direct) = (eps_over_p(1e-4, inv_p), 1e-4 / plain);
        assert!(
            (ours - direct).abs() <= 1e-14 * direct.abs() + 1e-320,
            "{factors:?}: {ours:e} vs {direct:e}"
        );
    }
}

#[test]
fn pairs_out_of_range_divide_factor_by_factor_with_the_same_numbers() {
    // Lengths scaled by s = 2^j scale beta_i by s^2, so pair products leave [2^-200, 2^200]
    // for |j| large; then h' = s h and 1/P' = s^-2m / P, up to rounding.
    let world = navfield::input::load_world(std::path::Path::new("worlds/eight.toml")).unwrap();
    let scene = Scene::from_world(&world);
    let field = Field::new(FieldKind::Corrected, Some(true), 15.0);
    let mut rng = Draws::new(9);
    let mut unpaired = 0;
    for j in [-60i32, 60] {
        let s = 2f64.powi(j);
        let mut scaled = scene.clone();
        scaled.center0 = scene.center0.map(|v| v * s);
        scaled.radius0_sq = scene.radius0_sq * s * s;
        scaled.target = scene.target.map(|v| v * s);
        for ob in &mut scaled.obstacles {
            ob.center = ob.center.map(|v| v * s);
            ob.r2 *= s * s;
        }
        for _ in 0..200 {
            let x = free_point(&world, &mut rng, 0.0);
            let (h, inv_p) = field_h::<2>(&[x[0], x[1]], &scene, &field);
            let (hs, inv_ps) = field_h::<2>(&[x[0] * s, x[1] * s], &scaled, &field);
            let pairs = scaled.obstacles.chunks_exact(2);
            unpaired += pairs
                .filter(|p| {
                    pair_reciprocal(
                        beta_i(&[x[0] * s, x[1] * s], &p[0]),
                        beta_i(&[x[0] * s, x[1] * s], &p[1]),
                    )
                    .is_none()
                })
                .count();
            for d in 0..2 {
                assert!(
                    (hs[d] / s - h[d]).abs() <= 1e-13 * (h[0].abs() + h[1].abs()),
                    "j {j}: {hs:?} vs {h:?}"
                );
            }
            let m = scene.obstacles.len() as i32 + 1;
            let back = ScaledProduct { mantissa: inv_ps.mantissa, exponent: inv_ps.exponent + 2 * m * j };
            assert!((value(back) / value(inv_p) - 1.0).abs() < 1e-13, "j {j}: {back:?} vs {inv_p:?}");
        }
    }
    assert!(unpaired > 1000, "only {unpaired} pairs out of range");
}
