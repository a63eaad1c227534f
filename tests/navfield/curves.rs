//! Continuation by traced equilibrium curves (`curves`) against the search at every k it
//! replaces: on generated worlds of both fields every equilibrium the scan finds lies on a
//! traced branch at the same k, the critical k agrees where the scan can see it, and a
//! window of spurious stability shorter than the scan's step, which the scan misses, is found
//! and confirmed by a full search inside it.

use navfield::continuation::{Continuation, CriticalK, Method, continue_with};
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::sweep::paper_world;
use navfield::sweep::plan::SweepField;
use navfield::{Field, World};

fn both(world: &World, field: &Field, ks: &[f64]) -> (Continuation, Continuation) {
    let traced = continue_with(world, field, ks, None, false, &|_| {}).unwrap();
    let scanned = continue_with(world, field, ks, None, true, &|_| {}).unwrap();
    assert!(matches!(scanned.method, Method::Scan(_)));
    (traced, scanned)
}

/// Positions of the equilibria at scanned k number `i`.
fn at(c: &Continuation, i: usize) -> Vec<([f64; 3], bool, usize)> {
    c.branches
        .iter()
        .flat_map(|b| {
            b.points.iter().filter(|p| p.k_index == i).map(|p| (p.position, p.kind.is_stable(), p.unstable))
        })
        .collect()
}

/// Whether a full search at `k` finds a spurious stable equilibrium.
fn spurious(world: &World, field: &Field, k: f64) -> bool {
    let set = find_equilibria(world, &Field { k, ..*field }, &SearchOptions::for_dim(2)).unwrap();
    set.equilibria.iter().any(|e| e.kind.is_stable() && !e.target)
}

/// The windows of spurious stability end at k*: the last one's end is k* (a window reaching
/// the last k means none), and no window means k* is at or below the first k.
fn windows_end_at_k_star(c: &Continuation, name: &str) {
    let windows = c.spurious_windows();
    let last = *c.ks.last().unwrap();
    match (windows.last(), &c.critical_k) {
        (None, CriticalK::AtOrBelow(_)) => {}
        (Some(w), CriticalK::NoneUpTo(_)) if w[1] == last => {}
        // The scan bisects k* by full searches and a branch's death by continuation.
        (Some(w), CriticalK::At(k)) if (w[1] - k).abs() <= 2e-3 * k => {}
        (w, k) => panic!("{name}: last window {w:?}, k* {k:?}"),
    }
    assert!(windows.windows(2).all(|p| p[0][1] < p[1][0]), "{name}: {windows:?}");
    assert!(windows.iter().all(|w| w[0] < w[1]), "{name}: {windows:?}");
}

#[test]
fn traced_branches_hold_every_equilibrium_the_scan_finds() {
    let ks: Vec<f64> = (1..=24).map(f64::from).collect();
    let mut traced_worlds = 0;
    for (m, trial) in [(2, 4), (3, 7), (5, 2), (6, 9)] {
        let world = paper_world(3, m, trial).unwrap().world;
        for kind in [SweepField::Navigation, SweepField::Corrected] {
            let field = kind.field(1.0);
            let (traced, scanned) = both(&world, &field, &ks);
            let name = format!("m {m} trial {trial} {}", kind.name());
            windows_end_at_k_star(&traced, &name);
            windows_end_at_k_star(&scanned, &name);
            if traced.method != Method::Curves {
                // A fallback is the scan itself: nothing to compare.
                continue;
            }
            traced_worlds += 1;
            for (i, k) in ks.iter().enumerate() {
                let here = at(&traced, i);
                for (p, stable, u) in at(&scanned, i) {
                    assert!(
                        here.iter().any(|(q, s, v)| (0..2).all(|d| (p[d] - q[d]).abs() < 1e-8)
                            && *s == stable
                            && *v == u),
                        "{name}: the scan's equilibrium {p:?} (u = {u}) at k = {k} is on no traced branch"
                    );
                }
            }
            // Each branch's points are those of consecutive scanned values, born and dying
            // between the values that bracket its first and last.
            for b in traced.branches.iter().filter(|b| !b.points.is_empty()) {
                let (first, last) = (b.points[0].k_index, b.points[b.points.len() - 1].k_index);
                assert_eq!(b.points.len(), last - first + 1, "{name}: branch {}", b.id);
                assert!(b.born.is_none_or(|k| first > 0 && ks[first - 1] < k && k <= ks[first]), "{name}");
                assert!(
                    b.died.is_none_or(|k| last + 1 < ks.len() && ks[last] <= k && k < ks[last + 1]),
                    "{name}"
                );
            }
            // Every window the scan sees lies in one the curves see; these may see more, between
            // scanned values.
            let tw = traced.spurious_windows();
            for [a, b] in scanned.spurious_windows() {
                assert!(
                    tw.iter().any(|[c, d]| *c <= a + 2e-3 * a && *d >= b - 2e-3 * b),
                    "{name}: the scan's window {a}..{b} is in none of {tw:?}"
                );
            }
            match (&traced.critical_k, &scanned.critical_k) {
                (CriticalK::At(a), CriticalK::At(b)) if (a - b).abs() <= 1e-3 * b => {}
                (a, b) if a == b => {}
                // The traced k* may only be later than the scan's, at a window the scan's step
                // misses, which a full search inside it confirms.
                (CriticalK::At(a), b) => {
                    let window = traced
                        .branches
                        .iter()
                        .find(|br| br.died == Some(*a) && br.unstable == 0)
                        .unwrap_or_else(|| panic!("{name}: no branch dies at k* = {a}"));
                    let mid = 0.5 * (window.born.unwrap_or(ks[0]) + a);
                    assert!(spurious(&world, &field, mid), "{name}: traced k* {a}, scanned {b:?}");
                }
                (a, b) => panic!("{name}: traced {a:?}, scanned {b:?}"),
            }
        }
    }
    assert!(traced_worlds >= 6, "only {traced_worlds} of 8 world-fields were traced");
}

