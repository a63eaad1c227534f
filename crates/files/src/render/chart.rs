//! Plots of data against two numeric axes (`continue --plot`, `sweep --plot`), drawn
//! through the layer, font, frame, ticks and palette of the maps and laid out in points for
//! a printed size (`Print`): the figure's user unit is one point, every text is at least the
//! print's font size, and line widths and markers scale with it. A row of panels shares one
//! plot-area size; legends are laid out from measured text and stand beside the plot areas
//! (right of a panel where there is room, else below), so they never cover data.
//!
//! The SVG names its parts for checks and tools: `data-role="data"` groups the plotted
//! marks, bars and areas; `data-role="legend"` groups a legend with its extent as a
//! `<rect data-role="legend-box">`; `data-role="ticks-x"` and `"ticks-y"` group an axis's
//! tick labels; `data-role="panel"` groups a panel: its grid, data and axes.

use std::fmt::Write as _;

use image::Rgb;

use super::canvas::text_width;
use super::colormap::EDGE;
use super::legend::{Key, Legend};
use super::print::Print;
use super::svg::{Anchor, Figure, Svg, colour, num};
use navfield_math::numbers::fmt;

/// The grid lines behind the data: a light grey that no data colour is.
const GRID: Rgb<u8> = Rgb([225, 225, 225]);

/// Sizes in points, from the print's text size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// The text size of every label, tick and legend entry.
    pub font: f64,
    /// The unit of line widths and markers: 1 pt at 8 pt text, scaled with the text.
    pub unit: f64,
}

impl Style {
    /// The sizes `print` asks for.
    pub fn of(print: &Print) -> Style {
        Style { font: print.font_pt, unit: print.font_pt / 8.0 }
    }

    /// The width of `s` at the text size, in the embedded DejaVu Sans.
    fn measure(&self, s: &str) -> f64 {
        f64::from(text_width(self.font as f32, s))
    }

    /// A figure title's size: a little larger than the rest.
    fn title(&self) -> f64 {
        1.15 * self.font
    }

    /// The length of a tick, outward from the frame.
    fn tick(&self) -> f64 {
        0.4 * self.font
    }

    /// The frame's and the ticks' line width.
    fn hairline(&self) -> f64 {
        0.5 * self.unit
    }
}

/// A tick's label: `v` rounded to the decimals the step between ticks needs, written as
/// `numbers::fmt` writes numbers (no exponent at these sizes, no trailing `.0`), with a true
/// minus sign as on the maps.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10() - 1e-9).ceil().max(0.0) as usize;
    let v = if v.abs() < 1e-9 * step { 0.0 } else { v };
    let rounded: f64 = format!("{v:.decimals$}").parse().unwrap_or(v);
    let s = fmt(rounded);
    if s.starts_with('-') { s.replacen('-', "\u{2212}", 1) } else { s }
}

/// The candidate tick sets of `range`, from the widest step to the narrowest: round
/// values 1, 2 or 5 times a power of ten apart (whole numbers only with `whole`), each set
/// with 3 to 12 ticks.
fn tick_sets((lo, hi): (f64, f64), whole: bool) -> Vec<(Vec<f64>, f64)> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let top = span.log10().ceil() as i32;
    let mut sets = Vec::new();
    for e in (top - 4..=top).rev() {
        for m in [5.0, 2.0, 1.0] {
            let step = m * 10f64.powi(e);
            if whole && step < 1.0 {
                continue;
            }
            let (first, last) = ((lo / step - 1e-9).ceil() as i64, (hi / step + 1e-9).floor() as i64);
            let count = last - first + 1;
            if (3..=12).contains(&count) {
                sets.push(((first..=last).map(|k| k as f64 * step).collect(), step));
            }
        }
    }
    sets
}

/// The ticks along an axis `length` points long: the most ticks, up to seven, whose
/// labels stand apart (`room` points from one tick to the next each label needs), else the
/// fewest candidates' set; at least three wherever the range has room for three round
/// values.
fn choose_ticks(range: (f64, f64), whole: bool, length: f64, room: impl Fn(&str) -> f64) -> (Vec<f64>, f64) {
    let sets = tick_sets(range, whole);
    let fits = |(ticks, step): &(Vec<f64>, f64)| {
        let apart = step * length / (range.1 - range.0);
        ticks.iter().all(|t| room(&tick_label(*t, *step)) <= apart)
    };
    sets.iter()
        .rev()
        .find(|s| s.0.len() <= 7 && fits(s))
        .or_else(|| sets.iter().find(|s| fits(s)))
        .or_else(|| sets.first())
        .cloned()
        .unwrap_or((vec![range.0], 1.0))
}

