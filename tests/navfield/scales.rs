//! One meaning per mark and comparable scales (issue 26, 3 and 4): `--scale-from` and the
//! explicit ends reproduce a recorded range exactly, a refined map records the exact map's
//! steps range, colour bars carry three or more round ticks with a caption, a red square
//! means a spurious minimum in every legend, and no figure's text writes "e0" or "20.0".

use std::path::Path;
use std::process::Output;

use navfield::render::basin::{STEPS_CAPTION, log_ticks};
use navfield::render::field::FIELD_CAPTION;
use navfield::render::legend::bar_ticks;

fn navfield(args: &[&str]) -> Output {
    std::process::Command::new(crate::common::navfield_bin())
        .args(args)
        .args(["--quiet", "--backend", "cpu"])
        .env_remove("NAVFIELD_BACKEND")
        .output()
        .expect("run navfield")
}

fn run(args: &[&str]) {
    let o = navfield(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The texts of an SVG figure, in drawing order.
fn texts(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.is_element() && n.tag_name().name() == "text")
        // A wrapped text's lines are its tspans: the text as written, lines joined.
        .map(|n| {
            let parts: Vec<&str> = n.descendants().filter(|d| d.is_text()).filter_map(|d| d.text()).collect();
            parts.join(" ").trim().to_string()
        })
        .collect()
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

const FLAT: [&str; 4] = ["worlds/flat.toml", "--k", "10", "--res"];

#[test]
fn scale_from_and_explicit_ends_reproduce_a_recorded_range_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let basin = |field: &str, extra: &[&str], json: &str| {
        let mut a = vec!["basin"];
        a.extend(FLAT);
        a.extend(["48", "--field", field, "--json", json, "--out"]);
        let out = p(d, &format!("{json}.png"));
        a.push(&out);
        a.extend(extra);
        run(&a);
    };
    let (a, b, c) = (p(d, "a.json"), p(d, "b.json"), p(d, "c.json"));
    basin("navigation", &[], &a);
    basin("corrected", &["--scale-from", &a], &b);
    let (ra, rb) = (&json(Path::new(&a))["steps_range"], &json(Path::new(&b))["steps_range"]);
    assert_eq!(ra.to_string(), rb.to_string());
    let ra = ra.as_array().unwrap();
    assert!(ra[0].as_f64().unwrap() >= 1.0 && ra[1].as_f64().unwrap() > ra[0].as_f64().unwrap(), "{ra:?}");
    // The corrected map's own range differs, so the equality above is the flag's doing.
    basin("corrected", &[], &c);
    assert_ne!(json(Path::new(&c))["steps_range"].to_string(), rb.to_string());
    basin("corrected", &["--steps-range", "100,2500.5"], &c);
    assert_eq!(json(Path::new(&c))["steps_range"], serde_json::json!([100.0, 2500.5]));

    let field = |field: &str, extra: &[&str], json: &str| {
        let mut a = vec!["field"];
        a.extend(FLAT);
        let out = p(d, &format!("{json}.svg"));
        a.extend(["40", "--field", field, "--json", json, "--out", &out]);
        a.extend(extra);
        run(&a);
    };
    let (fa, fb) = (p(d, "fa.json"), p(d, "fb.json"));
    field("navigation", &[], &fa);
    field("corrected", &["--scale-from", &fa], &fb);
    let (ra, rb) = (&json(Path::new(&fa))["log10_g_range"], &json(Path::new(&fb))["log10_g_range"]);
    assert_eq!(ra.to_string(), rb.to_string());
    field("corrected", &["--vmin", "-3.25", "--vmax", "27"], &fb);
    assert_eq!(json(Path::new(&fb))["log10_g_range"], serde_json::json!([-3.25, 27.0]));
    // One end alone: the other is the picture's own.
    field("navigation", &["--vmax", "40"], &fb);
    let r = json(Path::new(&fb))["log10_g_range"].clone();
    assert_eq!((r[0].clone(), r[1].as_f64()), (json(Path::new(&fa))["log10_g_range"][0].clone(), Some(40.0)));
}

#[test]
fn a_refined_map_records_the_exact_map_s_steps_range() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let range = |extra: &[&str]| -> (f64, f64) {
        let (out, png) = (p(d, "m.json"), p(d, "m.png"));
        let mut a = vec!["basin", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "256"];
        a.extend(["--json", &out, "--out", &png]);
        a.extend(extra);
        run(&a);
        let r = json(Path::new(&out))["steps_range"].clone();
        (r[0].as_f64().unwrap(), r[1].as_f64().unwrap())
    };
    let exact = range(&[]);
    let refined = range(&["--refine"]);
    // The percentiles of the computed step counts, each standing for the pixels it was
    // copied to: within a few percent of the exact map's at both ends (interpolating
    // between block corners, as the picture shades, pulled the upper end 14% in).
    for (e, r) in [(exact.0, refined.0), (exact.1, refined.1)] {
        assert!((r / e - 1.0).abs() < 0.05, "exact {exact:?}, refined {refined:?}");
    }
}

