//! Coarse-to-fine basin maps against exact ones: the same labels, attractors and fractions;
//! the audit finding what the coarse grid missed; the computed mask; refused flag values.

use std::path::Path;
use std::process::{Command, Output};

use navfield::Grid;
use navfield::basin::BasinMap;
use navfield::refinement::RefineParams;
use navfield::sweep::paper_world;
use navfield::{CpuBackend, Field, FieldKind, FlowParams, Outcome, World};

fn grid(world: &World, res: u32) -> Grid {
    let (r, c) = (world.radius0, &world.center0);
    Grid::planar(c[0] - r, c[0] + r, c[1] - r, c[1] + r, res, res).unwrap()
}

fn exact(world: &World, field: Field, res: u32) -> BasinMap {
    let g = grid(world, res);
    BasinMap::compute(world, field, FlowParams::default(), g, &CpuBackend::default(), &|_| {}).unwrap()
}

fn refined(world: &World, field: Field, res: u32, params: &RefineParams) -> BasinMap {
    let g = grid(world, res);
    BasinMap::refine(world, field, FlowParams::default(), g, params, &CpuBackend::default(), &|_| {}).unwrap()
}

/// Pixels where outcome or attractor differ.
fn differing(a: &BasinMap, b: &BasinMap) -> usize {
    (0..a.labels.len()).filter(|&i| a.labels[i] != b.labels[i] || a.attractor[i] != b.attractor[i]).count()
}

fn assert_close(exact: &BasinMap, refined: &BasinMap, what: &str) {
    let n = exact.labels.len();
    let diff = differing(exact, refined);
    assert!(diff * 1000 <= n, "{what}: {diff} of {n} pixels differ");
    for ((o, e), (_, r)) in exact.fractions().iter().zip(refined.fractions()) {
        assert!((e - r).abs() <= 1e-3, "{what}: {} fraction {e} exact, {r} refined", o.name());
    }
    assert_eq!(exact.attractors.len(), refined.attractors.len(), "{what}: attractors");
    for (a, b) in exact.attractors.iter().zip(&refined.attractors) {
        let d: f64 = (0..3).map(|k| (a.position[k] - b.position[k]).powi(2)).sum::<f64>().sqrt();
        assert!(d < 0.1, "{what}: attractor {} at {:?} exact, {:?} refined", a.id, a.position, b.position);
        let (fa, fb) = (exact.attractor_fraction(a), refined.attractor_fraction(b));
        assert!((fa - fb).abs() <= 1e-3, "{what}: attractor {} fraction {fa} exact, {fb} refined", a.id);
    }
    // The work saved is the point: well under the exact map's, even at this small size.
    assert!(
        refined.agent_steps() < exact.agent_steps() / 2,
        "{what}: {} agent-steps refined, {} exact",
        refined.agent_steps(),
        exact.agent_steps()
    );
}

#[test]
fn refined_maps_match_exact_maps_on_shipped_and_generated_worlds() {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let mut cases = vec![
        (eight.clone(), Field::new(FieldKind::Navigation, None, 15.0), "eight, navigation".to_string()),
        (eight, Field::new(FieldKind::Corrected, None, 15.0), "eight, corrected".to_string()),
    ];
    for (m, trial) in [(4, 0), (6, 1)] {
        let w = paper_world(3, m, trial).unwrap().world;
        cases.push((
            w,
            Field::new(FieldKind::Navigation, None, 15.0),
            format!("paper world m={m}, navigation"),
        ));
    }
    // The workspace touches the box's right edge here, and agents just inside it leave the
    // workspace: that edge is found from the ring of pixel centres outside the grid.
    let w = paper_world(1, 4, 0).unwrap().world;
    cases.push((w, Field::new(FieldKind::Corrected, None, 15.0), "paper world 1, m=4, corrected".into()));
    for (world, field, what) in cases {
        let e = exact(&world, field, 128);
        let r = refined(&world, field, 128, &RefineParams::default());
        assert_close(&e, &r, &what);
    }
}

/// The eight-obstacle world with a tiny extra obstacle of radius `r` at `at`.
fn eight_with_island(at: [f64; 2], r: f64) -> World {
    let text = std::fs::read_to_string("worlds/eight.toml").unwrap();
    let island =
        format!("\n[[obstacles]]\ncenter = [{}, {}]\nA = [[1.0, 0.0], [0.0, 1.0]]\nr = {r}\n", at[0], at[1]);
    World::from_toml(&(text + &island)).unwrap()
}

