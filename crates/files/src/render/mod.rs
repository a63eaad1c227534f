//! Pictures: colour maps, the canvas with its overlays, basin maps, field pictures and
//! trajectories, and side-by-side figures, all drawn through one layer (`svg`) and written
//! as PNG, SVG or PDF (`formats`).

pub mod axes;
pub mod basin;
pub mod canvas;
pub mod chart;
pub mod colormap;
pub mod continuation;
pub mod equilibria;
pub mod field;
pub mod formats;
pub mod legend;
pub mod print;
pub mod svg;

use navfield_engine::Grid;
use navfield_math::consts::{DEFAULT_EPS, DEFAULT_ETA};
use navfield_math::field::Field;
use navfield_math::flow::FlowParams;
use navfield_math::numbers::fmt;
use navfield_math::world::World;

/// A picture's title: the field, k and the outer barrier always; eta and eps where they are
/// not the paper's; for a 3-D world the plane and the coordinate held fixed.
pub fn picture_title(
    what: &str,
    field: &Field,
    flow: Option<&FlowParams>,
    world: &World,
    grid: &Grid,
) -> String {
    let mut t = format!(
        "{} {what}, k = {}, outer barrier {}",
        field.kind.name(),
        fmt(field.k),
        if field.outer_barrier { "on" } else { "off" }
    );
    if let Some(flow) = flow {
        if flow.eta != DEFAULT_ETA {
            t.push_str(&format!(", \u{3b7} = {}", fmt(flow.eta)));
        }
        if flow.eps != DEFAULT_EPS {
            t.push_str(&format!(", \u{3b5} = {}", fmt(flow.eps)));
        }
    }
    if let Some((plane, axis, at)) = slice_plane(world, grid) {
        t.push_str(&format!(", plane {plane} at {axis} = {}", fmt(at)));
    }
    t
}

/// For a 3-D world: the plane's two axes (e.g. `x-z`), the axis held fixed and its value.
pub fn slice_plane(world: &World, grid: &Grid) -> Option<(String, char, f64)> {
    if world.dim != 3 {
        return None;
    }
    let name = |a: usize| ['x', 'y', 'z'][a];
    let fixed = (0..3).find(|&a| a != grid.axes.0 && a != grid.axes.1)?;
    Some((format!("{}-{}", name(grid.axes.0), name(grid.axes.1)), name(fixed), grid.origin[fixed]))
}

/// What the target's marker is: whether the target lies in the picture's plane (up to the
/// rounding of the slice's coordinates), and what the marker means, for the legend.
pub fn target_marker(world: &World, grid: &Grid) -> (bool, String) {
    let off = target_offset(world, grid);
    if off.abs() <= 1e-9 * (1.0 + world.target.amax()) {
        (true, "white disc: the target".into())
    } else {
        (false, format!("white disc, black centre: the target's projection, {off:.3} off the plane"))
    }
}

/// Draws the target: a white disc where it lies in the picture's plane, else its projection
/// as a white disc with a black centre. Returns the marker and what it means.
pub fn draw_target(canvas: &mut canvas::Canvas, world: &World) -> (canvas::Marker, String) {
    let mut target = [0.0; 3];
    target[..world.dim].copy_from_slice(world.target.as_slice());
    let (in_plane, meaning) = target_marker(world, &canvas.grid);
    let marker = if in_plane { canvas::Marker::Target } else { canvas::Marker::TargetProjection };
    canvas.marker(marker, canvas.to_px(&target));
    (marker, meaning)
}

/// How far the target lies off the picture's plane (0 in 2-D).
pub fn target_offset(world: &World, grid: &Grid) -> f64 {
    match (0..3).find(|&a| a != grid.axes.0 && a != grid.axes.1) {
        Some(fixed) if world.dim == 3 => world.target[fixed] - grid.origin[fixed],
        _ => 0.0,
    }
}

/// The gap between panels of a composed figure, and around them, in font sizes.
const PANEL_GAP: f64 = 1.0;

/// The print of each panel of a figure of `columns` panels a row printed at `print`: the
/// same text, a column's share of the width after the gaps (`compose`).
pub fn panel_print(print: &print::Print, columns: usize) -> print::Print {
    let cols = columns.max(1) as f64;
    print.at_width((print.width_pt - (cols + 1.0) * PANEL_GAP * print.font_pt) / cols)
}

/// Panels side by side in a grid of `columns`, on white, each lettered (a), (b), ... above
/// its top-left corner, in reading order; the figure is laid out in points at `print`'s
/// width, each panel (laid out for `panel_print`) scaled to its column.
pub fn compose(panels: &[svg::Figure], columns: usize, print: &print::Print) -> svg::Figure {
    let f = print.font_pt;
    let gap = PANEL_GAP * f;
    let columns = columns.max(1);
    let cell = panel_print(print, columns).width_pt;
    let letter = 1.2 * f;
    let band = (letter * 1.3).ceil();
    let scale = |p: &svg::Figure| cell / f64::from(p.width.max(1));
    let rows: Vec<&[svg::Figure]> = panels.chunks(columns).collect();
    let row_heights: Vec<f64> =
        rows.iter().map(|r| r.iter().map(|p| f64::from(p.height) * scale(p)).fold(0.0, f64::max)).collect();
    let mut drawing = svg::Svg::new();
    let mut y = gap;
    for (r, row) in rows.iter().enumerate() {
        for (c, p) in row.iter().enumerate() {
            let x = gap + c as f64 * (cell + gap);
            let name = format!("({})", char::from(b'a' + ((r * columns + c) % 26) as u8));
            drawing.text(x, y + letter, letter, svg::Anchor::Start, colormap::EDGE, &name);
            drawing.scaled(x, y + band, scale(p), &p.drawing);
        }
        y += band + row_heights[r] + gap;
    }
    svg::Figure { width: print.width_pt.ceil() as u32, height: y.ceil() as u32, drawing }
}
