//! A map's panel: its title above it, world-coordinate axes around it (a frame, ticks at
//! round values with their labels, the axes' names) and its legend beside it, laid out from
//! measured text so that nothing is cut at any size.

use super::canvas::{Canvas, label_size, text_width};
use super::colormap::EDGE;
use super::legend::Legend;
use super::svg::{Anchor, Figure, Svg};
use navfield_engine::Grid;

/// Ticks at round values (1, 2 or 5 times a power of ten apart) within `range`, about five.
pub fn round_ticks((lo, hi): (f64, f64)) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let power = 10f64.powf((span / 5.0).log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|s| span / s <= 6.0)
        .unwrap_or(10.0 * power);
    let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick's label, with as many decimals as the step between ticks needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-(step.log10()) - 1e-9).ceil().max(0.0) as usize };
    // -0 is 0.
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') { s.replacen('-', "\u{2212}", 1) } else { s }
}

/// Where the map sits in the framed picture, and the margins around it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Pixels left of the map, for the vertical axis's tick labels and name.
    pub left: u32,
    /// Pixels above the map, for the title.
    pub top: u32,
    /// Pixels below the map, for the horizontal axis's ticks, their labels and the axis's
    /// name.
    pub bottom: u32,
}

/// The ticks shown along one axis: round values, thinned until their labels do not touch.
fn shown_ticks(range: (f64, f64), pixels: u32, room: impl Fn(&str) -> f32) -> (Vec<f64>, f64) {
    let ticks = round_ticks(range);
    let step = if ticks.len() > 1 { ticks[1] - ticks[0] } else { 1.0 };
    let per_unit = f64::from(pixels) / (range.1 - range.0);
    let widest = ticks.iter().map(|t| room(&tick_label(*t, step))).fold(0.0f32, f32::max);
    let mut every = 1;
    while every < ticks.len() && (step * every as f64 * per_unit) < f64::from(widest) {
        every += 1;
    }
    // Every `every`-th multiple of the step, so that 0 stays among them where it is in range.
    let kept =
        ticks.into_iter().filter(|t| ((t / step).round() as i64).rem_euclid(every as i64) == 0).collect();
    (kept, step)
}

fn axis_names(grid: &Grid) -> (char, char) {
    let name = |a: usize| ['x', 'y', 'z'][a];
    (name(grid.axes.0), name(grid.axes.1))
}

/// The margins `panel` puts around a map of `grid`: the map's top-left corner lies at
/// `(left, top)`, whole pixels, so that its raster is drawn pixel for pixel.
pub fn frame(grid: &Grid) -> Frame {
    let size = label_size(grid.height);
    let (_, v_name) = axis_names(grid);
    let (ticks, step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let widest = ticks.iter().map(|t| text_width(size, &tick_label(*t, step))).fold(0.0f32, f32::max);
    let left = widest + text_width(size, &v_name.to_string()) + 1.6 * size;
    Frame { left: left.ceil() as u32, top: (1.9 * size).ceil() as u32, bottom: (2.9 * size).ceil() as u32 }
}

/// The figure of one map: `title` above it, the map (its raster and overlay) framed by
/// world-coordinate axes, ticks outward on the left and bottom edges labelled at round
/// values, the axes named, and `legend` beside it.
pub fn panel(canvas: &Canvas, legend: &Legend, title: &str) -> Figure {
    let grid = &canvas.grid;
    let f = frame(grid);
    let size = label_size(grid.height);
    let s = f64::from(size);
    let (w, h) = (f64::from(grid.width), f64::from(grid.height));
    let (x0, y0) = (f64::from(f.left), f64::from(f.top));
    let legend_x = (x0 + w + 0.9 * s).ceil();
    let width = (legend_x + legend.width() + 0.6 * s).max(x0 + f64::from(text_width(size, title)) + 0.6 * s);
    let height = y0 + (h + f64::from(f.bottom)).max(legend.height()) + 0.3 * s;
    let mut svg = Svg::new();
    svg.text(x0, 1.3 * s, s, Anchor::Start, EDGE, title);
    let mut map = Svg::new();
    map.image(0.0, 0.0, &canvas.img);
    map.push_raw(canvas.overlay.body());
    svg.viewport(x0, y0, w, h, &map);
    // The frame and ticks as whole-pixel rectangles: crisp in every format.
    let mut rect = |x: f64, y: f64, rw: f64, rh: f64| svg.rect(x, y, rw, rh, Some(EDGE), None);
    rect(x0 - 1.0, y0 - 1.0, w + 2.0, 1.0);
    rect(x0 - 1.0, y0 + h, w + 2.0, 1.0);
    rect(x0 - 1.0, y0 - 1.0, 1.0, h + 2.0);
    rect(x0 + w, y0 - 1.0, 1.0, h + 2.0);
    let tick = (0.4 * s).round().max(2.0);
    let (u_name, v_name) = axis_names(grid);
    let (u_ticks, u_step) = shown_ticks(grid.u_range, grid.width, |s| text_width(size, s) + size);
    let (v_ticks, v_step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let mut labels = Vec::new();
    for t in u_ticks {
        let x = x0 + ((t - grid.u_range.0) / (grid.u_range.1 - grid.u_range.0) * w).round();
        rect(x, y0 + h + 1.0, 1.0, tick);
        labels.push((x + 0.5, y0 + h + 1.0 + tick + 0.95 * s, Anchor::Middle, tick_label(t, u_step)));
    }
    for t in v_ticks {
        let y = y0 + ((grid.v_range.1 - t) / (grid.v_range.1 - grid.v_range.0) * h).round();
        rect(x0 - 1.0 - tick, y, tick, 1.0);
        labels.push((x0 - 1.0 - tick - 0.3 * s, y + 0.5 + 0.36 * s, Anchor::End, tick_label(t, v_step)));
    }
    labels.push((x0 + w / 2.0, y0 + h + tick + 2.25 * s, Anchor::Middle, u_name.to_string()));
    labels.push((0.3 * s, y0 + h / 2.0 + 0.36 * s, Anchor::Start, v_name.to_string()));
    for (x, y, anchor, text) in labels {
        svg.text(x, y, s, anchor, EDGE, &text);
    }
    svg.translated(legend_x, y0, &legend.drawing);
    Figure { width: width.ceil() as u32, height: height.ceil() as u32, drawing: svg }
}
