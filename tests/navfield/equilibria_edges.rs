//! Equilibria at the edges of f64 and of the free space: a Q of 1e200 and a k of 1e-160,
//! whose Jacobians overflowed the Levenberg–Marquardt normal equations; k below the range
//! rule, refused by every analysis; the saddle a small k puts next to the target; and the
//! saddle in the gap between nearly touching obstacles.

use std::path::Path;

use navfield::continuation::{CriticalK, continue_in_k};
use navfield::equilibria::{EquilibriumSet, Kind, SearchOptions, euler_characteristic, find_equilibria};
use navfield::eval::{evaluate, evaluate_points};
use navfield::sweep::paper_world;
use navfield::{Field, FieldKind, Scene, World};
use navfield_math::run_range::k_problem;

fn world(obstacles: &str, target: [f64; 2], q: f64) -> World {
    World::from_toml(&format!(
        "name = \"edges\"\n[workspace]\ncenter = [0.0, 0.0]\nradius = 20.0\n[potential]\ntarget = [{:?}, {:?}]\nQ = [[{q:?}, 0.0], [0.0, {q:?}]]\n{obstacles}",
        target[0], target[1]
    ))
    .unwrap()
}

fn ellipse(center: [f64; 2], axes: [f64; 2], theta: f64) -> String {
    format!(
        "[[obstacles]]\ncenter = [{:?}, {:?}]\nsemi_axes = [{:?}, {:?}]\nrotation_deg = {theta:?}\n",
        center[0], center[1], axes[0], axes[1]
    )
}

fn flat(q: f64) -> World {
    world(&ellipse([0.0, -6.0], [6.0, 1.5], 0.0), [0.0, 0.0], q)
}

fn search(world: &World, field: &Field) -> EquilibriumSet {
    find_equilibria(world, field, &SearchOptions::for_dim(world.dim)).unwrap()
}

/// Each equilibrium is a zero of `h` (Newton's last step, `|grad h^-1 h|`, below 1e-9 of the
/// workspace), the target is the first, and the signed count is the Euler characteristic.
fn assert_complete(world: &World, set: &EquilibriumSet, what: &str) {
    let scene = Scene::from_world(world);
    assert!(set.equilibria[0].target && set.equilibria[0].kind == Kind::StableNode, "{what}");
    assert_eq!(set.equilibria.iter().filter(|e| e.target).count(), 1, "{what}");
    for e in &set.equilibria {
        let v = evaluate(&e.position[..2], &scene, &set.field).unwrap();
        let j = nalgebra::Matrix2::from_fn(|r, c| v.jacobian_h[r][c]);
        let h = nalgebra::Vector2::new(v.h[0], v.h[1]);
        // Scaled by the largest entry of grad h first, so that the inverse does not overflow.
        let s = j.amax();
        let step = (j / s).try_inverse().unwrap() * (h / s);
        assert!(step.amax() < 1e-9 * world.radius0, "{what}: step {step:?} at {:?}", e.position);
    }
    let chi = euler_characteristic(2, world.obstacles.len());
    assert_eq!(set.check.signed_count, chi, "{what}: {:?}", kinds(set));
    assert_eq!(set.check.holds(), Some(true), "{what}");
}

fn kinds(set: &EquilibriumSet) -> Vec<(Kind, [f64; 3])> {
    set.equilibria.iter().map(|e| (e.kind, e.position)).collect()
}

/// `h` is linear in Q (both its attraction and the weight f0 / k are), so scaling Q by c
/// scales `h` and `grad h` by c and leaves every zero and type as it was. By 2^664 (about
/// 1e200) the scaling is exact, and so is the search's, to the bit; by 1e200 it is exact up
/// to rounding. The Jacobians there reach 1e201, whose squares overflowed: the search
/// reported 895 degenerate equilibria.
#[test]
fn scaling_q_by_1e200_leaves_the_equilibria_as_they_were() {
    let nav = Field::new(FieldKind::Navigation, None, 2.0);
    let one = search(&flat(1.0), &nav);
    assert_complete(&flat(1.0), &one, "Q = I");
    assert_eq!(one.equilibria.len(), 4, "{:?}", kinds(&one));
    let c = 2f64.powi(664);
    for q in [c, 1e200] {
        let big = search(&flat(q), &nav);
        assert_complete(&flat(q), &big, &format!("Q = {q:e} I"));
        assert_eq!(big.equilibria.len(), one.equilibria.len(), "{:?}", kinds(&big));
        for e in &one.equilibria {
            let twin = big
                .equilibria
                .iter()
                .find(|b| (b.position[0] - e.position[0]).hypot(b.position[1] - e.position[1]) < 1e-9)
                .unwrap_or_else(|| panic!("Q = {q:e}: no equilibrium at {:?}", e.position));
            assert_eq!((twin.kind, twin.unstable), (e.kind, e.unstable));
            for (l, m) in twin.eigenvalues_h.iter().zip(&e.eigenvalues_h) {
                assert!((l / q - m).norm() < 1e-9 * m.norm(), "{l} / {q:e} against {m}");
            }
            if q == c {
                assert_eq!(twin.position, e.position, "2^664 scales exactly");
            }
        }
    }
}

fn eight() -> World {
    navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap()
}