#[test]
fn an_obstacle_smaller_than_the_coarse_spacing_is_found() {
    // At 128 pixels over [-20, 20] a pixel is 0.3125 wide and the coarse spacing 2.5: an
    // obstacle of radius 0.5 lies between the coarse samples.
    let world = eight_with_island([13.3, -3.4], 0.5);
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let (e, r) = (exact(&world, field, 128), refined(&world, field, 128, &RefineParams::default()));
    let g = grid(&world, 128);
    let island: Vec<usize> = (0..g.len())
        .filter(|&i| {
            let p = g.pixel_centre(i);
            (p[0] - 13.3).hypot(p[1] + 3.4) < 0.5
        })
        .collect();
    assert!(!island.is_empty());
    let coarse = RefineParams::default().spacing as usize;
    assert!(
        island.iter().all(|&i| i % 128 % coarse != 0 || i / 128 % coarse != 0),
        "a coarse sample is on it"
    );
    let invalid = Outcome::InvalidStart.code() as u8;
    assert!(island.iter().all(|&i| r.labels[i] == invalid && e.labels[i] == invalid));
    // Around it, within two coarse spacings, the refined map is the exact one.
    let near: Vec<usize> = (0..g.len())
        .filter(|&i| {
            let p = g.pixel_centre(i);
            (p[0] - 13.3).hypot(p[1] + 3.4) < 5.0
        })
        .collect();
    let diff =
        near.iter().filter(|&&i| e.labels[i] != r.labels[i] || e.attractor[i] != r.attractor[i]).count();
    assert_eq!(diff, 0, "{diff} of {} pixels near the island differ", near.len());
}

/// A round obstacle on the x axis, the target at the origin: an agent started exactly on the
/// axis behind the obstacle stays on it (every term of the field's y component is a multiple
/// of y) and stalls at the saddle there, while its neighbours on either side slide around
/// to the target. At an odd resolution the middle row's centres lie on the axis, so that row
/// behind the obstacle is a line of `stalled` pixels one pixel wide, an island no coarse
/// sample falls on.
fn saddle_line() -> World {
    World::from_toml(
        "name = \"saddle line\"\n[workspace]\ncenter = [0.0, 0.0]\nradius = 40.0\n[potential]\ntarget = [0.0, 0.0]\n\
         [[obstacles]]\ncenter = [6.0, 0.0]\nA = [[1.0, 0.0], [0.0, 1.0]]\nr = 1.5\n",
    )
    .unwrap()
}

#[test]
fn the_audit_finds_and_repairs_an_island_between_the_coarse_samples() {
    let world = saddle_line();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let e = exact(&world, field, 127);
    let stalled = Outcome::Stalled.code() as u8;
    let line: Vec<usize> = (0..127).map(|c| 63 * 127 + c).filter(|&i| e.labels[i] == stalled).collect();
    assert!(line.len() > 20, "{} stalled pixels on the axis", line.len());
    // Auditing every inherited pixel finds the line's missed pixels and leaves the exact map.
    let all = refined(&world, field, 127, &RefineParams { audit_share: 1.0, ..RefineParams::default() });
    let audit = all.refinement.as_ref().unwrap().audit;
    assert!(audit.mismatches > 0, "{audit:?}");
    assert_eq!(differing(&e, &all), 0);
    // A fifth of them is enough: from the first wrong pixel found, running the pixels around
    // each newly found one follows the line to its ends.
    let some = refined(&world, field, 127, &RefineParams { audit_share: 0.2, ..RefineParams::default() });
    let audit = some.refinement.as_ref().unwrap().audit;
    assert!(audit.mismatches > 0 && audit.corrected > 0, "{audit:?}");
    assert!(audit.mismatches < all.refinement.as_ref().unwrap().audit.mismatches, "{audit:?}");
    assert_eq!(differing(&e, &some), 0);
    // The usual 1%: its sample is about 1% of the inherited pixels, as the record says.
    let r = refined(&world, field, 127, &RefineParams::default());
    let refinement = r.refinement.as_ref().unwrap();
    let inherited =
        r.labels.len() - refinement.computed_pixels() + refinement.audit.sample + refinement.audit.around;
    let expected = 0.01 * inherited as f64;
    let sample = refinement.audit.sample as f64;
    assert!((sample - expected).abs() < 4.0 * expected.sqrt() + 1.0, "{sample} sampled of {inherited}");
    let record = refinement.record();
    assert_eq!(record["audit"]["sample"], refinement.audit.sample);
    assert_eq!(record["audit"]["mismatches"], refinement.audit.mismatches);
}

#[test]
fn inherited_pixels_have_no_steps_or_end_point_of_their_own() {
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = Field::new(FieldKind::Corrected, None, 15.0);
    let r = refined(&world, field, 96, &RefineParams::default());
    let mask = r.computed_mask();
    let computed = mask.iter().filter(|&&c| c == 1).count();
    assert_eq!(computed, r.refinement.as_ref().unwrap().computed_pixels());
    assert!(computed > 0 && computed < mask.len() / 2, "{computed} of {}", mask.len());
    let picture = r.picture_steps();
    for (i, &c) in mask.iter().enumerate() {
        let end = &r.finals[i * 2..i * 2 + 2];
        if c == 1 {
            assert!(end.iter().all(|v| v.is_finite()) && picture[i] == r.steps[i]);
        } else {
            assert!(r.steps[i] == 0 && end.iter().all(|v| v.is_nan()));
        }
    }
    // An exact map computed every pixel.
    assert!(exact(&world, field, 24).computed_mask().iter().all(|&c| c == 1));
}

