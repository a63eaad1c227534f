//! World-coordinate axes around a map: a frame, ticks at round values with their labels,
//! and the axes' names, laid out from measured text so that nothing is cut at any size.

use image::RgbImage;

use super::canvas::{label_size, text_width};
use super::colormap::{BACKGROUND, EDGE};
use crate::basin::Grid;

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
    pub left: u32,
    pub top: u32,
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
    (ticks.into_iter().step_by(every).collect(), step)
}

fn axis_names(grid: &Grid) -> (char, char) {
    let name = |a: usize| ['x', 'y', 'z'][a];
    (name(grid.axes.0), name(grid.axes.1))
}

/// The margins `with_axes` puts around a map of `grid`.
pub fn frame(grid: &Grid) -> Frame {
    let size = label_size(grid.height);
    let (_, v_name) = axis_names(grid);
    let (ticks, step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let widest = ticks.iter().map(|t| text_width(size, &tick_label(*t, step))).fold(0.0f32, f32::max);
    let left = widest + text_width(size, &v_name.to_string()) + 1.6 * size;
    Frame { left: left.ceil() as u32, top: (0.7 * size).ceil() as u32, bottom: (2.9 * size).ceil() as u32 }
}

/// `picture` (a map of `grid` at its top left, a legend beside it) inside a frame with
/// world-coordinate axes: ticks outward on the left and bottom edges, labelled at round
/// values, and the axes' names.
pub fn with_axes(picture: &RgbImage, grid: &Grid) -> RgbImage {
    use imageproc::drawing::{draw_filled_rect_mut, draw_text_mut};
    use imageproc::rect::Rect;
    let f = frame(grid);
    let size = label_size(grid.height);
    let font = super::canvas::font();
    let scale = ab_glyph::PxScale::from(size);
    let mut out = RgbImage::from_pixel(
        picture.width() + f.left,
        (picture.height().max(grid.height + f.bottom) + f.top).max(1),
        BACKGROUND,
    );
    image::imageops::overlay(&mut out, picture, i64::from(f.left), i64::from(f.top));
    let (w, h) = (grid.width as i32, grid.height as i32);
    let (x0, y0) = (f.left as i32, f.top as i32);
    let mut rect = |x: i32, y: i32, rw: u32, rh: u32| {
        if rw > 0 && rh > 0 {
            draw_filled_rect_mut(&mut out, Rect::at(x, y).of_size(rw, rh), EDGE);
        }
    };
    // The frame.
    rect(x0 - 1, y0 - 1, grid.width + 2, 1);
    rect(x0 - 1, y0 + h, grid.width + 2, 1);
    rect(x0 - 1, y0 - 1, 1, grid.height + 2);
    rect(x0 + w, y0 - 1, 1, grid.height + 2);
    let tick = (0.4 * size).round().max(2.0) as u32;
    let (u_name, v_name) = axis_names(grid);
    let (u_ticks, u_step) = shown_ticks(grid.u_range, grid.width, |s| text_width(size, s) + size);
    let (v_ticks, v_step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let mut labels = Vec::new();
    for t in u_ticks {
        let x = x0 + ((t - grid.u_range.0) / (grid.u_range.1 - grid.u_range.0) * f64::from(w)).round() as i32;
        rect(x, y0 + h + 1, 1, tick);
        let label = tick_label(t, u_step);
        let lw = text_width(size, &label) as i32;
        labels.push((x - lw / 2, y0 + h + 1 + tick as i32, label));
    }
    for t in v_ticks {
        let y = y0 + ((grid.v_range.1 - t) / (grid.v_range.1 - grid.v_range.0) * f64::from(h)).round() as i32;
        rect(x0 - 1 - tick as i32, y, tick, 1);
        let label = tick_label(t, v_step);
        let lw = text_width(size, &label) as i32;
        labels.push((x0 - 1 - tick as i32 - (0.3 * size) as i32 - lw, y - (0.6 * size) as i32, label));
    }
    let u_label = u_name.to_string();
    labels.push((
        x0 + w / 2 - text_width(size, &u_label) as i32 / 2,
        y0 + h + tick as i32 + (1.3 * size) as i32,
        u_label,
    ));
    labels.push(((0.3 * size) as i32, y0 + h / 2 - (0.6 * size) as i32, v_name.to_string()));
    for (x, y, text) in labels {
        draw_text_mut(&mut out, EDGE, x, y, scale, &font, &text);
    }
    out
}
