//! The batched equilibrium search (issue 28): the SIMD kernel's `h` and `grad h` against the
//! scalar `h_jacobian`, bit for bit; the batched Levenberg–Marquardt driver against `newton`
//! seed by seed, bit for bit; and the batched search against the one-at-a-time search on
//! generated worlds, 2-D and 3-D, both fields, with and without the outer barrier.

use navfield::engine::simd::{HJacobian, Isa, JacobianLanes};
use navfield::equilibria::{
    EquilibriumSet, SearchOptions, find_equilibria, find_equilibria_on, find_equilibria_serial, newton,
    newton_batch,
};
use navfield::sweep::paper_world;
use navfield::{Backend, CpuBackend, Field, Scene, World};

use crate::common::{Draws, all_fields, free_point, to3};

fn isas() -> Vec<Isa> {
    [Isa::Avx512, Isa::Avx2, Isa::Baseline].into_iter().filter(|i| i.available()).collect()
}

/// Generated 2-D worlds of 2, 4 and 7 obstacles and the shipped 3-D worlds.
fn worlds() -> Vec<World> {
    let mut v: Vec<World> =
        [(2u32, 0u32), (4, 1), (7, 2)].iter().map(|&(m, t)| paper_world(28, m, t).unwrap().world).collect();
    for f in ["worlds/ellipsoids3d.toml", "worlds/spheres.toml"] {
        v.push(navfield::input::load_world(std::path::Path::new(f)).unwrap());
    }
    v
}

/// Points over the workspace's bounding box (some outside the free space), uniform free
/// points, and free points close to the barriers.
fn points(world: &World, rng: &mut Draws, n: usize) -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for _ in 0..n {
        let mut p = [0.0; 3];
        for (d, c) in p.iter_mut().enumerate().take(world.dim) {
            *c = rng.uniform(world.center0[d] - 1.1 * world.radius0, world.center0[d] + 1.1 * world.radius0);
        }
        v.push(p);
        v.push(to3(&free_point(world, rng, 0.0)));
        v.push(to3(&free_point(world, rng, 1e-3)));
    }
    v
}

fn scalar(p: &[f64; 3], scene: &Scene, field: &Field) -> HJacobian {
    navfield::engine::simd::jacobian::scalar(p, scene, field)
}

fn bits(v: &HJacobian) -> Option<Vec<u64>> {
    v.map(|(h, j)| h.iter().chain(j.iter().flatten()).map(|x| x.to_bits()).collect())
}

#[test]
fn simd_h_jacobian_is_the_scalar_one_bit_for_bit() {
    let mut rng = Draws::new(2801);
    let mut compared = 0;
    let mut outside = 0;
    for world in worlds() {
        let scene = Scene::from_world(&world);
        let pts = points(&world, &mut rng, 150);
        for k in [2.0, 7.5, 40.0] {
            for field in all_fields(k) {
                let want: Vec<HJacobian> = pts.iter().map(|p| scalar(p, &scene, &field)).collect();
                for isa in isas() {
                    let lanes = JacobianLanes::new(&scene, &field, isa).unwrap();
                    let mut got = Vec::new();
                    // An odd count leaves the last vector of lanes part full.
                    lanes.h_jacobian(&pts[..pts.len() - 5], &mut got);
                    assert_eq!(got.len(), pts.len() - 5);
                    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                        assert_eq!(bits(g), bits(w), "{isa:?} {field:?} point {:?}", pts[i]);
                    }
                }
                for backend in [CpuBackend::default(), CpuBackend::reference(), CpuBackend::with_threads(1)] {
                    let got = backend.h_jacobian(&scene, &field, &pts).unwrap();
                    assert_eq!(
                        got.iter().map(bits).collect::<Vec<_>>(),
                        want.iter().map(bits).collect::<Vec<_>>()
                    );
                }
                compared += want.len();
                outside += want.iter().filter(|w| w.is_none()).count();
            }
        }
    }
    // Both kinds of point were compared.
    assert!(outside > compared / 20 && outside < compared / 2, "{outside} of {compared} outside");
}