/// A refined picture shades an inherited pixel of the target's basin by steps interpolated
/// across its block: closer to the exact map's steps than its source's, and not constant
/// over a block.
#[test]
fn inherited_pixels_are_shaded_closer_to_the_exact_steps_than_their_source_s() {
    let eight = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    for (kind, seed) in [(FieldKind::Navigation, None), (FieldKind::Corrected, Some(4))] {
        let (world, field) = match seed {
            None => (eight.clone(), Field::new(kind, None, 15.0)),
            Some(m) => (paper_world(5, m, 2).unwrap().world, Field::new(kind, None, 20.0)),
        };
        let (e, r) = (exact(&world, field, 160), refined(&world, field, 160, &RefineParams::default()));
        let (picture, refinement) = (r.picture_steps(), r.refinement.as_ref().unwrap());
        let ln = |s: u32| f64::from(s.max(1)).ln();
        let (mut shaded, mut source, mut n, mut unlike_source) = (0.0, 0.0, 0, 0);
        for i in 0..r.labels.len() {
            if r.computed_mask()[i] == 1 || r.attractor[i] != 0 || e.attractor[i] != 0 {
                continue;
            }
            let from = r.steps[refinement.source_of(i)];
            shaded += (ln(picture[i]) - ln(e.steps[i])).abs();
            source += (ln(from) - ln(e.steps[i])).abs();
            n += 1;
            unlike_source += usize::from(picture[i] != from);
        }
        assert!(n > 1000 && unlike_source > n / 4, "{kind:?}: {unlike_source} of {n} inherited pixels");
        let (shaded, source) = (shaded / n as f64, source / n as f64);
        assert!(
            shaded < 0.8 * source,
            "{kind:?}: mean |ln steps| error {shaded} interpolated, {source} from the source"
        );
    }
}

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn npy_u8(path: &Path) -> (String, Vec<u64>, Vec<u8>) {
    let f = npyz::NpyFile::new(std::io::BufReader::new(std::fs::File::open(path).unwrap())).unwrap();
    (f.dtype().descr().trim_matches('\'').to_string(), f.shape().to_vec(), f.into_vec().unwrap())
}

#[test]
fn the_cli_writes_the_computed_mask_and_records_the_refinement() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let prefix = p("arr");
    let o = navfield(&[
        "basin",
        "worlds/eight.toml",
        "--field",
        "corrected",
        "--k",
        "15",
        "--res",
        "64",
        "--refine",
        "--refine-spacing",
        "4",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        &p("b.png"),
        "--json",
        &p("b.json"),
        "--npy",
        &prefix,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("refined:"));
    let (dtype, shape, mask) = npy_u8(Path::new(&format!("{prefix}.computed.npy")));
    assert_eq!((dtype.as_str(), shape), ("|u1", vec![64, 64]));
    assert!(mask.contains(&0) && mask.contains(&1) && mask.iter().all(|&c| c <= 1));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("b.json")).unwrap()).unwrap();
    let r = &json["refinement"];
    assert_eq!((r["coarse_spacing"].as_u64(), r["margin"].as_u64()), (Some(4), Some(1)));
    assert_eq!(r["computed_pixels"].as_u64(), Some(mask.iter().filter(|&&c| c == 1).count() as u64));
    assert!(r["audit"]["sample"].is_u64() && r["audit"]["mismatches"].is_u64());
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{prefix}.manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["arrays"]["computed"]["file"], "arr.computed.npy");
    assert_eq!(manifest["refinement"]["coarse_spacing"], 4);
    // Without --refine every pixel is computed, and the record says the map was not refined.
    let o = navfield(&[
        "basin",
        "worlds/eight.toml",
        "--field",
        "corrected",
        "--k",
        "15",
        "--res",
        "16",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        &p("e.png"),
        "--json",
        &p("e.json"),
        "--npy",
        &p("e"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, _, mask) = npy_u8(Path::new(&format!("{}.computed.npy", p("e"))));
    assert!(mask.iter().all(|&c| c == 1));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(p("e.json")).unwrap()).unwrap();
    assert!(json["refinement"].is_null());
}

#[test]
fn bad_refinement_flags_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.png");
    let out = out.to_str().unwrap();
    for (extra, mention) in [
        (vec!["--refine", "--refine-spacing", "3"], "power of two"),
        (vec!["--refine", "--refine-spacing", "512"], "power of two"),
        (vec!["--refine", "--refine-spacing", "1"], "power of two"),
        (vec!["--refine", "--refine-margin", "0"], "margin"),
        (vec!["--refine", "--refine-margin", "9"], "margin"),
        (vec!["--refine", "--refine-margin", "-1"], "--refine-margin"),
        (vec!["--refine-spacing", "8"], "--refine"),
        (vec!["--stop-at-equilibria", "maybe"], "--stop-at-equilibria"),
    ] {
        let mut args = vec!["basin", "worlds/eight.toml", "--field", "corrected", "--k", "15", "--res", "16"];
        args.extend(["--backend", "cpu", "--out", out]);
        args.extend(&extra);
        let o = navfield(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(mention), "{extra:?}: {err}");
        assert!(!Path::new(out).exists());
    }
    let o = navfield(&["demo", "--refine", "--refine-margin", "0", "--out", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
}