/// At k = 1e-160 (the range rule allows down to 6e-239 on worlds/eight.toml) the Jacobians
/// reach 1e163. Away from the target the zeros of `h = -grad f0 + (f0 / k) R` move by O(k)
/// as k shrinks, to the zeros of the repulsion R: so the set at 1e-160 is the set at 1e-100,
/// with the target and the saddle next to it (at a distance proportional to k), and the
/// count holds. The search found nothing there and printed "Poincaré–Hopf 0 = 0" before.
#[test]
fn a_k_of_1e_160_gives_the_equilibria_of_its_limit() {
    let w = eight();
    let at = |k: f64| search(&w, &Field::new(FieldKind::Navigation, None, k));
    let tiny = at(1e-160);
    let small = at(1e-100);
    for (set, k) in [(&tiny, 1e-160), (&small, 1e-100)] {
        assert_complete(&w, set, &format!("k = {k:e}"));
        assert_eq!(set.equilibria.len(), 25, "{:?}", kinds(set));
        // Seven spurious minima: one in each cell that the eight obstacles and the boundary
        // leave, where the repulsion alone vanishes.
        assert_eq!(set.counts()[1], ("spurious_stable", 7));
        // The saddle next to the target, at about 1.6e-4 k / 1e-5 from it.
        let near: Vec<_> = set
            .equilibria
            .iter()
            .filter(|e| !e.target && e.position[0].hypot(e.position[1]) < 1e3 * k)
            .collect();
        assert!(near.len() == 1 && near[0].kind == Kind::Saddle, "k = {k:e}: {:?}", kinds(set));
    }
    for e in tiny.equilibria.iter().filter(|e| e.position[0].hypot(e.position[1]) > 1e-6) {
        assert!(
            small.equilibria.iter().any(|s| s.kind == e.kind
                && (s.position[0] - e.position[0]).hypot(s.position[1] - e.position[1]) < 1e-9),
            "{:?} at {:?} has no twin at k = 1e-100",
            e.kind,
            e.position
        );
    }
}

/// Where the saddle next to the target lies closer to it than the spacing of f64 at the
/// target's coordinates, the count says so in a note rather than passing for a miss of the
/// seeds alone.
#[test]
fn a_saddle_within_rounding_of_the_target_is_noted() {
    let w = paper_world(3, 5, 0).unwrap().world;
    let set = search(&w, &Field::new(FieldKind::Navigation, None, 1e-20));
    assert_eq!(set.check.holds(), Some(false));
    let note = set.check.note.unwrap_or_default();
    assert!(note.contains("cannot be told from the target"), "{note}");
    // At k = 1e-12 it is 1e-12 from the target, far above the spacing: found.
    let set = search(&w, &Field::new(FieldKind::Navigation, None, 1e-12));
    assert_complete(&w, &set, "k = 1e-12");
}

/// A k below the range rule is refused with the rule's own message by the search, by a
/// continuation that scans it anywhere in its range, and by evaluation.
#[test]
fn a_k_below_the_range_rule_is_refused_by_every_analysis() {
    let w = eight();
    let scene = Scene::from_world(&w);
    let bad = Field::new(FieldKind::Navigation, None, 1e-300);
    let why = k_problem(&scene, &bad).expect("1e-300 is below the rule");
    let same = |e: navfield::engine::Error| assert!(e.is_input() && e.to_string() == why, "{e}");
    same(find_equilibria(&w, &bad, &SearchOptions::for_dim(2)).unwrap_err());
    let good = Field::new(FieldKind::Navigation, None, 1.0);
    same(continue_in_k(&w, &good, &[1e-300, 1.0, 2.0], None, &|_| {}).unwrap_err());
    same(evaluate(&[1.0, 1.0], &scene, &bad).unwrap_err());
    same(evaluate_points(&[vec![1.0, 1.0]], &scene, &bad).unwrap_err());
    assert!(k_problem(&scene, &Field::new(FieldKind::Navigation, None, 1e-160)).is_none());
}

/// At k = 1e-160 the navigation field has spurious minima (the maxima of the barriers), so
/// the critical k is above the range, not at or below its first value, as the search that
/// found nothing there made it.
#[test]
fn the_critical_k_at_tiny_k_is_not_at_or_below() {
    let w = paper_world(1, 3, 0).unwrap().world;
    let nav = Field::new(FieldKind::Navigation, None, 1.0);
    let c = continue_in_k(&w, &nav, &[1e-160, 1e-150], None, &|_| {}).unwrap();
    assert_eq!(c.critical_k, CriticalK::NoneUpTo(1e-150));
}

/// Two ellipses side by side with a gap of g between them: a saddle sits in the gap, and the
/// search finds it for gaps down to 2e-7 (far below the innermost ring of seeds, 2e-4 of the
/// size), and the count holds with the outer barrier.
#[test]
fn the_saddle_in_a_narrow_gap_is_found() {
    for gap in [1e-3, 1e-5, 2e-7] {
        let obstacles = ellipse([-3.0, 0.0], [3.0, 1.5], 0.0) + &ellipse([3.0 + gap, 0.0], [3.0, 1.5], 0.0);
        let w = world(&obstacles, [0.0, 12.0], 1.0);
        for k in [2.0, 4.0, 10.0] {
            let set = search(&w, &Field::new(FieldKind::Navigation, None, k));
            let what = format!("gap {gap:e}, k = {k}");
            assert_complete(&w, &set, &what);
            let in_gap = set
                .equilibria
                .iter()
                .filter(|e| {
                    e.kind == Kind::Saddle
                        && e.position[0] > 0.0
                        && e.position[0] < gap
                        && e.position[1].abs() < gap
                })
                .count();
            assert_eq!(in_gap, 1, "{what}: {:?}", kinds(&set));
        }
    }
}
