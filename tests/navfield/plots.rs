//! The continuation and sweep plots as a reader of a paper sees them, checked on their SVG:
//! laid out in points at the page's width, every text at least 7 pt, legends beside the
//! data and never on it, tick labels at round values written plainly, and the continuation's
//! legends complete (every stable branch, every outcome by name, k* drawn as plotted).

use std::path::Path;

/// The commands' plots are laid out at a page's width, 7 in, in points.
const PAGE: f64 = 504.0;

/// An axis-aligned box: left, top, right, bottom, in the figure's points.
type Box2 = (f64, f64, f64, f64);

fn run(args: &[&str]) {
    let o = std::process::Command::new(crate::common::navfield_bin())
        .args(args)
        .args(["--quiet", "--backend", "cpu"])
        .env_remove("NAVFIELD_BACKEND")
        .output()
        .expect("run navfield");
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().unwrap_or_else(|_| panic!("a number: {t:?} in {s:?}")))
        .collect()
}

/// The translation the element's ancestors apply (the plots use no other transform on
/// data or legends).
fn offset(n: roxmltree::Node) -> (f64, f64) {
    let mut at = (0.0, 0.0);
    for a in n.ancestors().filter(|a| a.is_element()) {
        if let Some(t) = a.attribute("transform") {
            if let Some(inner) = t.strip_prefix("translate(").and_then(|t| t.strip_suffix(')')) {
                let v = numbers(inner);
                at = (at.0 + v[0], at.1 + v.get(1).copied().unwrap_or(0.0));
            } else {
                assert!(
                    a.attribute("data-role").is_none(),
                    "a transform {t} on a {:?} group",
                    a.attribute("data-role")
                );
            }
        }
    }
    at
}

fn has_role(n: roxmltree::Node, role: &str) -> bool {
    n.ancestors().any(|a| a.attribute("data-role") == Some(role))
}

/// The box a drawn element covers (its geometry, without stroke), in figure points.
fn bounds(n: roxmltree::Node) -> Option<Box2> {
    let num = |a: &str| n.attribute(a).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    let points: Vec<(f64, f64)> = match n.tag_name().name() {
        "rect" => {
            let (x, y) = (num("x"), num("y"));
            vec![(x, y), (x + num("width"), y + num("height"))]
        }
        "circle" => {
            let (x, y, r) = (num("cx"), num("cy"), num("r"));
            vec![(x - r, y - r), (x + r, y + r)]
        }
        "polygon" => numbers(n.attribute("points")?).chunks(2).map(|p| (p[0], p[1])).collect(),
        "path" => {
            let d = n.attribute("d")?;
            assert!(d.chars().all(|c| "ML .-0123456789".contains(c)), "a path of lines only: {d}");
            numbers(d).chunks(2).map(|p| (p[0], p[1])).collect()
        }
        _ => return None,
    };
    let (dx, dy) = offset(n);
    let fold = |f: fn(f64, f64) -> f64, init: f64, pick: fn(&(f64, f64)) -> f64| {
        points.iter().map(pick).fold(init, f)
    };
    Some((
        fold(f64::min, f64::INFINITY, |p| p.0) + dx,
        fold(f64::min, f64::INFINITY, |p| p.1) + dy,
        fold(f64::max, f64::NEG_INFINITY, |p| p.0) + dx,
        fold(f64::max, f64::NEG_INFINITY, |p| p.1) + dy,
    ))
}

fn overlap(a: Box2, b: Box2) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// What the checks need from a plot's SVG.
struct Plot {
    /// The viewBox's width: the figure's width in points.
    width: f64,
    /// Every text with its font size and whether it is in a legend.
    texts: Vec<(String, f64, bool)>,
    /// Each panel's x and y tick labels.
    ticks: Vec<(Vec<String>, Vec<String>)>,
    /// The boxes of the plotted marks, bars and areas.
    data: Vec<Box2>,
    /// The legends' boxes.
    legends: Vec<Box2>,
    /// The dash patterns of the dashed data lines, and of the dashed legend keys.
    dashes: (Vec<String>, Vec<String>),
}