/// One panel of a plot: its title, its axes' names and the data ranges they show.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Above the plot area.
    pub title: String,
    /// The horizontal axis's name.
    pub x_name: String,
    /// The vertical axis's name, along it.
    pub y_name: String,
    /// The horizontal axis's range.
    pub x: (f64, f64),
    /// The vertical axis's range.
    pub y: (f64, f64),
    /// Ticks at whole numbers only along x (an obstacle count).
    pub whole_x: bool,
}

impl Panel {
    /// The widest label among `range`'s candidate ticks.
    fn widest_label(range: (f64, f64), whole: bool, st: &Style) -> f64 {
        tick_sets(range, whole)
            .iter()
            .flat_map(|(t, step)| t.iter().map(|v| st.measure(&tick_label(*v, *step))).collect::<Vec<_>>())
            .fold(0.0, f64::max)
    }

    /// Points left of the plot area: the vertical axis's name, its widest possible tick
    /// label and the ticks.
    fn left_room(&self, st: &Style) -> f64 {
        1.3 * st.font + Panel::widest_label(self.y, false, st) + 0.3 * st.font + st.tick()
    }

    /// Points right of the plot area: half the widest possible tick label below its right
    /// end.
    fn right_room(&self, st: &Style) -> f64 {
        0.5 * Panel::widest_label(self.x, self.whole_x, st)
    }

    /// Points above the plot area: the panel's title.
    fn top_room(st: &Style) -> f64 {
        1.7 * st.font
    }

    /// Points below the plot area: the ticks, their labels and the axis's name.
    fn bottom_room(st: &Style) -> f64 {
        st.tick() + 2.55 * st.font
    }
}

/// A panel's plot area on the figure, in points, and the mapping of data into it.
#[derive(Clone, Debug)]
pub struct Plot {
    panel: Panel,
    /// The plot area's left edge.
    pub left: f64,
    /// Its top edge.
    pub top: f64,
    /// Its width.
    pub width: f64,
    /// Its height.
    pub height: f64,
    x_ticks: (Vec<f64>, f64),
    y_ticks: (Vec<f64>, f64),
}

impl Plot {
    fn new(panel: &Panel, st: &Style, (left, top, width, height): (f64, f64, f64, f64)) -> Plot {
        let x_ticks = choose_ticks(panel.x, panel.whole_x, width, |s| st.measure(s) + st.font);
        let y_ticks = choose_ticks(panel.y, false, height, |_| 1.5 * st.font);
        Plot { panel: panel.clone(), left, top, width, height, x_ticks, y_ticks }
    }

    /// The figure's point where the data point `(x, y)` is drawn.
    pub fn at(&self, (x, y): (f64, f64)) -> (f64, f64) {
        let p = &self.panel;
        (
            self.left + (x - p.x.0) / (p.x.1 - p.x.0) * self.width,
            self.top + (p.y.1 - y) / (p.y.1 - p.y.0) * self.height,
        )
    }

    /// Light lines at the ticks, behind the data.
    fn grid(&self, svg: &mut Svg, st: &Style) {
        let mut runs = Vec::new();
        for &t in &self.x_ticks.0 {
            let (x, _) = self.at((t, self.panel.y.0));
            runs.push(vec![(x, self.top), (x, self.top + self.height)]);
        }
        for &t in &self.y_ticks.0 {
            let (_, y) = self.at((self.panel.x.0, t));
            runs.push(vec![(self.left, y), (self.left + self.width, y)]);
        }
        svg.polylines(&runs, 0.4 * st.unit, GRID);
    }

