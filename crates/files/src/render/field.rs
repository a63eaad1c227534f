//! Field pictures: the normalized field as line-integral convolution coloured by log10 |g|,
//! or ln φ_k of the navigation function with level sets; and trajectories drawn over them.

use super::print::Print;
use crate::error::Result;
use image::Rgb;
use rayon::prelude::*;

use super::axes::panel;
use super::canvas::{Canvas, Marker, Region};
use super::colormap::{EDGE, darken, quantile_range, viridis};
use super::legend::{Key, Legend, bar_ticks};
use super::svg::Figure;
use navfield_math::field::FieldSample;
use navfield_math::flow::{AgentResult, Outcome};
use navfield_math::numbers::{fmt, fmt_sig};

/// A deterministic white-noise value in [0, 1) for pixel `i`.
fn noise(i: usize) -> f64 {
    let mut z = (i as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Line-integral convolution of white noise along the field's direction, one value per
/// pixel in [0, 1] (NaN outside the free space).
fn lic(canvas: &Canvas, samples: &[FieldSample]) -> Vec<f64> {
    let (w, h) = (canvas.width() as usize, canvas.height() as usize);
    let (a, b) = canvas.grid.axes;
    // Direction in pixel space: columns follow axis a, rows run against axis b.
    let dir: Vec<(f64, f64)> = samples
        .iter()
        .map(|s| {
            let (u, v) = (s.direction[a], -s.direction[b]);
            let n = (u * u + v * v).sqrt();
            if s.free && n.is_finite() && n > 0.0 { (u / n, v / n) } else { (0.0, 0.0) }
        })
        .collect();
    let length = (w.max(h) / 40).max(10) as i32;
    (0..w * h)
        .into_par_iter()
        .map(|i| {
            if canvas.regions[i] != Region::Free || !samples[i].free {
                return f64::NAN;
            }
            let mut sum = noise(i);
            let mut count = 1.0;
            for sign in [1.0, -1.0] {
                let (mut x, mut y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                for _ in 0..length {
                    let j = (y as usize) * w + x as usize;
                    let (dx, dy) = dir[j];
                    x += sign * 0.5 * dx;
                    y += sign * 0.5 * dy;
                    // Written so that a NaN position stops the streak too.
                    if !(x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64) {
                        break;
                    }
                    let k = (y as usize) * w + x as usize;
                    if canvas.regions[k] != Region::Free {
                        break;
                    }
                    sum += noise(k);
                    count += 1.0;
                }
            }
            sum / count
        })
        .collect()
}

/// The quantity a field picture colours, per sample: log10 |g|, or ln φ_k with `potential`.
pub fn coloured_values(samples: &[FieldSample], potential: bool) -> Vec<f64> {
    samples.iter().map(|s| if potential { s.log_phi } else { s.log_norm / std::f64::consts::LN_10 }).collect()
}

/// The colour range of a field picture: the 2nd to 98th percentile of its free samples (1st
/// to 99th for the potential), so that a few extreme values near the barriers do not wash
/// out the rest. Pictures to be compared share the union of their ranges.
pub fn colour_range(samples: &[FieldSample], potential: bool) -> (f64, f64) {
    let q = if potential { 0.01 } else { 0.02 };
    quantile_range(&coloured_values(samples, potential), q, 1.0 - q)
}

/// The normalized field as streaks, coloured by log10 |g| over `range`.
pub fn paint_field(canvas: &mut Canvas, samples: &[FieldSample], range: (f64, f64)) {
    let streaks = lic(canvas, samples);
    let finite: Vec<f64> = streaks.iter().copied().filter(|v| v.is_finite()).collect();
    let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
    let sd = (finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / finite.len().max(1) as f64)
        .sqrt()
        .max(1e-9);
    let values = coloured_values(samples, false);
    let (lo, hi) = range;
    canvas.paint(|i| {
        let c = viridis((values[i] - lo) / (hi - lo));
        let t =
            if streaks[i].is_finite() { (0.5 + 0.2 * (streaks[i] - mean) / sd).clamp(0.0, 1.0) } else { 0.5 };
        darken(c, 0.55 * (1.0 - t))
    });
}

/// The sorted finite values of ln φ_k over the free samples: the potential is coloured by
/// where a value ranks among them, since ln φ_k is near 0 over most of the free space and a
/// linear scale shows almost one colour.
fn potential_ranks(samples: &[FieldSample]) -> Vec<f64> {
    let mut v: Vec<f64> =
        samples.iter().filter(|s| s.free).map(|s| s.log_phi).filter(|v| v.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The quantile (0 to 1) of `v` among `sorted`.
fn quantile_of(sorted: &[f64], v: f64) -> f64 {
    if sorted.len() < 2 {
        return 0.5;
    }
    sorted.partition_point(|x| *x < v) as f64 / (sorted.len() - 1) as f64
}

/// ln φ_k coloured by its quantile over the free space, with level sets at 16 quantiles.
pub fn paint_potential(canvas: &mut Canvas, samples: &[FieldSample]) {
    let sorted = potential_ranks(samples);
    let q: Vec<f64> = samples.iter().map(|s| quantile_of(&sorted, s.log_phi).min(1.0)).collect();
    const LEVELS: f64 = 16.0;
    let level = |t: f64| (t * LEVELS).floor().min(LEVELS - 1.0) as i64;
    let w = canvas.width() as usize;
    let n = samples.len();
    canvas.paint(|i| {
        let c = viridis(q[i]);
        let l = level(q[i]);
        let differs = |j: usize| j < n && samples[j].free && level(q[j]) != l;
        if (i % w + 1 < w && differs(i + 1)) || differs(i + w) { darken(c, 0.6) } else { c }
    });
}

/// The potential's bar: positions are quantiles, labelled with ln φ_k there.
fn potential_ticks(samples: &[FieldSample]) -> Vec<(f64, String)> {
    let sorted = potential_ranks(samples);
    if sorted.is_empty() {
        return Vec::new();
    }
    [0.0, 0.25, 0.5, 0.75, 1.0]
        .into_iter()
        .map(|t| {
            let v = sorted[((sorted.len() - 1) as f64 * t).round() as usize];
            let label = format!("{} ({}%)", fmt_sig(v, 3), fmt(100.0 * t)).replacen('-', "\u{2212}", 1);
            (t, label)
        })
        .collect()
}

const CLIPPED_NOTE: &str = "pointed ends: values beyond the range";

/// The field bar's caption: g is the field as the paper writes it, not normalised, so |g|
/// carries the barriers' product and the potential's scale (values of 1e20 and more on the
/// paper's worlds); the flow follows its direction only.
pub const FIELD_CAPTION: &str = "log10 |g| (field magnitude, unnormalised)";

/// The colour bar's height: half the map's beside it, 7 font sizes below it (where it would
/// add half the map's height to the figure's), and room for a few labels on tiny maps.
fn bar_height(canvas: &Canvas) -> f64 {
    let size = f64::from(canvas.font_size());
    if canvas.legend_below() { 7.0 * size } else { (0.5 * f64::from(canvas.height())).max(4.0 * size) }
}

/// Paths over the picture, each ending in a marker for its outcome; returns the legend's
/// entries for the markers drawn.
pub fn draw_trajectories(canvas: &mut Canvas, paths: &[(Vec<[f64; 3]>, AgentResult)]) -> Vec<(Key, String)> {
    let u = f64::from(canvas.unit());
    for (path, _) in paths {
        let px: Vec<(f64, f64)> = path.iter().map(|p| canvas.to_px(p)).collect();
        // A white line edged in black reads over any colour of the map.
        canvas.path(&px, 3.0 * u, EDGE);
        canvas.path(&px, 1.2 * u, Rgb([255, 255, 255]));
    }
    let mut ends = Vec::new();
    for (path, r) in paths {
        let Some(start) = path.first() else { continue };
        canvas.marker(Marker::Start, canvas.to_px(start));
        let end = match r.outcome {
            Outcome::Converged => Marker::Reached,
            Outcome::Stalled => Marker::Stalled,
            Outcome::Obstacle => Marker::Collision,
            _ => Marker::Stopped,
        };
        canvas.marker(end, canvas.to_px(&r.position));
        if !ends.contains(&end) {
            ends.push(end);
        }
    }
    if paths.is_empty() {
        return Vec::new();
    }
    let mut entries = vec![(Key::Marker(Marker::Start), "black dot: a trajectory's start".to_string())];
    for (m, meaning) in [
        (Marker::Reached, "small white disc: reached the target"),
        (Marker::Stalled, "white star: stalled"),
        (Marker::Collision, "black cross: collided with an obstacle"),
        (Marker::Stopped, "grey square: left the workspace or ran out of steps"),
    ] {
        if ends.contains(&m) {
            entries.push((Key::Marker(m), meaning.to_string()));
        }
    }
    entries
}

/// What is drawn over a field picture.
#[derive(Clone, Copy, Default)]
pub struct Overlays<'a> {
    /// Trajectories, each with its result.
    pub paths: &'a [(Vec<[f64; 3]>, AgentResult)],
    /// Equilibria, marked by type.
    pub equilibria: Option<&'a navfield_analysis::equilibria::EquilibriumSet>,
}

/// The field picture of a world: streaks coloured by log10 |g| (or ln φ_k with level sets
/// when `potential`), trajectories and equilibria over it, the target marked, and a colour
/// bar over the picture's own range (`colour_range`).
pub fn field_picture(
    world: &navfield_math::world::World,
    grid: &navfield_engine::Grid,
    samples: &[FieldSample],
    potential: bool,
    overlays: Overlays,
    (title, print): (&str, &Print),
) -> Result<Figure> {
    field_picture_in(
        world,
        grid,
        samples,
        potential,
        overlays,
        (title, print),
        colour_range(samples, potential),
    )
}

/// `field_picture` over a given colour range, for panels that are compared on one scale.
pub fn field_picture_in(
    world: &navfield_math::world::World,
    grid: &navfield_engine::Grid,
    samples: &[FieldSample],
    potential: bool,
    overlays: Overlays,
    (title, print): (&str, &Print),
    range: (f64, f64),
) -> Result<Figure> {
    let mut canvas = Canvas::new(world, grid, print);
    let mut legend = Legend::for_canvas(&canvas);
    let height = bar_height(&canvas);
    if potential {
        paint_potential(&mut canvas, samples);
        legend.line("ln \u{3c6}\u{2096}, coloured by its quantile");
        legend.line("over the free space; level sets");
        legend.line("at every 1/16 of it");
        legend.vertical_bar(&viridis, height, &potential_ticks(samples), (false, false));
    } else {
        paint_field(&mut canvas, samples, range);
        let values = coloured_values(samples, false);
        let below = values.iter().any(|v| v.is_finite() && *v < range.0);
        let above = values.iter().any(|v| v.is_finite() && *v > range.1);
        legend.line(FIELD_CAPTION);
        legend.vertical_bar(&viridis, height, &bar_ticks(range), (below, above));
        if below || above {
            legend.line(CLIPPED_NOTE);
        }
    }
    let ends = draw_trajectories(&mut canvas, overlays.paths);
    let critical = overlays
        .equilibria
        .map(|set| super::equilibria::draw_equilibria(&mut canvas, set, world.radius0, potential))
        .unwrap_or_default();
    let (marker, meaning) = super::draw_target(&mut canvas, world);
    legend.space(0.4);
    legend.entry(Key::Marker(marker), &meaning);
    legend.entries(&critical);
    legend.entries(&ends);
    panel(&canvas, &legend, title, print)
}