fn parse(path: &Path) -> Plot {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let view = numbers(doc.root_element().attribute("viewBox").expect("a viewBox"));
    let mut p = Plot {
        width: view[2],
        texts: Vec::new(),
        ticks: Vec::new(),
        data: Vec::new(),
        legends: Vec::new(),
        dashes: (Vec::new(), Vec::new()),
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        let role = n.attribute("data-role");
        if n.tag_name().name() == "text" {
            let size = n.attribute("font-size").and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
            // A wrapped text's lines are its tspans: the text as written, lines joined.
            let s = text_of(n);
            if has_role(n, "legend") {
                // Its anchor point lies in the legend's box.
                let (dx, dy) = offset(n);
                let at = (
                    n.attribute("x").unwrap().parse::<f64>().unwrap() + dx,
                    n.attribute("y").unwrap().parse::<f64>().unwrap() + dy,
                );
                let b = p.legends.last().copied().expect("the legend's box comes first");
                assert!(
                    at.0 >= b.0 - 0.01 && at.0 <= b.2 + 0.01 && at.1 >= b.1 - 0.01 && at.1 <= b.3 + 0.01,
                    "{s} at {at:?} outside {b:?}"
                );
            }
            p.texts.push((s, size, has_role(n, "legend")));
        }
        if role == Some("panel") {
            let labels = |axis: &str| -> Vec<String> {
                n.descendants()
                    .filter(|g| g.attribute("data-role") == Some(axis))
                    .flat_map(|g| g.descendants().filter(|t| t.tag_name().name() == "text"))
                    .map(text_of)
                    .collect()
            };
            p.ticks.push((labels("ticks-x"), labels("ticks-y")));
        }
        if role == Some("legend-box") {
            p.legends.push(bounds(n).unwrap());
        }
        if has_role(n, "data")
            && let Some(b) = bounds(n)
        {
            p.data.push(b);
        }
        if let Some(dash) = n.attribute("stroke-dasharray") {
            if has_role(n, "data") {
                p.dashes.0.push(dash.to_string());
            } else if has_role(n, "legend") {
                p.dashes.1.push(dash.to_string());
            }
        }
    }
    p
}

/// The checks every plot passes; `width` in points.
fn check_print(p: &Plot, panels: usize, width: f64) {
    assert_eq!(p.width, width);
    for (s, size, _) in &p.texts {
        assert!(*size >= 7.0, "{s:?} at {size} pt");
    }
    assert!(!p.legends.is_empty() && !p.data.is_empty());
    for l in &p.legends {
        assert!(l.2 > l.0 && l.3 > l.1, "an empty legend box {l:?}");
        for d in &p.data {
            assert!(!overlap(*l, *d), "the legend {l:?} covers data at {d:?}");
        }
    }
    assert_eq!(p.ticks.len(), panels);
    for (x, y) in &p.ticks {
        for axis in [x, y] {
            assert!(axis.len() >= 3, "{axis:?}");
            for t in axis {
                assert!(!t.contains('e') && !t.ends_with(".0"), "{t:?}");
                assert!(t.replace('\u{2212}', "-").parse::<f64>().is_ok(), "{t:?}");
            }
        }
    }
}