    /// The frame, the ticks outward on the left and bottom edges with their labels, the axes'
    /// names and the panel's title, over the data.
    fn axes(&self, st: &Style) -> Svg {
        let s = st.font;
        let (l, t, w, h) = (self.left, self.top, self.width, self.height);
        let mut svg = Svg::new();
        svg.rect(l, t, w, h, None, Some((EDGE, st.hairline())));
        let mut marks = Vec::new();
        let mut x_labels = Svg::new();
        for &v in &self.x_ticks.0 {
            let (x, _) = self.at((v, self.panel.y.0));
            marks.push(vec![(x, t + h), (x, t + h + st.tick())]);
            let label = tick_label(v, self.x_ticks.1);
            x_labels.text(x, t + h + st.tick() + 0.95 * s, s, Anchor::Middle, EDGE, &label);
        }
        let mut y_labels = Svg::new();
        for &v in &self.y_ticks.0 {
            let (_, y) = self.at((self.panel.x.0, v));
            marks.push(vec![(l - st.tick(), y), (l, y)]);
            let label = tick_label(v, self.y_ticks.1);
            y_labels.text(l - st.tick() - 0.3 * s, y + 0.36 * s, s, Anchor::End, EDGE, &label);
        }
        svg.polylines(&marks, st.hairline(), EDGE);
        group(&mut svg, "data-role=\"ticks-x\"", &x_labels);
        group(&mut svg, "data-role=\"ticks-y\"", &y_labels);
        svg.text(l + w / 2.0, t + h + st.tick() + 2.3 * s, s, Anchor::Middle, EDGE, &self.panel.x_name);
        // The vertical axis's name reads upward along it.
        let (nx, ny) = (l - self.panel.left_room(st) + 0.95 * s, t + h / 2.0);
        let mut name = Svg::new();
        name.text(nx, ny, s, Anchor::Middle, EDGE, &self.panel.y_name);
        group(&mut svg, &format!("transform=\"rotate(-90 {} {})\"", num(nx), num(ny)), &name);
        svg.text(l + w / 2.0, t - 0.6 * s, s, Anchor::Middle, EDGE, &self.panel.title);
        svg
    }
}

/// `inner` as a group with `attributes`.
pub fn group(svg: &mut Svg, attributes: &str, inner: &Svg) {
    svg.push_raw(&format!("<g {attributes}>\n"));
    svg.push_raw(inner.body());
    svg.push_raw("</g>\n");
}

/// The dash pattern of dashed lines, dash and gap: a legend key (1.1 font sizes, 8.8
/// units) holds exactly two dashes.
fn dash_pattern(st: &Style) -> String {
    format!("{} {}", num(3.4 * st.unit), num(2.0 * st.unit))
}

/// A dashed straight line from `a` to `b`, `width` wide.
pub fn dashed_line(svg: &mut Svg, a: (f64, f64), b: (f64, f64), width: f64, c: Rgb<u8>, st: &Style) {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<path d=\"M{} {} L{} {}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-dasharray=\"{}\"/>",
        num(a.0),
        num(a.1),
        num(b.0),
        num(b.1),
        colour(c),
        num(width),
        dash_pattern(st)
    );
    svg.push_raw(&s);
}

/// How a series is drawn, as its legend key shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A filled area: a swatch.
    Area(Rgb<u8>),
    /// A line of `data_line` width, dashed or solid, with the series' dot on it or not.
    Line {
        /// Its colour.
        colour: Rgb<u8>,
        /// Dashed as `dashed_line` draws, else solid.
        dashed: bool,
        /// With a dot of `dot_radius` in the middle, as the series' points are drawn.
        dot: bool,
    },
    /// An open circle, as `ring` draws.
    Ring(Rgb<u8>),
    /// A vertical interval bar with caps, as `interval_bar` draws.
    Bar(Rgb<u8>),
}

impl Style {
    /// A data line's width.
    pub fn data_line(&self) -> f64 {
        self.unit
    }

    /// The radius of a series' dots.
    pub fn dot_radius(&self) -> f64 {
        1.4 * self.unit
    }

    /// The radius of an open circle (a birth or a death).
    pub fn ring_radius(&self) -> f64 {
        2.6 * self.unit
    }

    /// An open circle's outline width.
    pub fn ring_line(&self) -> f64 {
        0.8 * self.unit
    }
}

/// An open circle of `ring_radius` at `at`: the lines under it show through.
pub fn ring(svg: &mut Svg, at: (f64, f64), c: Rgb<u8>, st: &Style) {
    svg.push_raw(&format!(
        "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"/>\n",
        num(at.0),
        num(at.1),
        num(st.ring_radius()),
        colour(c),
        num(st.ring_line())
    ));
}

/// A vertical interval from `lo` to `hi` (figure points) at `x`, with caps, as one path.
pub fn interval_bar(svg: &mut Svg, x: f64, (lo, hi): (f64, f64), c: Rgb<u8>, st: &Style) {
    let cap = 1.6 * st.unit;
    let runs =
        [vec![(x, lo), (x, hi)], vec![(x - cap, lo), (x + cap, lo)], vec![(x - cap, hi), (x + cap, hi)]];
    svg.polylines(&runs, 0.7 * st.unit, c);
}

