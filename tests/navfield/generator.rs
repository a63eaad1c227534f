//! The random generator: the same worlds as ever, its fast overlap tests held to the exact
//! one, and refusals of an m that does not fit, at once where no world exists.

use navfield::geometry::{Ellipsoid, disjoint};
use navfield::sweep::generator::fit::{Ellipse, Verdict};
use navfield::sweep::generator::max_obstacles;
use navfield::sweep::paper_world;
use navfield::world::{ObstacleSpec, obstacle_from_spec};

use crate::common::{Draws, navfield_bin};

/// FNV-1a over the bits of a world's drawn numbers: obstacle centres and largest semi-axes,
/// lambda, target and start, and -1 for a refused world. Any change in what a draw accepts
/// shifts every later draw, so these numbers decide the whole world.
fn digest(m: u32, seeds: u64, trials: u32) -> (u32, u64) {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut fnv = |v: f64| {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut refused = 0;
    for seed in 0..seeds {
        for trial in 0..trials {
            match paper_world(seed, m, trial) {
                Ok(p) => {
                    for o in &p.world.obstacles {
                        fnv(o.center[0]);
                        fnv(o.center[1]);
                        fnv(o.r);
                    }
                    for v in [p.lambda, p.world.target[0], p.world.target[1], p.start[0], p.start[1]] {
                        fnv(v);
                    }
                }
                Err(_) => {
                    refused += 1;
                    fnv(-1.0);
                }
            }
        }
    }
    (refused, h)
}

/// The worlds of seeds 0..8, trials 0..3 at each m, and which of them are refused, are those
/// of the generator before the fast overlap tests and the world's draw budget (commit
/// 071d4d4, digests recorded from it): up to m = 36, where most trials no longer fit.
#[test]
fn the_generator_draws_the_worlds_it_always_drew() {
    let recorded: [(u32, u32, u64); 9] = [
        (1, 0, 0xdded34d7c0476e73),
        (2, 0, 0x448ae62c492928ba),
        (4, 0, 0xcd7cd19394ca9e0e),
        (7, 0, 0x98abd19c959997ca),
        (12, 0, 0xb63a47cd695adeff),
        (20, 0, 0xfd000ec75227a91a),
        (28, 0, 0x126bab3fb2516e03),
        (33, 5, 0x539b80ac236fabba),
        (36, 16, 0xf3c28f5404e33aee),
    ];
    for (m, refused, hash) in recorded {
        assert_eq!(digest(m, 8, 3), (refused, hash), "m = {m}");
    }
}

fn spec_ellipse(center: [f64; 2], a: f64, b: f64, theta: f64) -> (Ellipse, Ellipsoid) {
    let spec = ObstacleSpec {
        center: center.to_vec(),
        semi_axes: Some(vec![a, b]),
        rotation_deg: Some(theta),
        ..Default::default()
    };
    let exact = obstacle_from_spec(0, &spec, 2).unwrap().ellipsoid();
    (Ellipse::new(center, a, b, theta), exact)
}

/// Every sure verdict agrees with the exact Perram–Wertheim test, for pairs from far apart
/// to deep overlap and for pairs moved to within 1e-8 of touching, at every orientation, with
/// the shapes as a world file's `semi_axes` and `rotation_deg` make them: the fast path never
/// changes a world.
#[test]
fn sure_verdicts_agree_with_the_exact_test() {
    let mut rng = Draws::new(25);
    let mut counts = [0usize; 3];
    let mut check = |a: &(Ellipse, Ellipsoid), b: &(Ellipse, Ellipsoid), what: &str| {
        let truth = disjoint(&a.1, &b.1);
        match a.0.verdict(&b.0) {
            Verdict::Disjoint => {
                counts[0] += 1;
                assert!(truth, "{what}: sure disjoint, the exact test overlaps");
            }
            Verdict::Overlap => {
                counts[1] += 1;
                assert!(!truth, "{what}: sure overlap, the exact test is disjoint");
            }
            Verdict::Unsure => counts[2] += 1,
        }
    };
    for i in 0..3_000 {
        let shape = |rng: &mut Draws| {
            let a = rng.uniform(2.0, 4.0);
            (a, a / rng.uniform(1.0, 10.0f64).sqrt(), rng.uniform(-90.0, 90.0))
        };
        let (a0, b0, t0) = shape(&mut rng);
        let (a1, b1, t1) = shape(&mut rng);
        let dir = rng.uniform(0.0, std::f64::consts::TAU);
        let first = spec_ellipse([0.0, 0.0], a0, b0, t0);
        let at = |s: f64| spec_ellipse([s * dir.cos(), s * dir.sin()], a1, b1, t1);
        let distance = rng.uniform(0.0, 10.0);
        check(&first, &at(distance), &format!("pair {i}"));
        // The distance at which they touch, by bisection on the exact test, then pairs just
        // either side of it.
        let (mut lo, mut hi) = (0.0, 10.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if disjoint(&first.1, &at(mid).1) { hi = mid } else { lo = mid }
        }
        for rel in [-1e-6, -1e-8, 1e-8, 1e-6] {
            check(&first, &at(hi * (1.0 + rel)), &format!("pair {i} at {rel} from touching"));
        }
    }
    // Every verdict occurs, so each branch above was exercised.
    assert!(counts.iter().all(|&c| c > 300), "{counts:?}");
}

/// An m above `max_obstacles()` has no world: it is refused with the area bound, before any
/// draw (a draw's refusal names the item it could not place), by the library and the
/// commands that draw worlds, with one `error:` line and status 2.
#[test]
fn an_m_that_cannot_fit_is_refused_before_any_draw() {
    let max = max_obstacles();
    // (2 R0/2)^2 + 8 (R0/2) (R0/5) + pi (R0/5)^2 over pi (R0/10)^2 / sqrt(R0/2), R0 = 20.
    assert_eq!(max, 193);
    for m in [max + 1, 200, u32::MAX] {
        let e = paper_world(1, m, 0).unwrap_err().to_string();
        assert!(
            e.contains("do not fit") && e.contains("at most 193 fit") && !e.contains("could not place"),
            "{e}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.toml");
    let out = out.to_str().unwrap();
    for args in [
        vec!["random", "--m", "194", "--seed", "1", "--out", out],
        vec!["bench", "--m", "194", "--backend", "cpu"],
        vec!["sweep", "--m", "194", "--trials", "1", "--backend", "cpu", "--out", out],
    ] {
        let o = std::process::Command::new(navfield_bin()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("error: m = 194 obstacles do not fit") && err.lines().count() == 1,
            "{args:?}: {err}"
        );
        assert!(!std::path::Path::new(out).exists());
    }
}

/// An m that could fit but that random placement does not reach is refused by a draw
/// budget, naming the obstacle it could not place.
#[test]
fn an_m_past_the_jam_is_refused_by_the_draw_budget() {
    for (seed, trial) in [(1, 0), (2, 3), (7, 1)] {
        let e = paper_world(seed, 60, trial).unwrap_err().to_string();
        assert!(
            e.starts_with("could not place obstacle ") && e.ends_with("m = 60 obstacles do not fit"),
            "{e}"
        );
    }
}