#[test]
fn colour_bars_have_three_or_more_round_ticks() {
    let mut draws = crate::common::Draws::new(26);
    for _ in 0..3000 {
        let lo = draws.uniform(-50.0, 50.0);
        let span = 10f64.powf(draws.uniform(-5.0, 3.0));
        let ticks = bar_ticks((lo, lo + span));
        assert!((3..=10).contains(&ticks.len()), "{lo} {span}: {ticks:?}");
        assert!(ticks.iter().all(|(t, _)| (-1e-12..=1.0 + 1e-12).contains(t)), "{ticks:?}");
        let lo = 10f64.powf(draws.uniform(0.0, 4.0));
        let ratio = 10f64.powf(draws.uniform(0.001, 4.0));
        let ticks = log_ticks((lo, lo * ratio));
        assert!((3..=7).contains(&ticks.len()), "{lo} {ratio}: {ticks:?}");
        assert!(ticks.iter().all(|(t, _)| *t >= lo && *t <= lo * ratio), "{lo} {ratio}: {ticks:?}");
        assert!(ticks.windows(2).all(|w| w[0].0 < w[1].0 && w[0].1 != w[1].1), "{ticks:?}");
    }
    // In the figures: the caption, then the bar's labels.
    let dir = tempfile::tempdir().unwrap();
    let (b, f) = (p(dir.path(), "b.svg"), p(dir.path(), "f.svg"));
    run(&["basin", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "96", "--out", &b]);
    run(&["field", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "96", "--out", &f]);
    for (svg, caption) in [(&b, STEPS_CAPTION), (&f, FIELD_CAPTION)] {
        let t = texts(Path::new(svg));
        let at = t.iter().position(|s| s == caption).unwrap_or_else(|| panic!("{caption}: {t:?}"));
        let numeric =
            t[at + 1..].iter().take_while(|s| s.replace('\u{2212}', "-").parse::<f64>().is_ok()).count();
        assert!(numeric >= 3, "{caption}: {t:?}");
    }
}

#[test]
fn a_red_square_means_a_spurious_minimum_in_every_legend() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let demo = p(d, "demo");
    run(&["demo", "--res", "48", "--format", "svg", "--out", &demo]);
    // An agent below the flat wall stalls at the spurious minimum behind it.
    let sim = p(d, "sim.svg");
    run(&[
        "simulate",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--start",
        "0,-15",
        "--start",
        "10,10",
        "--res",
        "64",
        "--plot",
        &sim,
    ]);
    let eq = p(d, "eq.svg");
    // Its title is the longest: wider than a column at 8 pt.
    run(&[
        "equilibria",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--res",
        "64",
        "--width",
        "5in",
        "--plot",
        &eq,
    ]);
    let basin = p(d, "basin.svg");
    run(&["basin", "worlds/flat.toml", "--field", "navigation", "--k", "10", "--res", "64", "--out", &basin]);
    let mut squares = 0;
    let mut stars = 0;
    for f in ["figure3.svg", "field-navigation.svg", "basin-navigation.svg"]
        .map(|n| Path::new(&demo).join(n))
        .into_iter()
        .chain([&sim, &eq, &basin].map(|s| Path::new(s).to_path_buf()))
    {
        for t in texts(&f) {
            if t.starts_with("red square") {
                squares += 1;
                assert!(t.contains("spurious"), "{}: {t}", f.display());
            }
            stars += usize::from(t == "white star: stalled");
        }
    }
    assert!(squares >= 4, "{squares}");
    // figure3 and its field panel, and the trajectory picture.
    assert!(stars >= 3, "{stars}");
}

