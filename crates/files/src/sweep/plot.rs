//! The paper's Figure 4: success ratio against m, one line per k, one panel per field (or
//! against k, one line per m), with 95% Wilson intervals, as PNG, SVG or PDF.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::output::OutputSet;
use crate::render::formats::{register_plot_font, write_figure};
use navfield_analysis::sweep::plan::SweepField;
use navfield_analysis::sweep::summary::Cell;

/// Which variable runs along the x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    /// The obstacle count m along x, one line per k: the paper's Figure 4 (`--plot-against
    /// m`, the default).
    M,
    /// k along x, one line per m (`--plot-against k`).
    K,
}

/// Okabe–Ito colours for the lines.
const LINES: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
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

/// Ticks at whole numbers only, so that m is never shown as 2.5 rounded to "2".
fn whole(x: &f64) -> String {
    if (x - x.round()).abs() < 1e-9 { format!("{}", x.round()) } else { String::new() }
}

/// The corner of a panel whose legend (`rows` entries) would cover the fewest points and
/// interval ends.
fn legend_corner(
    cells: &[Cell],
    field: SweepField,
    xs: &dyn Fn(&Cell) -> f64,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    rows: usize,
) -> SeriesLabelPosition {
    // The legend's share of the panel: about 45% of the width, 6% of the height a row.
    let (w, h) = (0.45, (0.06 * rows as f64 + 0.04).min(0.9));
    let mut marks: Vec<(f64, f64)> = Vec::new();
    for c in cells.iter().filter(|c| c.field == field) {
        let (lo, hi) = c.interval();
        let x = (xs(c) - x0) / (x1 - x0);
        for y in [lo, c.ratio(), hi] {
            marks.push((x, (y - y0) / (y1 - y0)));
        }
    }
    let covered = |left: bool, low: bool| {
        marks
            .iter()
            .filter(|(x, y)| {
                (if left { *x < w } else { *x > 1.0 - w }) && (if low { *y < h } else { *y > 1.0 - h })
            })
            .count()
    };
    [
        (SeriesLabelPosition::LowerLeft, true, true),
        (SeriesLabelPosition::LowerRight, false, true),
        (SeriesLabelPosition::UpperRight, false, false),
        (SeriesLabelPosition::UpperLeft, true, false),
    ]
    .into_iter()
    .min_by_key(|(_, left, low)| covered(*left, *low))
    .map_or(SeriesLabelPosition::LowerLeft, |(p, _, _)| p)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    cells: &[Cell],
    against: Against,
    y: YRange,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::internal(format!("plotting: {e}"));
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let fields: Vec<SweepField> =
        SweepField::ALL.into_iter().filter(|f| cells.iter().any(|c| c.field == *f)).collect();
    let panels = root.split_evenly((1, fields.len().max(1)));
    let xs = |c: &Cell| if against == Against::M { f64::from(c.m) } else { c.k };
    let series = |c: &Cell| if against == Against::M { c.k } else { f64::from(c.m) };
    let (xmin, xmax) = cells.iter().map(xs).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    // The closest two x values: series are dodged by a fraction of it so their intervals
    // stay apart.
    let mut distinct: Vec<f64> = cells.iter().map(xs).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let spacing = distinct.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    let spacing = if spacing.is_finite() { spacing } else { 1.0 };
    let pad = ((xmax - xmin) * 0.05).max(0.5 * spacing);
    let (ylo, yhi) = match y {
        YRange::Full => (0.0, 1.02),
        YRange::Fit => {
            let lo = cells.iter().map(|c| c.interval().0).fold(1.0, f64::min);
            let hi = cells.iter().map(|c| c.interval().1).fold(0.0, f64::max);
            let margin = ((hi - lo) * 0.08).max(0.02);
            ((lo - margin).max(0.0), (hi + margin).min(1.02))
        }
    };
    let etas: Vec<f64> = {
        let mut e: Vec<f64> = cells.iter().map(|c| c.eta).collect();
        e.sort_by(f64::total_cmp);
        e.dedup();
        e
    };
    for (panel, field) in panels.iter().zip(&fields) {
        let mut chart = ChartBuilder::on(panel)
            .caption(field.name(), ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(xmin - pad..xmax + pad, ylo..yhi)
            .map_err(|e| err(&e))?;
        let ticks = if against == Against::M { (xmax - xmin).round() as usize + 1 } else { 10 };
        chart
            .configure_mesh()
            .x_desc(if against == Against::M { "obstacles m" } else { "k" })
            .y_desc("success ratio")
            .label_style(("sans-serif", 16))
            .x_labels(ticks.clamp(2, 12))
            .x_label_formatter(&|x| if against == Against::M { whole(x) } else { format!("{x}") })
            .light_line_style(WHITE)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(|e| err(&e))?;
        let mut keys: Vec<f64> = cells.iter().filter(|c| c.field == *field).map(series).collect();
        keys.sort_by(f64::total_cmp);
        keys.dedup();
        let lines = keys.len() * etas.len();
        let mut line = 0;
        for &key in &keys {
            for &eta in &etas {
                let mut pts: Vec<&Cell> =
                    cells.iter().filter(|c| c.field == *field && series(c) == key && c.eta == eta).collect();
                if pts.is_empty() {
                    continue;
                }
                pts.sort_by(|a, b| xs(a).total_cmp(&xs(b)));
                let colour = LINES[line % LINES.len()];
                let dodge = (line as f64 - (lines as f64 - 1.0) / 2.0) * 0.25 * spacing / lines.max(1) as f64;
                let at = |c: &Cell| xs(c) + dodge;
                line += 1;
                let name = match (against, etas.len()) {
                    (Against::M, 1) => format!("k = {key}"),
                    (Against::K, 1) => format!("m = {key}"),
                    (Against::M, _) => format!("k = {key}, eta = {eta}"),
                    (Against::K, _) => format!("m = {key}, eta = {eta}"),
                };
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|c| (at(c), c.ratio())),
                        colour.stroke_width(2),
                    ))
                    .map_err(|e| err(&e))?
                    .label(name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(pts.iter().map(|c| {
                        let (lo, hi) = c.interval();
                        ErrorBar::new_vertical(at(c), lo, c.ratio(), hi, colour.filled(), 6)
                    }))
                    .map_err(|e| err(&e))?;
                chart
                    .draw_series(pts.iter().map(|c| Circle::new((at(c), c.ratio()), 4, colour.filled())))
                    .map_err(|e| err(&e))?;
            }
        }
        // What the bars are.
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| err(&e))?
            .label("bars: 95% Wilson interval")
            .legend(|(x, y)| PathElement::new(vec![(x + 10, y - 7), (x + 10, y + 7)], BLACK.stroke_width(1)));
        chart
            .configure_series_labels()
            .position(legend_corner(cells, *field, &xs, (xmin - pad, xmax + pad), (ylo, yhi), keys.len() + 1))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Stages the plot at `path` (declared before) in the format its extension names (`.png`,
/// `.svg`, `.pdf`), with `provenance` in its metadata.
pub fn plot_success(
    outputs: &mut OutputSet,
    path: &Path,
    cells: &[Cell],
    (against, y): (Against, YRange),
    provenance: &serde_json::Value,
) -> Result<()> {
    let fields =
        SweepField::ALL.iter().filter(|f| cells.iter().any(|c| c.field == **f)).count().max(1) as u32;
    let size = (520 * fields, 460);
    // plotters lays out text with this font; the figure's formats render it with the same.
    register_plot_font();
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size).into_drawing_area(), cells, against, y)?;
    write_figure(outputs, path, &svg, provenance)
}
