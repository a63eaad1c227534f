//! Every trapped start accounted for (`ends`): on worlds of the paper's generator whose
//! corrected field has a stable spurious focus, the exact map, the refined map and the merged
//! tiles all list the focus with the same basin; every trapped pixel is really trapped where
//! it is attributed; a saddle's stable manifold stays "stalled at a saddle" and names it; the
//! capture radius follows the discrete orbit; and a continuation's tipping probabilities add
//! up.

use std::path::Path;

use navfield::basin::{BasinMap, saddle_code};
use navfield::ends::{CAPTURE_ETAS, Ends, capture, is_trapped, orbit_radius};
use navfield::equilibria::{Kind, SearchOptions, find_equilibria};
use navfield::output::OutputSet;
use navfield::provenance::{Provenance, world_record};
use navfield::refinement::RefineParams;
use navfield::stops::StopPoints;
use navfield::sweep::paper_world;
use navfield::tiles::{BasinTile, Tile, merge_tiles, stage_tile};
use navfield::{CpuBackend, Field, FieldKind, FlowParams, Grid, Outcome, Scene, World};

fn grid(world: &World, res: u32) -> Grid {
    let (r, c) = (world.radius0, &world.center0);
    Grid::planar(c[0] - r, c[0] + r, c[1] - r, c[1] + r, res, res).unwrap()
}

/// Worlds of the paper's generator (seed 1) whose corrected field at k = 20, with or without
/// the outer barrier, has a stable spurious focus: the first `n` found, with the field.
fn worlds_with_foci(n: usize) -> Vec<(World, Field, String)> {
    let mut found = Vec::new();
    for m in [3, 5, 7] {
        for trial in 0..40 {
            let world = paper_world(1, m, trial).unwrap().world;
            for outer in [false, true] {
                let field = Field::new(FieldKind::Corrected, Some(outer), 20.0);
                let set = find_equilibria(&world, &field, &SearchOptions::for_dim(2)).unwrap();
                if set.equilibria.iter().any(|e| !e.target && e.kind == Kind::StableFocus) {
                    found.push((
                        world.clone(),
                        field,
                        format!("m = {m}, trial {trial}, outer barrier {outer}"),
                    ));
                    if found.len() == n {
                        return found;
                    }
                    break;
                }
            }
        }
    }
    panic!("only {} worlds with a stable focus found", found.len())
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|d| (a[d] - b[d]).powi(2)).sum::<f64>().sqrt()
}

/// Every trapped pixel of `map` with an attribution lies within its equilibrium's capture
/// radius, and the flow continued from its end point for another 4 000 steps stays there: it
/// is trapped at that equilibrium, not passing by.
fn assert_really_trapped(world: &World, map: &BasinMap, what: &str) {
    let scene = Scene::from_world(world);
    let flow = FlowParams { stall: false, max_steps: 4000, ..map.flow };
    let named: Vec<_> = map
        .attractors
        .iter()
        .map(|a| (a.id as i32, a))
        .chain(map.saddles.iter().map(|s| (saddle_code(s.id), s)))
        .collect();
    let mut checked = 0;
    for i in 0..map.labels.len() {
        let (a, label) = (map.attractor[i], map.labels[i]);
        let Some((_, e)) = named.iter().find(|(code, _)| *code == a) else { continue };
        assert_eq!(
            u32::from(label),
            Outcome::Stalled.code(),
            "{what}: pixel {i} attributed but labelled {label}"
        );
        let end = [f64::from(map.finals[2 * i]), f64::from(map.finals[2 * i + 1]), 0.0];
        if !end[0].is_finite() {
            continue; // an inherited pixel of a refined map: its source is checked
        }
        let r = distance(&end, &e.position);
        assert!(r <= e.capture, "{what}: pixel {i} ends {r} from {:?}, capture {}", e.position, e.capture);
        // A sample is run on, one in 7 (the flow is the slow part).
        if i % 7 == 0 {
            let mut farthest: f64 = 0.0;
            navfield::flow::run_agent_with(&scene, &map.field, &flow, [end[0], end[1]], |_, x| {
                farthest = farthest.max(distance(&[x[0], x[1], 0.0], &e.position));
            });
            assert!(
                farthest <= e.capture,
                "{what}: pixel {i}'s flow goes {farthest} from {:?} (capture {})",
                e.position,
                e.capture
            );
            checked += 1;
        }
    }
    assert!(checked > 0 || map.attractors.is_empty(), "{what}: no trapped pixel checked");
}

