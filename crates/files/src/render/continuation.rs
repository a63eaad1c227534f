//! `navfield continue --plot`: how the equilibria and their basins move with k. Beside each
//! other: the basin fractions against k as stacked areas, one colour per stable branch (the
//! basin-fraction curves of Attractors.jl), where basin maps were computed; and the
//! bifurcation diagram, each branch's distance to the target against k coloured by its type,
//! with births and deaths and the critical k marked.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::colormap::{attractor_colour, failure_colour};
use crate::error::{Error, Result};
use crate::output::OutputSet;
use crate::render::formats::{register_plot_font, write_figure};
use navfield_analysis::continuation::{Continuation, CriticalK};
use navfield_analysis::equilibria::Kind;
use navfield_math::flow::Outcome;

fn rgb(c: image::Rgb<u8>) -> RGBColor {
    RGBColor(c.0[0], c.0[1], c.0[2])
}

/// The colour of a branch's basin: the target's blue, then the spurious hues in the order the
/// stable branches appear (`rank`, from 1).
fn basin_colour(rank: u32) -> RGBColor {
    rgb(attractor_colour(rank))
}

/// The bifurcation diagram's colours by type.
fn type_colour(kind: Kind, target: bool) -> RGBColor {
    match kind {
        _ if target => rgb(attractor_colour(0)),
        Kind::StableNode | Kind::StableFocus => RGBColor(214, 0, 0),
        Kind::Saddle => RGBColor(0, 0, 0),
        Kind::UnstableNode | Kind::UnstableFocus => RGBColor(204, 121, 167),
        Kind::Degenerate => RGBColor(150, 150, 150),
    }
}

fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::StableNode | Kind::StableFocus => "stable (spurious)",
        Kind::Saddle => "saddle",
        Kind::UnstableNode | Kind::UnstableFocus => "unstable",
        Kind::Degenerate => "degenerate",
    }
}

/// A k tick: whole numbers without decimals.
fn tick(k: f64) -> String {
    if (k - k.round()).abs() < 1e-9 { format!("{}", k.round()) } else { format!("{k}") }
}

fn err(e: &dyn std::fmt::Display) -> Error {
    Error::internal(format!("plotting: {e}"))
}

/// The stable branches that hold a basin somewhere, with their colour ranks: the target
/// first (rank 0), then the others in order of id.
fn stable_branches(c: &Continuation) -> Vec<(usize, u32)> {
    let mut out = Vec::new();
    let mut rank = 0;
    for (i, b) in c.branches.iter().enumerate() {
        if b.points.iter().any(|p| p.basin_fraction.is_some()) {
            out.push((i, if b.target { 0 } else { rank + 1 }));
            if !b.target {
                rank += 1;
            }
        }
    }
    out
}

fn k_range(c: &Continuation) -> std::ops::Range<f64> {
    let (a, b) = (c.ks[0], c.ks[c.ks.len() - 1]);
    let pad = if b > a { 0.02 * (b - a) } else { 0.5 };
    a - pad..b + pad
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The axes against k, with `y` named, on a light grid.
fn draw_mesh<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, y: &str) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_mesh()
        .x_desc("k")
        .x_label_formatter(&|k| tick(*k))
        .y_desc(y)
        .label_style(("sans-serif", 15))
        .light_line_style(WHITE)
        .bold_line_style(RGBColor(225, 225, 225))
        .draw()
        .map_err(|e| err(&e))
}

/// The series' legend in the lower right corner, where both panels have the least to hide.
fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))
}

fn draw_fractions<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, c: &Continuation) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption("basin fractions", ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(k_range(c), 0.0..1.0)
        .map_err(|e| err(&e))?;
    draw_mesh(&mut chart, "share of free starts")?;
    let n = c.ks.len();
    let mut below = vec![0.0; n];
    // One band per stable branch, then the starts lost through the boundary, then the rest
    // (collisions, step limits, saddles' stable manifolds).
    let mut bands: Vec<(Vec<f64>, RGBColor, String)> = Vec::new();
    for (i, rank) in stable_branches(c) {
        let b = &c.branches[i];
        let mut f = vec![0.0; n];
        for p in &b.points {
            f[p.k_index] = p.basin_fraction.unwrap_or(0.0);
        }
        let name = if b.target { "target".to_string() } else { format!("branch {}", b.id) };
        bands.push((f, basin_colour(rank), name));
    }
    if let Some(lost) = &c.boundary_fractions {
        bands.push((lost.clone(), rgb(failure_colour(Outcome::Boundary)), "left the workspace".into()));
    }
    let used: Vec<f64> = (0..n).map(|k| bands.iter().map(|b| b.0[k]).sum::<f64>()).collect();
    bands.push((
        used.iter().map(|u| (1.0 - u).max(0.0)).collect(),
        RGBColor(118, 118, 118),
        "other outcomes".into(),
    ));
    for (f, colour, name) in bands {
        let top: Vec<f64> = below.iter().zip(&f).map(|(a, b)| a + b).collect();
        let mut outline: Vec<(f64, f64)> = c.ks.iter().copied().zip(top.iter().copied()).collect();
        outline.extend(c.ks.iter().copied().zip(below.iter().copied()).rev());
        chart
            .draw_series(std::iter::once(Polygon::new(outline, colour.filled())))
            .map_err(|e| err(&e))?
            .label(name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], colour.filled()));
        below = top;
    }
    draw_legend(&mut chart)
}