/// Draws `mark` as a legend key in the box from `(x, y)` of a key's size (1.1 by 1.2 font
/// sizes): the series as the plot draws it.
fn key(svg: &mut Svg, mark: Mark, (x, y): (f64, f64), st: &Style) {
    let s = st.font;
    let (w, cy) = (1.1 * s, y + 0.6 * s);
    match mark {
        Mark::Area(c) => {
            svg.rect(x + 0.1 * s, y + 0.15 * s, 0.9 * s, 0.9 * s, Some(c), Some((EDGE, st.hairline())))
        }
        Mark::Line { colour: c, dashed, dot } => {
            if dashed {
                dashed_line(svg, (x, cy), (x + w, cy), st.data_line(), c, st);
            } else {
                svg.polylines(&[vec![(x, cy), (x + w, cy)]], st.data_line(), c);
            }
            if dot {
                svg.circle((x + w / 2.0, cy), st.dot_radius(), c, None);
            }
        }
        Mark::Ring(c) => ring(svg, (x + w / 2.0, cy), c, st),
        Mark::Bar(c) => interval_bar(svg, x + w / 2.0, (y + 0.1 * s, y + 1.1 * s), c, st),
    }
}

/// A legend laid out: what it draws from its top-left corner at (0, 0), and its size.
#[derive(Clone)]
struct Block {
    drawing: Svg,
    width: f64,
    height: f64,
}

/// The entries as one column, in order from the top.
fn column(entries: &[(Mark, String)], st: &Style) -> Block {
    let mut legend = Legend::new(st.font as f32, st.unit as f32);
    for (mark, label) in entries {
        let y = legend.height();
        key(&mut legend.drawing, *mark, (0.0, y), st);
        legend.entry(Key::Blank, label);
    }
    // The last entry's pitch below its text is no part of the legend.
    let height = (legend.height() - 0.25 * st.font).max(0.0);
    Block { width: legend.width(), height, drawing: legend.drawing }
}

/// The entries side by side, in reading order, in lines no wider than `width`.
fn rows(entries: &[(Mark, String)], st: &Style, width: f64) -> Block {
    let gap = 1.2 * st.font;
    let (mut x, mut y, mut widest, mut line_h) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut drawing = Svg::new();
    for entry in entries {
        let one = column(std::slice::from_ref(entry), st);
        if x > 0.0 && x + one.width > width {
            x = 0.0;
            y += line_h;
        }
        drawing.translated(x, y, &one.drawing);
        widest = widest.max(x + one.width);
        line_h = line_h.max(one.height + 0.45 * st.font);
        x += one.width + gap;
    }
    let height = if entries.is_empty() { 0.0 } else { y + line_h - 0.45 * st.font };
    Block { drawing, width: widest, height }
}

/// `block` at `(x, y)` as a legend group with its extent.
fn place(svg: &mut Svg, (x, y): (f64, f64), block: &Block) {
    let mut inner = Svg::new();
    inner.push_raw(&format!(
        "<rect data-role=\"legend-box\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>\n",
        num(x),
        num(y),
        num(block.width),
        num(block.height)
    ));
    inner.translated(x, y, &block.drawing);
    group(svg, "data-role=\"legend\"", &inner);
}

/// Where the legends go.
pub enum Legends {
    /// One per panel, in the panels' order: right of its panel where the row has room for
    /// plot areas at least `MIN_PLOT` font sizes wide; else below it, where each entry fits
    /// the panel's width; else one below the other across the row.
    Each(Vec<Vec<(Mark, String)>>),
    /// One for the whole row, centred below it.
    Shared(Vec<(Mark, String)>),
}

/// The narrowest plot area beside a legend, in font sizes.
const MIN_PLOT: f64 = 14.0;

/// A row of panels laid out for `print`: the title above, the panels' plot areas of one
/// size, `aspect` high for their width (or as high as their vertical axes' names are long),
/// and their legends.
pub struct Layout {
    style: Style,
    /// The panels' plot areas, in the order given.
    pub plots: Vec<Plot>,
    legends: Vec<((f64, f64), Block)>,
    title: Option<(f64, String)>,
    width: f64,
    height: f64,
}