fn focus_fraction(map: &BasinMap) -> Option<(f64, [f64; 3])> {
    map.attractors
        .iter()
        .find(|a| a.kind == Kind::StableFocus)
        .map(|a| (map.attractor_fraction(a), a.position))
}

#[test]
fn foci_are_attractors_of_the_exact_refined_and_tiled_maps_alike() {
    let backend = CpuBackend::default();
    let flow = FlowParams::default();
    for (world, field, what) in worlds_with_foci(2) {
        let g = grid(&world, 96);
        let exact = BasinMap::compute(&world, field, flow, g, &backend, &|_| {}).unwrap();
        assert_eq!(exact.unexplained, 0, "{what}: unexplained trapped pixels");
        let (f_exact, at) =
            focus_fraction(&exact).unwrap_or_else(|| panic!("{what}: no focus among {:?}", exact.attractors));
        assert!(f_exact > 0.0);
        assert_really_trapped(&world, &exact, &format!("{what}, exact"));
        // The paper's flow leaves most of a focus's basin at the step limit or stalled by
        // chance; under the rule every one of them is the focus's.
        let trapped = exact
            .labels
            .iter()
            .filter(|&&l| Outcome::from_code(u32::from(l)).is_some_and(is_trapped))
            .count();
        assert!(trapped > 0);

        let stops = StopPoints::where_asked(&world, &field, &flow, None, true).unwrap();
        let refined = BasinMap::refine_with(
            &world,
            (field, flow),
            g,
            &RefineParams::default(),
            stops,
            &backend,
            &|_| {},
        )
        .unwrap();
        let (f_refined, at_refined) =
            focus_fraction(&refined).unwrap_or_else(|| panic!("{what}: refined map lists no focus"));
        assert!(distance(&at, &at_refined) < 1e-9, "{what}: {at:?} {at_refined:?}");
        assert!(
            (f_exact - f_refined).abs() <= 2e-3,
            "{what}: focus basin {f_exact} exact, {f_refined} refined"
        );
        assert_eq!(exact.attractors.len(), refined.attractors.len(), "{what}");
        assert_really_trapped(&world, &refined, &format!("{what}, refined"));

        // Tiles, merged: the exact map's arrays exactly.
        let dir = tempfile::tempdir().unwrap();
        let prefixes: Vec<String> =
            (0..3).map(|i| dir.path().join(format!("t{i}")).to_str().unwrap().to_string()).collect();
        for (i, prefix) in prefixes.iter().enumerate() {
            let tile = BasinTile::compute(
                &world,
                (field, flow),
                g,
                Tile { index: i as u32, count: 3 },
                &backend,
                &|_| {},
            )
            .unwrap();
            let mut outputs = OutputSet::new();
            for f in navfield::tiles::tile_files(prefix) {
                outputs.declare("--npy", &f).unwrap();
            }
            let record = Provenance::new("basin tile", None).with("world", world_record(&world, "generated"));
            stage_tile(&tile, &mut outputs, prefix, record, &world).unwrap();
            outputs.commit().unwrap();
        }
        let merged = merge_tiles(&prefixes).unwrap().map;
        assert_eq!(merged.labels, exact.labels, "{what}: merged labels");
        assert_eq!(merged.attractor, exact.attractor, "{what}: merged attractors");
        assert_eq!(merged.attractors, exact.attractors, "{what}");
    }
}