fn draw_branches<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Continuation,
    target: [f64; 3],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let distance = |p: &[f64; 3]| (0..c.dim).map(|d| (p[d] - target[d]).powi(2)).sum::<f64>().sqrt();
    let top = c
        .branches
        .iter()
        .flat_map(|b| b.points.iter().map(|p| distance(&p.position)))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let mut chart = ChartBuilder::on(area)
        .caption("equilibria", ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(k_range(c), 0.0..top * 1.05)
        .map_err(|e| err(&e))?;
    draw_mesh(&mut chart, "distance to the target")?;
    let mut shown: Vec<(Kind, bool)> = Vec::new();
    for b in &c.branches {
        // One line per run of scanned k values of one type.
        let mut k = 0;
        while k < b.points.len() {
            let kind = b.points[k].kind;
            let mut end = k;
            while end + 1 < b.points.len() && b.points[end + 1].kind == kind {
                end += 1;
            }
            let colour = type_colour(kind, b.target);
            let run: Vec<(f64, f64)> =
                b.points[k..=end].iter().map(|p| (c.ks[p.k_index], distance(&p.position))).collect();
            chart.draw_series(LineSeries::new(run.clone(), colour.stroke_width(2))).map_err(|e| err(&e))?;
            chart
                .draw_series(run.iter().map(|&p| Circle::new(p, 2, colour.filled())))
                .map_err(|e| err(&e))?;
            let key = (if b.target { Kind::StableNode } else { kind }, b.target);
            if !shown.contains(&key) {
                shown.push(key);
            }
            k = end + 1;
        }
        // Births and deaths, bisected: an open circle where the branch meets its partner.
        for (at, point) in [(b.born, b.points.first()), (b.died, b.points.last())] {
            if let (Some(kb), Some(p)) = (at, point) {
                let colour = type_colour(p.kind, b.target);
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (kb, distance(&p.position)),
                        5,
                        colour.stroke_width(2),
                    )))
                    .map_err(|e| err(&e))?;
            }
        }
    }
    for (kind, target) in shown {
        let colour = type_colour(kind, target);
        let name = if target { "target" } else { type_name(kind) };
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| err(&e))?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    if c.branches.iter().any(|b| b.born.is_some() || b.died.is_some()) {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| err(&e))?
            .label("open circle: birth or death (bisected k)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
    }
    if let CriticalK::At(k) = c.critical_k {
        let line = vec![(k, 0.0), (k, top * 1.05)];
        chart
            .draw_series(DashedLineSeries::new(line, 6, 4, BLACK.stroke_width(1)))
            .map_err(|e| err(&e))?
            .label(format!("k* = {k:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    }
    draw_legend(&mut chart)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    c: &Continuation,
    target: [f64; 3],
    title: &str,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(|e| err(&e))?;
    let with_fractions = c.branches.iter().any(|b| b.points.iter().any(|p| p.basin_fraction.is_some()));
    if with_fractions {
        let panels = root.split_evenly((1, 2));
        draw_fractions(&panels[0], c)?;
        draw_branches(&panels[1], c, target)?;
    } else {
        draw_branches(&root, c, target)?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// Stages the continuation's plot at `path` (declared before) in the format its extension
/// names, with `provenance` in its metadata. `target` is the world's target, padded to 3-D.
pub fn plot_continuation(
    outputs: &mut OutputSet,
    path: &Path,
    c: &Continuation,
    target: [f64; 3],
    title: &str,
    provenance: &serde_json::Value,
) -> Result<()> {
    let with_fractions = c.branches.iter().any(|b| b.points.iter().any(|p| p.basin_fraction.is_some()));
    let size = (if with_fractions { 1200 } else { 640 }, 520);
    register_plot_font();
    let mut svg = String::new();
    draw(SVGBackend::with_string(&mut svg, size).into_drawing_area(), c, target, title)?;
    write_figure(outputs, path, &svg, provenance)
}