impl Layout {
    /// Lays out `panels` in a row `print.width_pt` wide, `title` (if any) above them.
    pub fn row(
        print: &Print,
        title: Option<&str>,
        panels: &[Panel],
        legends: Legends,
        aspect: f64,
    ) -> Layout {
        let st = Style::of(print);
        let s = st.font;
        let margin = 0.5 * s;
        let width = print.width_pt.round();
        let inner = width - 2.0 * margin;
        let title_room = if title.is_some() { 1.6 * st.title() } else { 0.0 };
        let n = panels.len().max(1) as f64;
        let lefts: Vec<f64> = panels.iter().map(|p| p.left_room(&st)).collect();
        let rights: Vec<f64> = panels.iter().map(|p| p.right_room(&st)).collect();
        let (gap_panels, gap_legend, gap_below) = (1.4 * s, 0.9 * s, 0.4 * s);
        let margins: f64 = lefts.iter().chain(&rights).sum();
        let plot_width = |beside: f64| (inner - margins - beside - (n - 1.0) * gap_panels) / n;
        let side = match &legends {
            Legends::Each(each) => {
                let blocks: Vec<Block> = each.iter().map(|e| column(e, &st)).collect();
                let beside: f64 = blocks.iter().map(|b| gap_legend + b.width).sum();
                (plot_width(beside) >= MIN_PLOT * s).then_some((blocks, beside))
            }
            Legends::Shared(_) => None,
        };
        let plot_w = plot_width(side.as_ref().map_or(0.0, |(_, beside)| *beside)).max(4.0 * s);
        // Tall enough for each vertical axis's name to fit along it.
        let names = panels.iter().map(|p| st.measure(&p.y_name) + s).fold(8.0 * s, f64::max);
        let plot_h = (aspect * plot_w).max(names);
        let top = margin + title_room + Panel::top_room(&st);
        let below = top + plot_h + Panel::bottom_room(&st);
        let mut plots = Vec::new();
        let mut placed = Vec::new();
        let mut bottom = below;
        // Each panel's extent across the row: from its left room to its right room.
        let mut spans = Vec::new();
        let mut x = margin;
        for (k, panel) in panels.iter().enumerate() {
            let left = x + lefts[k];
            plots.push(Plot::new(panel, &st, (left, top, plot_w, plot_h)));
            spans.push((x, left + plot_w + rights[k]));
            x = left + plot_w + rights[k];
            if let Some((blocks, _)) = &side {
                bottom = bottom.max(top + blocks[k].height);
                placed.push(((x + gap_legend, top), blocks[k].clone()));
                x += gap_legend + blocks[k].width;
            }
            x += gap_panels;
        }
        match (&side, &legends) {
            (None, Legends::Each(each)) => {
                let under: Vec<Block> =
                    each.iter().zip(&spans).map(|(e, (a, b))| rows(e, &st, b - a)).collect();
                if under.iter().zip(&spans).all(|(block, (a, b))| block.width <= b - a) {
                    for (block, (a, _)) in under.into_iter().zip(&spans) {
                        bottom = bottom.max(below + gap_below + block.height);
                        placed.push(((*a, below + gap_below), block));
                    }
                } else {
                    for e in each {
                        let block = rows(e, &st, inner);
                        placed.push(((margin, bottom + gap_below), block.clone()));
                        bottom += gap_below + block.height;
                    }
                }
            }
            (_, Legends::Shared(entries)) => {
                let block = rows(entries, &st, inner);
                let at = (margin + (inner - block.width) / 2.0, bottom + gap_below);
                bottom = at.1 + block.height;
                placed.push((at, block));
            }
            _ => {}
        }
        Layout {
            style: st,
            plots,
            legends: placed,
            title: title.map(|t| (margin + 1.15 * st.title(), t.to_string())),
            width,
            height: (bottom + margin).ceil(),
        }
    }

    /// The figure: each panel's grid, then its data (`data`, one drawing per panel, in
    /// figure points), then its axes, and the legends and the title.
    pub fn finish(self, data: Vec<Svg>) -> Figure {
        let st = self.style;
        let mut svg = Svg::new();
        if let Some((baseline, title)) = &self.title {
            svg.text(self.width / 2.0, *baseline, st.title(), Anchor::Middle, EDGE, title);
        }
        for (plot, marks) in self.plots.iter().zip(&data) {
            let mut panel = Svg::new();
            plot.grid(&mut panel, &st);
            group(&mut panel, "data-role=\"data\"", marks);
            panel.push_raw(plot.axes(&st).body());
            group(&mut svg, "data-role=\"panel\"", &panel);
        }
        for (at, block) in &self.legends {
            place(&mut svg, *at, block);
        }
        Figure { width: self.width as u32, height: self.height as u32, drawing: svg }
    }
}
