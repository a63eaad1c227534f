//! Figures by structure, not by eye: every picture command in every format, SVGs parsed for
//! their text (titles, tick labels, legends) and their vector parts (outlines, paths,
//! markers) with the map embedded at its computed size, PDFs as one vector page.

use std::path::Path;
use std::process::Output;

fn run(args: &[&str]) -> Output {
    let o = std::process::Command::new(crate::common::navfield_bin())
        .args(args)
        .args(["--quiet", "--backend", "cpu"])
        .env_remove("NAVFIELD_BACKEND")
        .output()
        .expect("run navfield");
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The parts of an SVG figure the tests look at.
struct Parsed {
    texts: Vec<String>,
    /// (width, height) of each embedded raster.
    images: Vec<(f64, f64)>,
    paths: usize,
    circles: usize,
    rects: usize,
}

fn parse(path: &Path) -> Parsed {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut p = Parsed { texts: Vec::new(), images: Vec::new(), paths: 0, circles: 0, rects: 0 };
    for n in doc.descendants().filter(|n| n.is_element()) {
        let num = |a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
        match n.tag_name().name() {
            // A wrapped text's lines are its tspans: the text as written, lines joined.
            "text" => p.texts.push(
                n.descendants()
                    .filter_map(|d| d.text().filter(|_| d.is_text()))
                    .collect::<Vec<_>>()
                    .join(" ")
                    .trim()
                    .to_string(),
            ),
            "image" => p.images.push((num("width"), num("height"))),
            "path" => p.paths += 1,
            "circle" => p.circles += 1,
            "rect" => p.rects += 1,
            _ => {}
        }
    }
    p
}

const BASIN: [&str; 6] = ["basin", "worlds/flat.toml", "--field", "navigation", "--k", "10"];

#[test]
fn a_basin_map_as_svg_is_vector_around_its_raster() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.svg");
    let mut args = BASIN.to_vec();
    args.extend(["--res", "120x80", "--out", out.to_str().unwrap()]);
    run(&args);
    let svg = parse(&out);
    // The map at its computed resolution (a wider box, never a stretched world), and the
    // colour bar's strip: nothing else is raster.
    assert!(svg.images.contains(&(120.0, 80.0)), "{:?}", svg.images);
    assert_eq!(svg.images.len(), 2, "{:?}", svg.images);
    let has = |s: &str| svg.texts.iter().any(|t| t == s);
    assert!(has("navigation basins, k = 10, outer barrier on"), "{:?}", svg.texts);
    // The flat world's workspace is 20 in radius: a 3:2 box of it spans -30..30 in x.
    for tick in ["\u{2212}20", "0", "20", "x", "y"] {
        assert!(has(tick), "{tick}: {:?}", svg.texts);
    }
    assert!(svg.texts.iter().any(|t| t.starts_with("target's basin")), "{:?}", svg.texts);
    assert!(svg.texts.iter().any(|t| t.starts_with("min 1 (")), "{:?}", svg.texts);
    assert!(
        has("red square: a spurious stable equilibrium") && has("white disc: the target"),
        "{:?}",
        svg.texts
    );
    // Outlines of the workspace and the obstacle as paths; the target as a circle.
    assert!(svg.paths >= 1 && svg.circles >= 1, "{} paths, {} circles", svg.paths, svg.circles);
}

#[test]
fn trajectories_are_drawn_and_explained_as_vectors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.svg");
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
        "12,5",
        "--res",
        "64",
        "--plot",
        out.to_str().unwrap(),
    ]);
    let svg = parse(&out);
    let has = |s: &str| svg.texts.iter().any(|t| t == s);
    assert!(has("black dot: a trajectory's start"), "{:?}", svg.texts);
    // Behind the flat obstacle the navigation flow stalls; the other start reaches the target.
    assert!(has("white star: stalled") && has("small white disc: reached the target"), "{:?}", svg.texts);
    assert!(!svg.texts.iter().any(|t| t.starts_with("red square")), "{:?}", svg.texts);
    assert!(has(navfield::render::field::FIELD_CAPTION), "{:?}", svg.texts);
    // The two paths (each a black line under a white one) and the outlines.
    assert!(svg.paths >= 5, "{} paths", svg.paths);
}

#[test]
fn pdfs_are_one_vector_page_with_the_record() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.pdf");
    let mut args = BASIN.to_vec();
    args.extend(["--res", "32", "--out", out.to_str().unwrap()]);
    run(&args);
    let bytes = std::fs::read(&out).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(bytes.starts_with(b"%PDF-"));
    // One page object (not counting the page tree, "/Type /Pages").
    let pages = text.match_indices("/Type /Page").filter(|(i, _)| !text[i + 11..].starts_with('s')).count();
    assert_eq!(pages, 1);
    assert!(text.contains("/Count 1"));
    // Text is embedded as a font, not drawn as pixels.
    assert!(text.contains("/FontFile2") || text.contains("/FontFile3"), "no embedded font");
    assert!(text.contains("basin picture"));
}

