//! Figures sized for print (`--width`, `--font-pt`): every figure rendered at a column's
//! width (3.5 in) and a page's (7 in), in each format. The SVG is `width` wide in points and
//! every text in it prints at 7 pt or more; the PDF's MediaBox is `width` wide; the PNG's
//! pHYs chunk gives `width` at its pixel count, at 300 dpi or more.

use std::path::Path;
use std::process::{Command, Output};

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn ok(args: &[&str]) {
    let o = navfield(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// The figure commands, each writing its picture to `out`.
fn commands(out: &str) -> Vec<Vec<String>> {
    let eight = "worlds/eight.toml";
    let base = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    vec![
        base(&["basin", eight, "--field", "navigation", "--k", "15", "--res", "40", "--out", out]),
        base(&[
            "basin",
            eight,
            "--field",
            "navigation",
            "--k",
            "15",
            "--res",
            "40",
            "--refine",
            "--out",
            out,
        ]),
        base(&["field", eight, "--field", "corrected", "--k", "15", "--res", "40", "--out", out]),
        base(&[
            "field",
            eight,
            "--field",
            "navigation",
            "--k",
            "15",
            "--res",
            "40",
            "--potential",
            "--out",
            out,
        ]),
        base(&["simulate", eight, "--field", "navigation", "--k", "15", "--start", "0,17", "--plot", out]),
        base(&["equilibria", eight, "--field", "navigation", "--k", "15", "--plot", out]),
        base(&[
            "continue",
            eight,
            "--field",
            "navigation",
            "--k",
            "1..4:1",
            "--res",
            "12",
            "--plot",
            out,
            "--out",
            &format!("{out}.csv"),
        ]),
        base(&[
            "sweep",
            "--m",
            "2",
            "--k",
            "20",
            "--trials",
            "3",
            "--max-steps",
            "500",
            "--plot",
            out,
            "--out",
            &format!("{out}.csv"),
        ]),
    ]
}

/// The SVG's printed width in points, and the smallest text in points as printed: each
/// `font-size` times the scale of the groups and viewports around it, times the document's
/// points per user unit.
pub fn svg_print_sizes(svg: &str) -> (f64, f64) {
    let doc = roxmltree::Document::parse(svg).expect("the SVG parses");
    let root = doc.root_element();
    let width_pt: f64 =
        root.attribute("width").and_then(|w| w.strip_suffix("pt")).expect("width in pt").parse().unwrap();
    let view: Vec<f64> = root.attribute("viewBox").unwrap().split(' ').map(|v| v.parse().unwrap()).collect();
    let pt_per_unit = width_pt / view[2];
    let mut least = f64::INFINITY;
    for node in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let size: f64 = node.attribute("font-size").expect("font-size").parse().unwrap();
        let mut scale = 1.0;
        for a in node.ancestors().skip(1) {
            if a == root {
                break;
            }
            if let Some(t) = a.attribute("transform")
                && let Some(s) = t.split("scale(").nth(1)
            {
                scale *= s.trim_end_matches(')').parse::<f64>().unwrap();
            }
            if a.has_tag_name("svg")
                && let (Some(w), Some(v)) = (a.attribute("width"), a.attribute("viewBox"))
            {
                let vw: f64 = v.split(' ').nth(2).unwrap().parse().unwrap();
                scale *= w.parse::<f64>().unwrap() / vw;
            }
        }
        least = least.min(size * scale * pt_per_unit);
    }
    (width_pt, least)
}

/// The PDF's MediaBox width in points.
pub fn pdf_width(pdf: &[u8]) -> f64 {
    let text = String::from_utf8_lossy(pdf);
    let at = text.find("/MediaBox [").expect("a MediaBox") + "/MediaBox [".len();
    let fields: Vec<f64> =
        text[at..].split(']').next().unwrap().split_whitespace().map(|v| v.parse().unwrap()).collect();
    fields[2] - fields[0]
}

/// The PNG's width in pixels and its pHYs resolution in pixels per inch.
pub fn png_width_and_dpi(png: &[u8]) -> (u32, f64) {
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    let dims = info.pixel_dims.expect("a pHYs chunk");
    assert_eq!(dims.unit, png::Unit::Meter);
    (info.width, f64::from(dims.xppu) * 0.0254)
}

fn assert_printed(dir: &Path, name: &str, width_in: f64, what: &str) {
    let width_pt = width_in * 72.0;
    let path = |ext: &str| dir.join(format!("{name}.{ext}"));
    let (w, least) = svg_print_sizes(&std::fs::read_to_string(path("svg")).unwrap());
    assert!((w - width_pt).abs() < 1e-6, "{what}: SVG {w} pt wide, asked {width_pt}");
    // To the SVG's four decimals of a font size.
    assert!(least >= 7.0 - 1e-3, "{what}: a text prints at {least:.4} pt");
    let maps = assert_legend_off_the_map(&std::fs::read_to_string(path("svg")).unwrap(), what);
    let plot = what.contains("\"continue\"") || what.contains("\"sweep\"");
    assert_eq!(maps > 0, !plot, "{what}: {maps} maps");
    let pdf = pdf_width(&std::fs::read(path("pdf")).unwrap());
    assert!((pdf - width_pt).abs() < 0.01, "{what}: PDF {pdf} pt wide");
    let (px, dpi) = png_width_and_dpi(&std::fs::read(path("png")).unwrap());
    assert!(dpi >= 299.5, "{what}: {dpi} dpi");
    assert!((f64::from(px) / dpi - width_in).abs() < 2e-3 * width_in, "{what}: {px} px at {dpi} dpi");
}

#[test]
fn every_figure_prints_at_its_width_with_text_of_7_pt_or_more() {
    let dir = tempfile::tempdir().unwrap();
    // None: the command's default, a column for one map, a page for the two-panel plots.
    for (width, flags) in [
        (None, vec![]),
        (Some(7.0), vec!["--width", "7in"]),
        (Some(3.5), vec!["--width", "88.9mm", "--font-pt", "7"]),
    ] {
        for (c, _) in commands("x").iter().enumerate() {
            let name = format!("f{c}-{}", flags.len());
            for ext in ["svg", "pdf", "png"] {
                let out = dir.path().join(format!("{name}.{ext}")).to_str().unwrap().to_string();
                let mut args = commands(&out)[c].clone();
                args.extend(["--backend", "cpu", "--quiet"].map(String::from));
                args.extend(flags.iter().map(|s| s.to_string()));
                ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
            }
            let command = &commands("x")[c];
            let plot = ["continue", "sweep"].contains(&command[0].as_str());
            let width = width.unwrap_or(if plot { 7.0 } else { 3.5 });
            assert_printed(dir.path(), &name, width, &format!("{command:?} {flags:?}"));
        }
    }
}

#[test]
fn the_demo_prints_figure3_at_the_page_width_and_its_panels_at_a_column() {
    let dir = tempfile::tempdir().unwrap();
    for format in ["svg", "pdf", "png"] {
        let out = dir.path().join("demo").to_str().unwrap().to_string();
        ok(&["demo", "--res", "32", "--out", &out, "--format", format, "--quiet", "--backend", "cpu"]);
    }
    let demo = dir.path().join("demo");
    assert_printed(&demo, "figure3", 7.0, "figure3");
    // At a column too, the four panels at 1.6 in.
    for format in ["svg", "pdf", "png"] {
        let out = dir.path().join("narrow").to_str().unwrap().to_string();
        ok(&[
            "demo",
            "--res",
            "32",
            "--width",
            "3.5in",
            "--out",
            &out,
            "--format",
            format,
            "--quiet",
            "--backend",
            "cpu",
        ]);
    }
    assert_printed(&dir.path().join("narrow"), "figure3", 3.5, "figure3 at 3.5 in");
    // Each panel alone: a column of the page after the gaps, with the same text.
    let (w, least) = svg_print_sizes(&std::fs::read_to_string(demo.join("basin-navigation.svg")).unwrap());
    assert!((w - (504.0 - 3.0 * 8.0) / 2.0).abs() < 1e-6 && least >= 7.0, "{w} {least}");
}

#[test]
fn sizes_out_of_range_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.svg").to_str().unwrap().to_string();
    for (flags, mention) in [
        (vec!["--width", "3.5"], "with its unit"),
        (vec!["--width", "0.5in"], "outside"),
        (vec!["--width=-3in"], "with its unit"),
        (vec!["--width", "nanin"], "with its unit"),
        (vec!["--font-pt", "6"], "outside 7 to 72"),
        (vec!["--font-pt", "inf"], "outside 7 to 72"),
        (vec!["--width", "1in", "--font-pt", "40"], "wider than --width"),
    ] {
        let mut args = vec![
            "basin",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--res",
            "16",
            "--backend",
            "cpu",
            "--out",
            &out,
        ];
        args.extend(&flags);
        let o = navfield(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.trim_end().lines().count() == 1 && err.contains(mention),
            "{flags:?}: {err}"
        );
        assert!(!Path::new(&out).exists());
    }
}

