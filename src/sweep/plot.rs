//! The paper's Figure 4: success ratio against m, one line per k, one panel per field (or
//! against k, one line per m), with 95% Wilson intervals, as PNG and SVG.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::plan::SweepField;
use super::summary::Cell;
use crate::error::{Error, Result};
use crate::output::OutputSet;
use crate::provenance::svg_with_metadata;

/// Which variable runs along the x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Against {
    M,
    K,
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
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

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, cells: &[Cell], against: Against) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| Error::Internal(format!("plotting: {e}"));
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let fields: Vec<SweepField> =
        SweepField::ALL.into_iter().filter(|f| cells.iter().any(|c| c.field == *f)).collect();
    let panels = root.split_evenly((1, fields.len().max(1)));
    let xs = |c: &Cell| if against == Against::M { f64::from(c.m) } else { c.k };
    let series = |c: &Cell| if against == Against::M { c.k } else { f64::from(c.m) };
    let (xmin, xmax) = cells.iter().map(xs).fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let pad = ((xmax - xmin) * 0.05).max(0.5);
    for (panel, field) in panels.iter().zip(&fields) {
        let mut chart = ChartBuilder::on(panel)
            .caption(field.name(), ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(xmin - pad..xmax + pad, 0.0..1.02)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(if against == Against::M { "obstacles m" } else { "k" })
            .y_desc("success ratio")
            .label_style(("sans-serif", 16))
            .x_label_formatter(&|x| if against == Against::M { format!("{x:.0}") } else { format!("{x}") })
            .draw()
            .map_err(|e| err(&e))?;
        let mut keys: Vec<f64> = cells.iter().filter(|c| c.field == *field).map(series).collect();
        keys.sort_by(f64::total_cmp);
        keys.dedup();
        let etas: Vec<f64> = {
            let mut e: Vec<f64> = cells.iter().map(|c| c.eta).collect();
            e.sort_by(f64::total_cmp);
            e.dedup();
            e
        };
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
                line += 1;
                let name = match (against, etas.len()) {
                    (Against::M, 1) => format!("k = {key}"),
                    (Against::K, 1) => format!("m = {key}"),
                    (Against::M, _) => format!("k = {key}, eta = {eta}"),
                    (Against::K, _) => format!("m = {key}, eta = {eta}"),
                };
                chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|c| (xs(c), c.ratio())),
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
                        ErrorBar::new_vertical(xs(c), lo, c.ratio(), hi, colour.filled(), 6)
                    }))
                    .map_err(|e| err(&e))?;
                chart
                    .draw_series(pts.iter().map(|c| Circle::new((xs(c), c.ratio()), 4, colour.filled())))
                    .map_err(|e| err(&e))?;
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The files `--plot PATH` writes: PATH.png and the same figure as SVG beside it, or the
/// SVG alone for PATH.svg. Other extensions are refused.
pub fn plot_files(path: &Path) -> Result<Vec<PathBuf>> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(vec![path.to_path_buf(), path.with_extension("svg")]),
        Some("svg") => Ok(vec![path.to_path_buf()]),
        _ => Err(Error::Input(format!(
            "--plot {}: the plot is written as .png (with .svg beside it) or .svg",
            path.display()
        ))),
    }
}

/// Stages the plot's files (see `plot_files`; declared before), each with `provenance` in its
/// metadata.
pub fn plot_success(
    outputs: &mut OutputSet,
    path: &Path,
    cells: &[Cell],
    against: Against,
    provenance: &serde_json::Value,
) -> Result<()> {
    register_font();
    let fields =
        SweepField::ALL.iter().filter(|f| cells.iter().any(|c| c.field == **f)).count().max(1) as u32;
    let size = (520 * fields, 460);
    let files = plot_files(path)?;
    if files.len() == 2 {
        let mut buf = vec![0u8; (size.0 * size.1 * 3) as usize];
        draw(BitMapBackend::with_buffer(&mut buf, size).into_drawing_area(), cells, against)?;
        let img = image::RgbImage::from_raw(size.0, size.1, buf)
            .ok_or_else(|| Error::Internal("plot buffer".into()))?;
        outputs.write_png(&files[0], &img, provenance)?;
    }
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size).into_drawing_area(), cells, against)?;
    let svg = svg_with_metadata(&svg, provenance);
    outputs.write(files.last().unwrap_or(&files[0]), |w| w.write_all(svg.as_bytes()))
}
