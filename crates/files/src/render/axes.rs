//! A map's panel: its title above it, world-coordinate axes around it (a frame, ticks at
//! round values with their labels, the axes' names) and its legend beside it, laid out from
//! measured text so that nothing is cut at any size.

use super::canvas::{Canvas, text_width, wrap};
use super::colormap::EDGE;
use super::legend::Legend;
use super::print::{MAP_SHARE_BESIDE, Print};
use super::svg::{Anchor, Figure, Svg, num};
use crate::error::{Error, Result};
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

/// A tick's label, with as many decimals as the step between ticks needs; in exponent form
/// where that would be more than 6 decimals on values below 1e-3 (a box of 1e-300 has 300).
pub fn tick_label(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-(step.log10()) - 1e-9).ceil().max(0.0) as usize };
    // -0 is 0.
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    let s = if decimals > 6 && v.abs() < 1e-3 {
        // The mantissa's digits down to the step's; 0 as itself.
        if v == 0.0 {
            return "0".into();
        }
        let digits = (v.abs().log10().floor() - step.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$e}")
    } else {
        format!("{v:.decimals$}")
    };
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

/// The margins `panel` puts around a map of `grid` with text of font `size`: the map's
/// top-left corner lies at `(left, top)`, whole pixels, so that its raster is drawn pixel
/// for pixel.
pub fn frame(grid: &Grid, size: f32) -> Frame {
    let (_, v_name) = axis_names(grid);
    let (ticks, step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let widest = ticks.iter().map(|t| text_width(size, &tick_label(*t, step))).fold(0.0f32, f32::max);
    let left = widest + text_width(size, &v_name.to_string()) + 1.6 * size;
    Frame { left: left.ceil() as u32, top: (1.9 * size).ceil() as u32, bottom: (2.9 * size).ceil() as u32 }
}

/// Where a panel's legend goes: right of the map, or below it where beside it would leave
/// the map too little of the printed width (a single column with 8 pt text).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    Beside,
    Below,
}

/// Where a panel's parts go with text of `size`.
struct Layout {
    /// The map's top-left corner, whole pixels, so that its raster is drawn pixel for pixel.
    map: (f64, f64),
    /// The legend's top-left corner.
    legend: (f64, f64),
    /// The figure's width.
    width: f64,
    /// The title's lines, wrapped to the printed width.
    title: Vec<String>,
}

/// The layout of a panel of `grid` with text of `size`, the legend `legend_width` wide at
/// that size at `place`, and the title wrapped to the printed width, `print_sizes` font
/// sizes.
fn layout(grid: &Grid, size: f32, legend_width: f64, title: &str, place: Place, print_sizes: f64) -> Layout {
    let s = f64::from(size);
    let f = frame(grid, size);
    let x0 = f64::from(f.left);
    let title = wrap(size, title, (print_sizes - 0.6) * s - x0);
    let y0 = f64::from(f.top) + (1.2 * s * (title.len().max(1) - 1) as f64).ceil();
    let w = f64::from(grid.width);
    let legend = match place {
        Place::Beside => ((x0 + w + 0.9 * s).ceil(), y0),
        // From the figure's left edge: the width of the vertical axis's labels is the legend's.
        Place::Below => (0.3 * s, (y0 + f64::from(grid.height) + f64::from(f.bottom) + 0.3 * s).ceil()),
    };
    let title_width = title.iter().map(|l| f64::from(text_width(size, l))).fold(0.0, f64::max);
    let width = (legend.0 + legend_width + 0.6 * s).max(x0 + w + 0.6 * s).max(x0 + title_width + 0.6 * s);
    Layout { map: (x0, y0), legend, width, title }
}

/// The text size at which the panel of `canvas` prints its text at `print.font_pt` with its
/// legend at `place`: the size whose ratio to the figure's width is `font_pt / width_pt`.
/// The margins grow with the text, so the size is found by iteration (each step a layout of
/// the margins alone; the map keeps its pixels); `None` where the margins alone would need
/// more than the width.
fn printed_size(canvas: &Canvas, legend: &Legend, title: &str, print: &Print, place: Place) -> Option<f32> {
    let ratio = print.font_pt / print.width_pt;
    let legend_per_size = legend.width() / f64::from(canvas.font_size());
    let width_at =
        |s: f64| layout(&canvas.grid, s as f32, legend_per_size * s, title, place, 1.0 / ratio).width;
    // The fixed point of s = ratio * width(s); width grows by less than 1/ratio per unit of s
    // wherever the margins leave the map room, so the iteration contracts there.
    let mut s = f64::from(canvas.font_size());
    for _ in 0..200 {
        let next = ratio * width_at(s);
        if (next - s).abs() <= 1e-6 * s {
            // The figure is a whole number of units wide: grow the text until the rounded-up
            // width still prints it at font_pt or more.
            let mut s = next;
            for _ in 0..64 {
                let need = ratio * width_at(s).ceil();
                if s >= need {
                    return Some(s as f32);
                }
                s = need;
            }
            return None;
        }
        if !next.is_finite() || next > 1e3 * f64::from(canvas.grid.width.max(canvas.grid.height)) {
            return None;
        }
        s = next;
    }
    None
}

