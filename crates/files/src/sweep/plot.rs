//! The paper's Figure 4: success ratio against m, one line per k, one panel per field (or
//! against k, one line per m), with 95% Wilson intervals, as PNG, SVG or PDF.

use std::path::Path;

use image::Rgb;

use crate::error::Result;
use crate::output::OutputSet;
use crate::render::chart::{Layout, Legends, Mark, Panel, Style, interval_bar};
use crate::render::colormap::EDGE;
use crate::render::formats::write_figure;
use crate::render::print::Print;
use crate::render::svg::{Figure, Svg};
use navfield_analysis::sweep::plan::SweepField;
use navfield_analysis::sweep::summary::Cell;
use navfield_math::numbers::fmt;

/// Which variable runs along the x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    /// The obstacle count m along x, one line per k: the paper's Figure 4 (`--plot-against
    /// m`, the default).
    M,
    /// k along x, one line per m (`--plot-against k`).
    K,
}

/// Okabe–Ito colours for the lines, the maps' palette without its yellow (too faint for a
/// line on white), then black.
const LINES: [Rgb<u8>; 7] = [
    Rgb([0, 114, 178]),
    Rgb([230, 159, 0]),
    Rgb([0, 158, 115]),
    Rgb([213, 94, 0]),
    Rgb([204, 121, 167]),
    Rgb([86, 180, 233]),
    Rgb([0, 0, 0]),
];

/// The y axis: fitted to the data's intervals, or the whole of 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum YRange {
    /// From a little below the lowest interval to a little above the highest, within 0 to
    /// 1.02 (`--plot-y fit`, the default).
    Fit,
    /// The whole of 0 to 1, to 1.02 (`--plot-y full`).
    Full,
}

/// The plot for `print`: one panel per field, one series per (k or m, eta) in the same
/// colour in every panel, and their legend below the panels.
pub fn figure(cells: &[Cell], against: Against, y: YRange, print: &Print) -> Figure {
    let st = Style::of(print);
    let fields: Vec<SweepField> =
        SweepField::ALL.into_iter().filter(|f| cells.iter().any(|c| c.field == *f)).collect();
    let xs = |c: &Cell| if against == Against::M { f64::from(c.m) } else { c.k };
    let series = |c: &Cell| if against == Against::M { c.k } else { f64::from(c.m) };
    let (xmin, xmax) = cells.iter().map(xs).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let (xmin, xmax) = if cells.is_empty() { (0.0, 1.0) } else { (xmin, xmax) };
    // The closest two x values: series are dodged by a fraction of it so their intervals
    // stay apart.
    let mut distinct: Vec<f64> = cells.iter().map(xs).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let spacing = distinct.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let spacing = if spacing.is_finite() { spacing } else { 1.0 };
    let mut pad = ((xmax - xmin) * 0.05).max(0.5 * spacing);
    if against == Against::M && xmax - xmin < 2.0 {
        // Room for three whole ticks: one or two obstacle counts get a neighbour each side.
        pad = pad.max(1.2);
    }
    let (ylo, yhi) = match y {
        YRange::Full => (0.0, 1.02),
        YRange::Fit => {
            let lo = cells.iter().map(|c| c.interval().0).fold(1.0, f64::min);
            let hi = cells.iter().map(|c| c.interval().1).fold(0.0, f64::max);
            let margin = ((hi - lo) * 0.08).max(0.02);
            ((lo - margin).max(0.0), (hi + margin).min(1.02))
        }
    };
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let etas = sorted(cells.iter().map(|c| c.eta).collect());
    let keys = sorted(cells.iter().map(series).collect());
    // Every series, in one order for all panels: its colour and its legend entry.
    let lines: Vec<(f64, f64)> = keys
        .iter()
        .flat_map(|&key| etas.iter().map(move |&eta| (key, eta)))
        .filter(|&(key, eta)| cells.iter().any(|c| series(c) == key && c.eta == eta))
        .collect();
    let name = |(key, eta): (f64, f64)| {
        let var = if against == Against::M { "k" } else { "m" };
        if etas.len() == 1 {
            format!("{var} = {}", fmt(key))
        } else {
            format!("{var} = {}, \u{3b7} = {}", fmt(key), fmt(eta))
        }
    };
    let mut legend: Vec<(Mark, String)> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| (Mark::Line { colour: LINES[i % LINES.len()], dashed: false, dot: true }, name(*l)))
        .collect();
    legend.push((Mark::Bar(EDGE), "bars: 95% Wilson interval".into()));
    let panels: Vec<Panel> = fields
        .iter()
        .map(|f| Panel {
            title: f.name().into(),
            x_name: if against == Against::M { "obstacles m".into() } else { "k".into() },
            y_name: "success ratio".into(),
            x: (xmin - pad, xmax + pad),
            y: (ylo, yhi),
            whole_x: against == Against::M,
        })
        .collect();
    let layout = Layout::row(print, None, &panels, Legends::Shared(legend), 0.85);
    let n = lines.len() as f64;
    let data = fields
        .iter()
        .zip(&layout.plots)
        .map(|(field, plot)| {
            let mut svg = Svg::new();
            for (i, &(key, eta)) in lines.iter().enumerate() {
                let mut pts: Vec<&Cell> =
                    cells.iter().filter(|c| c.field == *field && series(c) == key && c.eta == eta).collect();
                pts.sort_by(|a, b| xs(a).total_cmp(&xs(b)));
                let colour = LINES[i % LINES.len()];
                let dodge = (i as f64 - (n - 1.0) / 2.0) * 0.36 * spacing / n.max(1.0);
                let at = |c: &Cell, v: f64| plot.at((xs(c) + dodge, v));
                let run: Vec<(f64, f64)> = pts.iter().map(|c| at(c, c.ratio())).collect();
                svg.polylines(std::slice::from_ref(&run), st.data_line(), colour);
                for c in &pts {
                    let (lo, hi) = c.interval();
                    let (x, top) = at(c, hi);
                    interval_bar(&mut svg, x, (at(c, lo).1, top), colour, &st);
                }
                for p in &run {
                    svg.circle(*p, st.dot_radius(), colour, None);
                }
            }
            svg
        })
        .collect();
    layout.finish(data)
}

/// Stages the plot at `path` (declared before) in the format its extension names (`.png`,
/// `.svg`, `.pdf`), laid out for `print`, with `provenance` in its metadata.
pub fn plot_success(
    outputs: &mut OutputSet,
    path: &Path,
    cells: &[Cell],
    (against, y): (Against, YRange),
    print: &Print,
    provenance: &serde_json::Value,
) -> Result<()> {
    write_figure(outputs, path, &figure(cells, against, y, print), print, provenance)
}
