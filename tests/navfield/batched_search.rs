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
    // 80 searches: seed 2028, m = 7, trials 0..8, both fields, k = 2, 5, 10, 20, 50; each the
    // best of 3 (of 1 on the backends).
    let (mut serial, mut batched, mut on_cpu, mut on_gpu) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let cpu = CpuBackend::default();
    let gpu = crate::gpu::gpu();
    for t in 0..8u32 {
        let world = paper_world(2028, 7, t).unwrap().world;
        for kind in [navfield::FieldKind::Navigation, navfield::FieldKind::Corrected] {
            for k in [2.0, 5.0, 10.0, 20.0, 50.0] {
                let field = Field::new(kind, (kind == navfield::FieldKind::Corrected).then_some(true), k);
                let options = SearchOptions::for_dim(2);
                let best = |f: &dyn Fn() -> EquilibriumSet| {
                    (0..3).map(|_| f().wall_seconds * 1e3).fold(f64::INFINITY, f64::min)
                };
                serial.push(best(&|| find_equilibria_serial(&world, &field, &options).unwrap()));
                batched.push(best(&|| find_equilibria(&world, &field, &options).unwrap()));
                on_cpu.push(find_equilibria_on(&world, &field, &options, &cpu).unwrap().wall_seconds * 1e3);
                if let Some(gpu) = &gpu {
                    on_gpu
                        .push(find_equilibria_on(&world, &field, &options, gpu).unwrap().wall_seconds * 1e3);
                }
            }
        }
    }
    let gpu_name = gpu.map_or("gpu: none".to_string(), |g| format!("on {}", g.name()));
    let runs = [
        ("one at a time", serial),
        ("batched", batched),
        ("on the cpu backend", on_cpu),
        (&gpu_name, on_gpu),
    ];
    for (name, mut v) in runs.into_iter().filter(|(_, v)| !v.is_empty()) {
        v.sort_by(f64::total_cmp);
        println!(
            "m = 7, 80 searches, {name}: min {:.1} ms, median {:.1} ms, max {:.1} ms",
            v[0],
            v[v.len() / 2],
            v[v.len() - 1]
        );
    }
    let mut others: Vec<World> = (2..7u32).map(|m| paper_world(2028, m, 0).unwrap().world).collect();
    others.extend(worlds().into_iter().filter(|w| w.dim == 3));
    for world in others {
        let field = Field::new(navfield::FieldKind::Navigation, None, 6.0);
        let options = SearchOptions::for_dim(world.dim);
        let time = |f: &dyn Fn() -> EquilibriumSet| {
            let mut v: Vec<f64> = (0..5).map(|_| f().wall_seconds * 1e3).collect();
            v.sort_by(f64::total_cmp);
            v[2]
        };
        let s = time(&|| find_equilibria_serial(&world, &field, &options).unwrap());
        let b = time(&|| find_equilibria(&world, &field, &options).unwrap());
        println!(
            "{}-D m = {} navigation k = 6: one at a time {s:.1} ms, batched {b:.1} ms (medians of 5)",
            world.dim,
            world.obstacles.len()
        );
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

/// shaders/jacobian.wgsl's module parses and validates with naga in both precisions, with
/// its one entry point.
#[test]
fn the_jacobian_module_validates() {
    use naga::valid::Capabilities;
    use navfield::Precision;
    for p in [Precision::F32, Precision::F64] {
        let source = navfield::shaders::jacobian_module(p);
        let module =
            naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        let caps = match p {
            Precision::F32 => Capabilities::default(),
            Precision::F64 => Capabilities::default() | Capabilities::FLOAT64 | Capabilities::SHADER_INT64,
        };
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
        let entries: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(entries, ["jacobian"]);
    }
}

/// The largest error of the GPU's `h` and `grad h` against the f64 reference at `points`,
/// each relative to its own scale: `h`'s the larger of `|h|` and the attraction's size
/// (`h` is a difference of attraction and repulsion, which cancel near an equilibrium),
/// `grad h`'s its largest entry.
#[cfg(feature = "gpu")]
fn gpu_errors(world: &World, field: &Field, gpu: &dyn Backend, points: &[[f64; 3]]) -> (f64, f64) {
    let scene = Scene::from_world(world);
    let got = gpu.h_jacobian(&scene, field, points).unwrap();
    let (mut eh, mut ej) = (0.0f64, 0.0f64);
    for (p, g) in points.iter().zip(&got) {
        let want = scalar(p, &scene, field).expect("a free point");
        let (h, j) = g.expect("the GPU says the free point is free");
        let n = world.dim;
        let dx: Vec<f64> = (0..n).map(|d| p[d] - world.target[d]).collect();
        let attraction = (0..n)
            .map(|i| {
                let a = match field.kind {
                    navfield::FieldKind::Navigation => {
                        2.0 * (0..n).map(|k| world.q[(i, k)] * dx[k]).sum::<f64>()
                    }
                    navfield::FieldKind::Corrected => dx[i],
                };
                a * a
            })
            .sum::<f64>()
            .sqrt();
        let hs = (0..n).map(|i| want.0[i] * want.0[i]).sum::<f64>().sqrt().max(attraction);
        let js = (0..n)
            .flat_map(|i| (0..n).map(move |k| (i, k)))
            .map(|(i, k)| want.1[i][k].abs())
            .fold(0.0, f64::max);
        for i in 0..n {
            eh = eh.max((h[i] - want.0[i]).abs() / hs);
            for (got, w) in j[i].iter().zip(&want.1[i]).take(n) {
                ej = ej.max((got - w).abs() / js);
            }
        }
    }
    (eh, ej)
}

/// The GPU kernel's `h` and `grad h` against the f64 reference at random free points of
/// generated worlds (2-D and 3-D, both fields, with and without the outer barrier), and
/// `None` at points outside the free space.
#[cfg(feature = "gpu")]
#[test]
fn gpu_h_jacobian_matches_the_f64_reference() {
    let Some(gpu) = crate::gpu::gpu() else { return };
    gpu_h_jacobian_against_f64(&gpu);
    // The f64 kernel, where the adapter has SHADER_F64.
    match navfield::engine::gpu::GpuBackend::with_precision(navfield::Precision::F64) {
        Ok(g) => gpu_h_jacobian_against_f64(&g),
        Err(e) => eprintln!("note: no f64 GPU kernel to test: {e}"),
    }
}

#[cfg(feature = "gpu")]
fn gpu_h_jacobian_against_f64(gpu: &navfield::engine::gpu::GpuBackend) {
    let mut rng = Draws::new(2803);
    let (mut worst_h, mut worst_j) = (0.0f64, 0.0f64);
    for world in worlds() {
        let scene = Scene::from_world(&world);
        let free: Vec<[f64; 3]> = (0..300).map(|_| to3(&free_point(&world, &mut rng, 1e-2))).collect();
        let any = points(&world, &mut rng, 100);
        for k in [2.0, 12.0] {
            for field in all_fields(k) {
                let (eh, ej) = gpu_errors(&world, &field, gpu, &free);
                eprintln!(
                    "{}-D m = {} {field:?}: h {eh:.2e}, grad h {ej:.2e}",
                    world.dim,
                    world.obstacles.len()
                );
                worst_h = worst_h.max(eh);
                worst_j = worst_j.max(ej);
                let got = gpu.h_jacobian(&scene, &field, &any).unwrap();
                let want: Vec<HJacobian> = any.iter().map(|p| scalar(p, &scene, &field)).collect();
                let mismatched = got.iter().zip(&want).filter(|(g, w)| g.is_some() != w.is_some()).count();
                // f32 may tell a point within rounding of a barrier either way.
                assert!(
                    mismatched <= any.len() / 100,
                    "{mismatched} of {} free-space verdicts differ",
                    any.len()
                );
            }
        }
    }
    eprintln!("worst: h {worst_h:.2e}, grad h {worst_j:.2e} ({})", gpu.name());
    let tol = match gpu.precision() {
        navfield::Precision::F32 => 1e-3,
        navfield::Precision::F64 => 1e-9,
    };
    assert!(worst_h < tol && worst_j < tol, "h {worst_h:.2e}, grad h {worst_j:.2e}");
}

/// The search on the GPU (f32 Levenberg–Marquardt, then `newton`'s f64 polish) finds the
/// f64 search's equilibria, to 1e-9 of the workspace radius, with the same types.
#[cfg(feature = "gpu")]
#[test]
fn gpu_search_finds_the_f64_search_equilibria() {
    let Some(gpu) = crate::gpu::gpu() else { return };
    let mut compared = 0;
    for world in worlds().into_iter().take(4) {
        for field in all_fields(8.0) {
            let options = SearchOptions::for_dim(world.dim);
            let want = find_equilibria(&world, &field, &options).unwrap();
            let got = find_equilibria_on(&world, &field, &options, &gpu).unwrap();
            let what = format!("{}-D m = {} {field:?}", world.dim, world.obstacles.len());
            assert_eq!(got.equilibria.len(), want.equilibria.len(), "{what}");
            for (a, b) in got.equilibria.iter().zip(&want.equilibria) {
                let d = (0..3).map(|i| (a.position[i] - b.position[i]).powi(2)).sum::<f64>().sqrt();
                assert!(d < 1e-9 * world.radius0.max(1.0), "{what}: {:?} vs {:?}", a.position, b.position);
                assert_eq!((a.kind, a.unstable, a.target), (b.kind, b.unstable, b.target), "{what}");
            }
            assert_eq!(got.check.holds(), want.check.holds(), "{what}");
            compared += want.equilibria.len();
        }
    }
    assert!(compared > 20);
}