/// The figure of one map printed at `print`: `title` above it, the map (its raster and
/// overlay, pixel for pixel) framed by world-coordinate axes, ticks outward on the left and
/// bottom edges labelled at round values, the axes named, and `legend` beside it (below it
/// where beside it would leave the map under `print::MAP_SHARE_BESIDE` of the width), scaled from
/// the canvas's text size to the printed one.
pub fn panel(canvas: &Canvas, legend: &Legend, title: &str, print: &Print) -> Result<Figure> {
    let grid = &canvas.grid;
    let print_sizes = print.width_pt / print.font_pt;
    let legend_width = |size: f32| legend.width() * f64::from(size) / f64::from(canvas.font_size());
    let beside = printed_size(canvas, legend, title, print, Place::Beside).filter(|&size| {
        let width = layout(grid, size, legend_width(size), title, Place::Beside, print_sizes).width;
        f64::from(grid.width) >= MAP_SHARE_BESIDE * width
    });
    let (size, place) = match beside {
        Some(size) => (size, Place::Beside),
        None => match printed_size(canvas, legend, title, print, Place::Below) {
            Some(size) => (size, Place::Below),
            None => {
                return Err(Error::input(format!(
                    "at --font-pt {} the axes and legend alone are wider than --width {} pt: widen the figure or shrink the text",
                    navfield_math::numbers::fmt(print.font_pt),
                    navfield_math::numbers::fmt(print.width_pt)
                )));
            }
        },
    };
    let f = frame(grid, size);
    let s = f64::from(size);
    let legend_scale = s / f64::from(canvas.font_size());
    let Layout { map: (x0, y0), legend: (legend_x, legend_y), width, title } =
        layout(grid, size, legend_width(size), title, place, print_sizes);
    let (w, h) = (f64::from(grid.width), f64::from(grid.height));
    // Below the map, a legend taller than a third of the map goes in two columns where
    // they fit the width.
    let columns = (place == Place::Below && legend.height() * legend_scale > h / 3.0)
        .then(|| legend.in_columns((width - legend_x - 0.6 * s) / legend_scale))
        .flatten();
    let (legend_drawing, legend_height) = match &columns {
        Some((drawing, _, height)) => (drawing, *height),
        None => (&legend.drawing, legend.height()),
    };
    let height = match place {
        Place::Beside => y0 + (h + f64::from(f.bottom)).max(legend_height * legend_scale) + 0.3 * s,
        Place::Below => legend_y + legend_height * legend_scale + 0.3 * s,
    };
    let mut svg = Svg::new();
    svg.text_lines((x0, 1.3 * s), s, 1.2 * s, EDGE, &title);
    let mut map = Svg::new();
    map.image(0.0, 0.0, &canvas.img);
    map.push_raw(canvas.overlay.body());
    svg.viewport(x0, y0, w, h, &map);
    // The frame and ticks as rectangles 1/16 of the text thick (0.5 pt at 8 pt).
    let line = s / 16.0;
    let mut rect = |x: f64, y: f64, rw: f64, rh: f64| svg.rect(x, y, rw, rh, Some(EDGE), None);
    rect(x0 - line, y0 - line, w + 2.0 * line, line);
    rect(x0 - line, y0 + h, w + 2.0 * line, line);
    rect(x0 - line, y0 - line, line, h + 2.0 * line);
    rect(x0 + w, y0 - line, line, h + 2.0 * line);
    let tick = 0.4 * s;
    let (u_name, v_name) = axis_names(grid);
    let (u_ticks, u_step) = shown_ticks(grid.u_range, grid.width, |s| text_width(size, s) + size);
    let (v_ticks, v_step) = shown_ticks(grid.v_range, grid.height, |_| 1.2 * size);
    let mut labels = Vec::new();
    for t in u_ticks {
        let x = x0 + (t - grid.u_range.0) / (grid.u_range.1 - grid.u_range.0) * w;
        rect(x - line / 2.0, y0 + h + line, line, tick);
        labels.push((x, y0 + h + line + tick + 0.95 * s, Anchor::Middle, tick_label(t, u_step)));
    }
    for t in v_ticks {
        let y = y0 + (grid.v_range.1 - t) / (grid.v_range.1 - grid.v_range.0) * h;
        rect(x0 - line - tick, y - line / 2.0, tick, line);
        labels.push((x0 - line - tick - 0.3 * s, y + 0.36 * s, Anchor::End, tick_label(t, v_step)));
    }
    labels.push((x0 + w / 2.0, y0 + h + tick + 2.25 * s, Anchor::Middle, u_name.to_string()));
    labels.push((0.3 * s, y0 + h / 2.0 + 0.36 * s, Anchor::Start, v_name.to_string()));
    for (x, y, anchor, text) in labels {
        svg.text(x, y, s, anchor, EDGE, &text);
    }
    svg.scaled(legend_x, legend_y, legend_scale, legend_drawing);
    // The map's and the legend's boxes, unpainted, for a reader (or a test) to find them.
    let legend_width = columns.as_ref().map_or(legend.width(), |c| c.1) * legend_scale;
    svg.push_raw(&format!(
        "<rect data-role=\"map\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>\n<rect data-role=\"legend-box\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>\n",
        num(x0),
        num(y0),
        num(w),
        num(h),
        num(legend_x),
        num(legend_y),
        num(legend_width),
        num(legend_height * legend_scale)
    ));
    Ok(Figure { width: width.ceil() as u32, height: height.ceil() as u32, drawing: svg })
}