#[test]
fn no_figure_text_writes_e0_or_a_trailing_zero_decimal() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let figures = [p(d, "b.svg"), p(d, "f.svg"), p(d, "phi.svg")];
    let eight = ["worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "80", "--out"];
    let with = |cmd: &str, out: &str, extra: &[&str]| {
        let mut a = vec![cmd];
        a.extend(eight);
        a.push(out);
        a.extend(extra);
        run(&a);
    };
    with("basin", &figures[0], &[]);
    with("field", &figures[1], &[]);
    with("field", &figures[2], &["--potential"]);
    let bad = regex_lite(r"e0|\d\.0+(?:[^0-9]|$)");
    let mut all = Vec::new();
    for f in &figures {
        all.extend(texts(Path::new(f)));
    }
    let offending: Vec<&String> = all.iter().filter(|t| bad(t)).collect();
    assert!(offending.is_empty(), "{offending:?}");
    // The potential's title and legend write φ, not "phi".
    let phi = texts(Path::new(&figures[2]));
    assert!(
        phi.iter().any(|t| t.contains("ln \u{3c6}\u{2096}")) && !phi.iter().any(|t| t.contains("phi")),
        "{phi:?}"
    );
}

/// A matcher for the two patterns above, without a regex crate: "e0" anywhere, or a number
/// whose decimals are all zeros ("20.0", "3.00%").
fn regex_lite(_: &str) -> impl Fn(&str) -> bool {
    |s: &str| {
        if s.contains("e0") {
            return true;
        }
        let b = s.as_bytes();
        (1..b.len()).any(|i| {
            b[i] == b'.' && b[i - 1].is_ascii_digit() && {
                let zeros = b[i + 1..].iter().take_while(|&&c| c == b'0').count();
                zeros > 0 && !b.get(i + 1 + zeros).is_some_and(|c| c.is_ascii_digit())
            }
        })
    }
}

#[test]
fn bad_scales_are_refused_with_one_line_and_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = p(d, "x.png");
    let summary = p(d, "s.json");
    std::fs::write(&summary, r#"{"grid": {}}"#).unwrap();
    let notjson = p(d, "n.json");
    std::fs::write(&notjson, "steps").unwrap();
    let missing = p(d, "missing.json");
    let field =
        ["field", "worlds/flat.toml", "--field", "navigation", "--k", "10", "--res", "16", "--out", &out];
    let basin =
        ["basin", "worlds/flat.toml", "--field", "navigation", "--k", "10", "--res", "16", "--out", &out];
    let prefix = p(d, "tile");
    let tile = ["basin", "worlds/flat.toml", "--field", "navigation", "--k", "10", "--res", "16"];
    let tile = [&tile[..], &["--tile", "0/2", "--npy", &prefix, "--steps-range", "1,10"]].concat();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (tile, "merge-basin"),
        ([&field[..], &["--vmin", "5", "--vmax", "3"]].concat(), "below its upper"),
        ([&field[..], &["--vmin", "nan"]].concat(), "not a colour range's end"),
        ([&field[..], &["--vmin", "1", "--scale-from", &summary]].concat(), "cannot be used with"),
        ([&field[..], &["--scale-from", &summary]].concat(), "holds no log10_g_range"),
        ([&field[..], &["--scale-from", &notjson]].concat(), "not JSON"),
        ([&field[..], &["--scale-from", &missing]].concat(), "missing.json"),
        ([&field[..], &["--potential", "--vmax", "3"]].concat(), "quantile"),
        ([&basin[..], &["--steps-range", "0,100"]].concat(), "above 0"),
        ([&basin[..], &["--steps-range", "500,100"]].concat(), "below its upper"),
        ([&basin[..], &["--steps-range", "100"]].concat(), "LO,HI"),
        ([&basin[..], &["--scale-from", &summary]].concat(), "holds no steps_range"),
    ];
    for (args, says) in cases {
        let o = navfield(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.lines().count() == 1 && err.contains(says),
            "{args:?}: {err}"
        );
        assert!(!Path::new(&out).exists(), "{args:?}");
    }
}