#[test]
fn a_window_shorter_than_the_scan_step_is_found() {
    // Seed 1, m = 4, trial 2, the corrected field: a spurious minimum lives for k in about
    // 7.37..7.44 only, so the scan at k = 1, 2, ..., 100 sees none (its k* is "at or below 1").
    let world = paper_world(1, 4, 2).unwrap().world;
    let field = SweepField::Corrected.field(1.0);
    let ks: Vec<f64> = (1..=100).map(f64::from).collect();
    let c = continue_with(&world, &field, &ks, None, false, &|_| {}).unwrap();
    assert_eq!(c.method, Method::Curves);
    let CriticalK::At(k_star) = c.critical_k else { panic!("{:?}", c.critical_k) };
    assert!(k_star > 7.0 && k_star < 8.0, "{k_star}");
    let window = c.branches.iter().find(|b| b.died == Some(k_star) && b.unstable == 0).unwrap();
    let born = window.born.unwrap();
    assert!(window.points.is_empty() && born > 7.0 && born < k_star, "{window:?}");
    // It is the world's one window, and its birth the one rise of the count.
    assert_eq!(c.spurious_windows(), vec![[born, k_star]]);
    assert_eq!(c.spurious_rises(), vec![born]);
    // A full search inside the window finds the minimum; just above it and at the scanned
    // values beside it, none.
    assert!(spurious(&world, &field, 0.5 * (born + k_star)));
    for k in [7.0, k_star * 1.002, 8.0] {
        assert!(!spurious(&world, &field, k), "k = {k}");
    }
    let scanned = continue_with(&world, &field, &ks[..10], None, true, &|_| {}).unwrap();
    assert_eq!(scanned.critical_k, CriticalK::AtOrBelow(1.0));
}

#[test]
fn a_closed_curve_whose_walk_passes_its_start_is_traced() {
    // Seed 1, m = 2, trial 728, the navigation field: the curve through the spurious minimum
    // at k = 1 is closed, and its walk came back to a point just past its start. The chord
    // from there back to the start made a false turn of k (1 to 1.01 and back) and two
    // branches at the minimum, so continue fell back to the scan.
    let world = paper_world(1, 2, 728).unwrap().world;
    let field = SweepField::Navigation.field(1.0);
    let ks: Vec<f64> = (1..=10).map(f64::from).collect();
    let (traced, scanned) = both(&world, &field, &ks);
    assert_eq!(traced.method, Method::Curves);
    let stable = |c: &Continuation| c.branches.iter().filter(|b| !b.target && b.unstable == 0).count();
    assert_eq!((stable(&traced), stable(&scanned)), (1, 1));
    let (CriticalK::At(a), CriticalK::At(b)) = (&traced.critical_k, &scanned.critical_k) else {
        panic!("{:?} and {:?}", traced.critical_k, scanned.critical_k)
    };
    assert!((a - b).abs() <= 1e-3 * b && *a > 3.0 && *a < 4.0, "traced {a}, scanned {b}");
}