/// `continue` on the eight-ellipse world with `field` over k from 1 to `k_max` with basin
/// maps, its plot checked for print and for a complete fractions legend: every stable
/// branch holding a basin at some k (from the CSV) by its id, the target, no unnamed rest.
/// Returns the plot, its legends' texts and the run's JSON.
fn continuation(field: &str, k_max: u32) -> (Plot, Vec<String>, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let (csv, plot) = (dir.path().join("c.csv"), dir.path().join("c.svg"));
    let k = format!("1..{k_max}:1");
    run(&[
        "continue",
        "worlds/eight.toml",
        "--field",
        field,
        "--k",
        &k,
        "--res",
        "24",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let p = parse(&plot);
    check_print(&p, 2, PAGE);
    let legend: Vec<String> = p.texts.iter().filter(|t| t.2).map(|t| t.0.clone()).collect();
    let table = std::fs::read_to_string(&csv).unwrap();
    let mut header = table.lines().next().unwrap().split(',');
    let (id, fraction) = (
        header.clone().position(|h| h == "id").unwrap(),
        header.position(|h| h == "basin_fraction").unwrap(),
    );
    let mut stable: Vec<u32> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| !r[fraction].is_empty())
        .map(|r| r[id].parse().unwrap())
        .collect();
    stable.sort_unstable();
    stable.dedup();
    assert!(stable.len() >= 4, "{stable:?}");
    for b in stable.iter().filter(|b| **b != 0) {
        let named = |t: &String| {
            t.strip_prefix("branch ").is_some_and(|r| r.split(' ').next() == Some(&b.to_string()))
                || t.strip_prefix("branches ")
                    .is_some_and(|r| r.split([',', ' ']).any(|w| w == b.to_string()))
        };
        assert!(legend.iter().any(named), "branch {b}: {legend:?}");
    }
    assert!(legend.iter().any(|t| t == "target"), "{legend:?}");
    assert!(!legend.iter().any(|t| t.contains("other")), "{legend:?}");
    for t in ["saddle", "stable (spurious)", "birth or death (bisected k)"] {
        assert!(legend.iter().any(|l| l == t), "{t}: {legend:?}");
    }
    let json =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c.csv.json")).unwrap()).unwrap();
    (p, legend, json)
}

#[test]
fn the_continuation_plot_lists_every_stable_branch() {
    // The navigation field keeps seven spurious minima: no k*, no dashed line.
    let (p, legend, json) = continuation("navigation", 16);
    assert_eq!(json["critical_k"]["status"], "none up to k_max = 16", "{}", json["critical_k"]);
    assert!(legend.iter().filter(|t| t.starts_with("branch")).count() >= 7, "{legend:?}");
    assert!(p.dashes.0.is_empty() && p.dashes.1.is_empty(), "{:?}", p.dashes);
}

#[test]
fn the_continuation_plot_names_outcomes_and_draws_k_star_as_its_key() {
    // Without the outer barrier, starts leave through the workspace boundary.
    let (p, legend, json) = continuation("corrected", 12);
    assert!(legend.iter().any(|t| t == "boundary: left the workspace"), "{legend:?}");
    assert_eq!(json["critical_k"]["status"], "found", "{}", json["critical_k"]);
    let k = json["critical_k"]["k_star"].as_f64().unwrap();
    let key = format!("k* = {}", navfield::numbers::fmt_sig(k, 6));
    assert!(legend.contains(&key), "{key}: {legend:?}");
    // The k* line is dashed, and its key with the same pattern.
    assert_eq!(p.dashes.0.len(), 1, "{:?}", p.dashes);
    assert_eq!(p.dashes.0, p.dashes.1);
}

#[test]
fn the_sweep_plot_is_printable_and_its_legend_beside_the_bars() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, plot) = (dir.path().join("s.csv"), dir.path().join("s.svg"));
    run(&[
        "sweep",
        "--m",
        "2..4",
        "--trials",
        "8",
        "--k",
        "20,40",
        "--max-steps",
        "4000",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    let p = parse(&plot);
    check_print(&p, 3, PAGE);
    let legend: Vec<&str> = p.texts.iter().filter(|t| t.2).map(|t| t.0.as_str()).collect();
    assert_eq!(legend, ["k = 20", "k = 40", "bars: 95% Wilson interval"]);
    // One interval bar per cell: 3 fields x 3 m x 2 k.
    assert!(p.data.len() >= 2 * 18, "{}", p.data.len());
}

#[test]
fn the_continuation_plot_fits_a_column_and_a_page() {
    use navfield::render::print::Print;
    let world = navfield::input::load_world(Path::new("worlds/eight.toml")).unwrap();
    let field = navfield::Field::new(navfield::FieldKind::Corrected, None, 1.0);
    let ks = navfield::continuation::parse_k_range("1..10:1").unwrap();
    let backend = navfield::CpuBackend::default();
    let flow = navfield::FlowParams::default();
    let c = navfield::continuation::continue_in_k(&world, &field, &ks, Some((16, flow, &backend)), &|_| {})
        .unwrap();
    let mut target = [0.0; 3];
    target[..2].copy_from_slice(world.target.as_slice());
    let dir = tempfile::tempdir().unwrap();
    for print in [Print::COLUMN, Print::PAGE] {
        let figure = navfield::render::continuation::figure(&c, target, "eight", &print);
        let path = dir.path().join("c.svg");
        std::fs::write(&path, figure.svg()).unwrap();
        check_print(&parse(&path), 2, print.width_pt);
    }
}

/// A text element's text, the lines of a wrapped one (its tspans) joined by spaces.
fn text_of(n: roxmltree::Node) -> String {
    let parts: Vec<&str> = n.descendants().filter(|d| d.is_text()).filter_map(|d| d.text()).collect();
    parts.join(" ").trim().to_string()
}