#[test]
fn svg_text_as_paths_holds_no_text_and_the_same_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    for (name, mode) in [("t.svg", "text"), ("p.svg", "paths")] {
        ok(&[
            "basin",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--res",
            "24",
            "--quiet",
            "--out",
            &out(name),
            "--svg-text",
            mode,
        ]);
    }
    let text = std::fs::read_to_string(out("t.svg")).unwrap();
    let paths = std::fs::read_to_string(out("p.svg")).unwrap();
    assert!(text.contains("<text"));
    assert!(!paths.contains("<text") && paths.contains("<path"));
    let doc = roxmltree::Document::parse(&paths).unwrap();
    let root = doc.root_element();
    // usvg writes lengths in CSS pixels, 96 an inch: 3.5 in either way.
    let w = root.attribute("width").unwrap();
    let w_pt = match w.strip_suffix("pt") {
        Some(pt) => pt.parse::<f64>().unwrap(),
        None => 0.75 * w.trim_end_matches("px").parse::<f64>().unwrap(),
    };
    assert!((w_pt - 252.0).abs() < 1e-2, "{w}");
}

/// No legend box meets a map box of the same panel (the map figures mark both; the plots'
/// legends are checked against their data in plots.rs). Boxes are compared in the
/// coordinates of the group they lie in, so each panel of figure3 on its own.
fn assert_legend_off_the_map(svg: &str, what: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let mut maps = 0;
    let bounds = |n: roxmltree::Node| {
        let at = |a: &str| n.attribute(a).unwrap().parse::<f64>().unwrap();
        (at("x"), at("y"), at("x") + at("width"), at("y") + at("height"))
    };
    for map in doc.descendants().filter(|n| n.attribute("data-role") == Some("map")) {
        maps += 1;
        let parent = map.parent().unwrap();
        let m = bounds(map);
        for legend in parent.children().filter(|n| n.attribute("data-role") == Some("legend-box")) {
            let l = bounds(legend);
            let overlap = l.0 < m.2 && m.0 < l.2 && l.1 < m.3 && m.1 < l.3;
            assert!(!overlap, "{what}: legend {l:?} over the map {m:?}");
        }
    }
    maps
}