#[test]
fn a_saddle_on_the_symmetry_axis_keeps_its_stable_manifold_and_names_it() {
    // The flat world's corrected field: a saddle on the axis x = 0 behind the obstacle, whose
    // stable manifold is the axis below it. An odd width puts a column of pixel centres on it.
    let world = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let field = Field::new(FieldKind::Corrected, None, 10.0);
    let set = find_equilibria(&world, &field, &SearchOptions::for_dim(2)).unwrap();
    let saddle = set.equilibria.iter().find(|e| e.kind == Kind::Saddle).unwrap().position;
    assert!(saddle[0].abs() < 1e-9 && saddle[1] < -7.5, "{saddle:?}");
    let g = Grid::planar(-20.0, 20.0, -20.0, 20.0, 65, 65).unwrap();
    let map =
        BasinMap::compute(&world, field, FlowParams::default(), g, &CpuBackend::default(), &|_| {}).unwrap();
    assert!(map.attractors.is_empty(), "{:?}", map.attractors);
    assert_eq!(map.saddles.len(), 1, "{:?}", map.saddles);
    let s = &map.saddles[0];
    assert!(distance(&s.position, &saddle) < 1e-9 && s.kind == Kind::Saddle, "{s:?}");
    let code = saddle_code(s.id);
    assert_eq!(code, -2);
    let on_axis: Vec<usize> = (0..map.labels.len()).filter(|&i| map.attractor[i] == code).collect();
    assert_eq!(on_axis.len(), s.pixels);
    for &i in &on_axis {
        let start = g.pixel_centre(i);
        assert_eq!(start[0], 0.0, "pixel {i} at {start:?} stalled at the saddle off the axis");
        assert!(start[1] < saddle[1], "pixel {i} at {start:?}: above the saddle");
        assert_eq!(u32::from(map.labels[i]), Outcome::Stalled.code());
    }
    // Every free centre of that column below the obstacle and the saddle is on the manifold.
    let below = (0..map.labels.len())
        .filter(|&i| {
            let p = g.pixel_centre(i);
            p[0] == 0.0 && p[1] < saddle[1] && u32::from(map.labels[i]) != Outcome::InvalidStart.code()
        })
        .count();
    assert!(
        below > 5 && below == on_axis.len(),
        "{below} free centres below the saddle, {} stalled at it",
        on_axis.len()
    );
    assert_eq!(map.unexplained, 0);
    let summary = navfield::maps::summary(&map, Provenance::new("basin summary", None)).unwrap();
    assert_eq!(summary["saddles"][0]["code"], -2);
    assert_eq!(summary["saddles"][0]["type"], "saddle");
    assert_eq!(summary["trapped"]["unexplained"], 0);
}

#[test]
fn the_capture_radius_follows_the_discrete_orbit_around_a_focus() {
    // Around a focus the unit steps circle at radius about eta |lambda| / (2 |Re lambda|) for a
    // normal Jacobian: the measured orbit is of that order, wider where rotation dominates.
    let flow = FlowParams::default();
    let (world, field, what) = worlds_with_foci(1).remove(0);
    let scene = Scene::from_world(&world);
    let set = find_equilibria(&world, &field, &SearchOptions::for_dim(2)).unwrap();
    let focus = set.equilibria.iter().find(|e| !e.target && e.kind == Kind::StableFocus).unwrap();
    let l = focus.eigenvalues_h[0];
    let predicted = flow.eta * l.norm() / (2.0 * l.re.abs());
    let orbit = orbit_radius(&scene, &field, &flow, &focus.position).unwrap();
    assert!(
        orbit > 0.3 * predicted && orbit < 5.0 * predicted,
        "{what}: orbit {orbit}, predicted {predicted}"
    );
    let r = capture(&scene, &field, &flow, focus);
    assert!(r >= 2.0 * orbit && r >= CAPTURE_ETAS * flow.eta, "{what}: capture {r}, orbit {orbit}");
    // The target, a node: the least radius.
    let target = set.equilibria.iter().find(|e| e.target).unwrap();
    assert_eq!(capture(&scene, &field, &flow, target), CAPTURE_ETAS * flow.eta);
    // A point beyond every capture radius belongs to none; at the focus, to the focus.
    let ends = Ends::of(&world, &set, &flow);
    let i = set.equilibria.iter().position(|e| e.position == focus.position).unwrap();
    assert_eq!(ends.at(&focus.position), Some(i));
    let away = [focus.position[0] + 1.01 * r, focus.position[1], 0.0];
    assert_ne!(ends.at(&away), Some(i));
}