#[test]
fn the_demo_letters_its_panels_in_any_format() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    run(&["demo", "--res", "24", "--format", "svg", "--out", out.to_str().unwrap()]);
    let svg = parse(&out.join("figure3.svg"));
    for letter in ["(a)", "(b)", "(c)", "(d)"] {
        assert!(svg.texts.iter().any(|t| t == letter), "{letter}");
    }
    assert!(svg.texts.iter().any(|t| t == "corrected basins, k = 15, outer barrier off"), "{:?}", svg.texts);
    // Four maps and their colour bars (two log10 |g| bars, two step bars).
    assert_eq!(svg.images.iter().filter(|i| **i == (24.0, 24.0)).count(), 4, "{:?}", svg.images);
    for name in ["field-navigation.svg", "basin-corrected.svg"] {
        assert!(out.join(name).exists(), "{name}");
    }
}

#[test]
fn slices_name_their_plane_and_mark_an_off_plane_target_apart() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.svg");
    run(&[
        "field",
        "worlds/ellipsoids3d.toml",
        "--field",
        "navigation",
        "--k",
        "20",
        "--slice",
        "xy@0,0,5",
        "--res",
        "48",
        "--width",
        "7in",
        "--out",
        out.to_str().unwrap(),
    ]);
    let svg = parse(&out);
    assert!(svg.texts.iter().any(|t| t.ends_with("plane x-y at z = 5")), "{:?}", svg.texts);
    assert!(
        svg.texts.iter().any(|t| t.contains("projection") && t.contains("off the plane")),
        "{:?}",
        svg.texts
    );
}

#[test]
fn equilibria_and_critical_points_are_marked_by_type() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("e.svg");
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
        "7in",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let svg = parse(&plot);
    let has = |s: &str| svg.texts.iter().any(|t| t == s);
    // Behind the flat obstacle: one spurious minimum between two saddles.
    assert!(has("red square: a stable spurious equilibrium (1)"), "{:?}", svg.texts);
    assert!(has("white triangle: a saddle (2)"), "{:?}", svg.texts);
    assert!(has("navigation field and its equilibria, k = 10, outer barrier on"), "{:?}", svg.texts);
    let potential = dir.path().join("p.svg");
    run(&[
        "field",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--potential",
        "--res",
        "64",
        "--out",
        potential.to_str().unwrap(),
    ]);
    let svg = parse(&potential);
    assert!(svg.texts.iter().any(|t| t == "red square: a spurious minimum (1)"), "{:?}", svg.texts);
    // The corrected field has no spurious minimum there; its equilibria are marked on request.
    let field = dir.path().join("f.svg");
    run(&[
        "field",
        "worlds/flat.toml",
        "--field",
        "corrected",
        "--k",
        "10",
        "--equilibria",
        "--res",
        "64",
        "--out",
        field.to_str().unwrap(),
    ]);
    let svg = parse(&field);
    assert!(!svg.texts.iter().any(|t| t.starts_with("red square")), "{:?}", svg.texts);
    assert!(svg.texts.iter().any(|t| t.starts_with("white triangle: a saddle")), "{:?}", svg.texts);
}

#[test]
fn the_continuation_plot_shows_branches_fractions_and_the_critical_k() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, plot) = (dir.path().join("c.csv"), dir.path().join("c.svg"));
    run(&[
        "continue",
        "worlds/flat.toml",
        "--field",
        "corrected",
        "--outer-barrier",
        "on",
        "--k",
        "1..12:1",
        "--res",
        "24",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let texts = parse(&plot).texts;
    for label in ["basin fractions", "equilibria", "distance to the target", "target", "saddle"] {
        assert!(texts.iter().any(|t| t == label), "{label}: {texts:?}");
    }
    // The printed and the drawn critical k agree.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c.csv.json")).unwrap()).unwrap();
    match json["critical_k"]["k_star"].as_f64() {
        Some(k) if json["critical_k"]["status"] == "found" => {
            let drawn = format!("k* = {}", navfield::numbers::fmt_sig(k, 6));
            assert!(texts.contains(&drawn), "{drawn}: {texts:?}")
        }
        _ => assert!(!texts.iter().any(|t| t.starts_with("k* = ")), "{}", json["critical_k"]),
    }
    let bad = std::process::Command::new(crate::common::navfield_bin())
        .args(["continue", "worlds/flat.toml", "--field", "navigation", "--k", "1..3:1", "--out"])
        .arg(&csv)
        .args(["--plot", "c.gif"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains(".png, .svg or .pdf"));
}