#[test]
fn batched_newton_is_newton_seed_by_seed_bit_for_bit() {
    let mut rng = Draws::new(2802);
    for world in worlds() {
        let scene = Scene::from_world(&world);
        let seeds: Vec<Vec<f64>> =
            points(&world, &mut rng, 100).iter().map(|p| p[..world.dim].to_vec()).collect();
        for field in all_fields(6.0) {
            let batched = newton_batch(&seeds, &scene, &field).unwrap();
            let converged = batched.iter().filter(|z| z.is_some()).count();
            assert!(converged > seeds.len() / 4, "{converged} of {} seeds converged", seeds.len());
            for (x, z) in seeds.iter().zip(&batched) {
                let want = newton(x, &scene, &field);
                let b = |v: &Option<Vec<f64>>| {
                    v.as_ref().map(|z| z.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                };
                assert_eq!(b(z), b(&want), "{field:?} seed {x:?}");
            }
        }
    }
}

/// The equilibria of two searches: positions bit for bit, types, and the count.
fn assert_same(a: &EquilibriumSet, b: &EquilibriumSet, what: &str) {
    assert_eq!(a.equilibria.len(), b.equilibria.len(), "{what}");
    for (p, q) in a.equilibria.iter().zip(&b.equilibria) {
        assert_eq!(p.position.map(f64::to_bits), q.position.map(f64::to_bits), "{what}");
        assert_eq!((p.kind, p.unstable, p.target), (q.kind, q.unstable, q.target), "{what}");
    }
    assert_eq!(a.converged, b.converged, "{what}");
    assert_eq!(a.seeds, b.seeds, "{what}");
    assert_eq!((a.check.signed_count, a.check.expected), (b.check.signed_count, b.check.expected), "{what}");
}

#[test]
fn batched_search_finds_the_one_at_a_time_search_equilibria() {
    let mut holds = 0;
    let mut spurious = 0;
    for world in worlds() {
        for k in [3.0, 12.0] {
            for field in all_fields(k) {
                let options = SearchOptions::for_dim(world.dim);
                let serial = find_equilibria_serial(&world, &field, &options).unwrap();
                let batched = find_equilibria(&world, &field, &options).unwrap();
                let what = format!("{}-D, m = {}, {field:?}", world.dim, world.obstacles.len());
                assert_same(&batched, &serial, &what);
                let on_reference =
                    find_equilibria_on(&world, &field, &options, &CpuBackend::reference()).unwrap();
                assert_same(&on_reference, &serial, &what);
                holds += usize::from(serial.check.holds() == Some(true));
                spurious += serial.equilibria.iter().filter(|e| e.kind.is_stable() && !e.target).count();
            }
        }
    }
    // Poincaré–Hopf held in most searches with the outer barrier, and some found spurious
    // minima: the comparison covered more than the target alone.
    assert!(holds >= 15, "the identity held in {holds} searches");
    assert!(spurious > 0);
}

/// Wall time of the batched and the one-at-a-time search on m = 7 paper worlds (print only):
/// `cargo test --release --test navfield -- batched_search::timing --ignored --nocapture`.
#[test]
#[ignore]
fn timing_on_paper_worlds() {
    let mut rows = Vec::new();
    for t in 0..6u32 {
        let world = paper_world(2028, 7, t).unwrap().world;
        for field in [
            Field::new(navfield::FieldKind::Navigation, None, 10.0),
            Field::new(navfield::FieldKind::Corrected, Some(true), 10.0),
        ] {
            let options = SearchOptions::for_dim(2);
            let time = |f: &dyn Fn() -> EquilibriumSet| {
                let mut v: Vec<f64> = (0..5).map(|_| f().wall_seconds * 1e3).collect();
                v.sort_by(f64::total_cmp);
                v[2]
            };
            let serial = time(&|| find_equilibria_serial(&world, &field, &options).unwrap());
            let batched = time(&|| find_equilibria(&world, &field, &options).unwrap());
            rows.push((t, field.kind.name(), serial, batched));
        }
    }
    for (t, kind, s, b) in rows {
        println!("m = 7 trial {t} {kind}: one at a time {s:.1} ms, batched {b:.1} ms (medians of 5)");
    }
}

/// At the ends of k's range (`h` and `grad h` beyond 1e150, scaled by `common_scale`) the
/// batched search still finds the one-at-a-time search's equilibria.
#[test]
fn batched_search_at_extreme_k() {
    let world = paper_world(1, 3, 0).unwrap().world;
    for k in [1e-160, 1e-150, 1e-20, 1e8] {
        for field in all_fields(k) {
            let options = SearchOptions::for_dim(2);
            let serial = find_equilibria_serial(&world, &field, &options).unwrap();
            let batched = find_equilibria(&world, &field, &options).unwrap();
            assert_same(&batched, &serial, &format!("{field:?}"));
        }
    }
}