#[test]
fn tipping_probabilities_sum_to_one_and_count_each_basin_once() {
    let (world, field, what) = worlds_with_foci(1).remove(0);
    let flow = FlowParams::default();
    let backend = CpuBackend::default();
    let ks = [10.0, 20.0, 30.0, 45.0];
    let c = navfield::continuation::continue_in_k(&world, &field, &ks, Some((48, flow, &backend)), &|_| {})
        .unwrap();
    let rows = c.tipping.as_ref().unwrap();
    assert!(!rows.is_empty());
    let free =
        BasinMap::compute(&world, Field { k: ks[0], ..field }, flow, grid(&world, 48), &backend, &|_| {})
            .unwrap()
            .free_pixels();
    for k_index in 0..ks.len() - 1 {
        let at: Vec<_> = rows.iter().filter(|r| r.k_index == k_index).collect();
        assert_eq!(
            at.iter().map(|r| r.pixels).sum::<usize>(),
            free,
            "{what}: k {k_index}: every free start once"
        );
        let mut froms: Vec<_> = at.iter().map(|r| r.from).collect();
        froms.dedup();
        for from in froms {
            let sum: f64 = at.iter().filter(|r| r.from == from).map(|r| r.probability).sum();
            assert!((sum - 1.0).abs() < 1e-12, "{what}: k {k_index}, from {from:?}: {sum}");
            // A branch's starts at the lower k are its basin there.
            if let navfield::continuation::Basin::Branch(id) = from {
                let n: usize = at.iter().filter(|r| r.from == from).map(|r| r.pixels).sum();
                let b = c.branches.iter().find(|b| b.id == id).unwrap();
                let f =
                    b.points.iter().find(|p| p.k_index == k_index).and_then(|p| p.basin_fraction).unwrap();
                assert!((n as f64 / free as f64 - f).abs() < 1e-12, "{what}: branch {id} at k {k_index}");
            }
        }
    }
    let mut csv = Vec::new();
    c.write_tipping_csv(&mut csv).unwrap().unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().next(), Some("k_from,k_to,from,to,pixels,probability"));
    assert_eq!(text.lines().count(), rows.len() + 1);
}

#[test]
fn a_map_summary_holds_its_basin_entropy_over_its_own_basins() {
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let mut map = BasinMap::compute(
        &world,
        field,
        FlowParams::default(),
        grid(&world, 64),
        &CpuBackend::default(),
        &|_| {},
    )
    .unwrap();
    for box_size in [4, 20] {
        map.entropy_box = box_size;
        let keys: Vec<Option<i64>> = (0..map.labels.len()).map(|i| map.basin_key(i)).collect();
        let want = navfield::entropy::basin_entropy(&keys, 64, 64, box_size).unwrap();
        let summary = navfield::maps::summary(&map, Provenance::new("basin summary", None)).unwrap();
        let got = &summary["basin_entropy"];
        assert_eq!(got["box_pixels"], box_size);
        assert_eq!(got["basin_entropy"].as_f64().unwrap(), want.basin_entropy);
        // Several attractors' basins meet on this map: its boundary boxes are not empty.
        assert!(want.boundary_boxes > 0 && want.basin_entropy > 0.0, "{want:?}");
    }
    // The keys: an attractor's basin by its id, the rest by outcome, none outside free space.
    for i in 0..map.labels.len() {
        let (l, a) = (u32::from(map.labels[i]), map.attractor[i]);
        let want = if l == Outcome::InvalidStart.code() {
            None
        } else if a >= 0 {
            Some(i64::from(a))
        } else {
            Some(-1 - i64::from(l))
        };
        assert_eq!(map.basin_key(i), want);
    }
}
