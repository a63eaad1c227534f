//! The column beside a map: swatches, markers and colour bars with their labels, stacked
//! from the top. It measures its text as it goes, so the figure is laid out around what it
//! holds and nothing is cut at any size.

use image::{Rgb, RgbImage};

use super::canvas::{Canvas, Marker, text_width, wrap};
use super::colormap::EDGE;
use super::svg::{Anchor, Svg};

/// Outlines are this many times thinner than the text (0.5 pt at 8 pt).
const LINE_SIZES: f64 = 16.0;

/// What stands left of a legend entry's label.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    /// A square of the class's colour.
    Swatch(Rgb<u8>),
    /// The marker as drawn on the map.
    Marker(Marker),
    /// Nothing: a note in the list.
    Blank,
}

/// A legend being laid out: entries stacked from the top, its size growing with what it
/// holds as measured in the embedded font.
pub struct Legend {
    /// What is drawn so far, in the legend's coordinates: its top-left corner at (0, 0).
    pub drawing: Svg,
    size: f64,
    unit: f64,
    width: f64,
    y: f64,
    /// The widest a line of text may be: longer labels wrap at spaces.
    max_width: f64,
    /// Where each item (entry, line, space, bar) ends: the drawing's length so far, the
    /// height so far, the width so far, the item's own width, and whether a column may break
    /// there (not between a bar and its caption), for `in_columns`.
    ends: Vec<(usize, f64, f64, f64, bool)>,
    /// The width of the item being drawn.
    item_width: f64,
}

impl Legend {
    /// An empty column with text of font `size`, markers at the map's `unit`.
    pub fn new(size: f32, unit: f32) -> Legend {
        Legend {
            drawing: Svg::new(),
            size: f64::from(size),
            unit: f64::from(unit),
            width: 0.0,
            y: 0.0,
            max_width: f64::INFINITY,
            ends: Vec::new(),
            item_width: 0.0,
        }
    }

    /// Marks the end of an item, where a column may break.
    fn end_item(&mut self) {
        self.ends.push((self.drawing.body().len(), self.y, self.width, self.item_width, true));
        self.item_width = 0.0;
    }

    /// Keeps the next item in the column of the one before (a bar with its caption).
    fn keep_with_previous(&mut self) {
        if let Some(last) = self.ends.last_mut() {
            last.4 = false;
        }
    }

    /// Grows the legend's and the item's width to reach `x`.
    fn widen(&mut self, x: f64) {
        self.width = self.width.max(x);
        self.item_width = self.item_width.max(x);
    }

    /// The legend in two columns side by side, the items in order, broken where the columns'
    /// heights come nearest, if the two fit `max_width`: its drawing, width and height. Below
    /// a map at a column's width a legend of a dozen lines would otherwise double the
    /// figure's height.
    pub fn in_columns(&self, max_width: f64) -> Option<(Svg, f64, f64)> {
        let gap = 1.2 * self.size;
        let body = self.drawing.body();
        // The break after item k: the first column is items ..=k, the second the rest.
        let (at, first_height, first_width, ..) = self
            .ends
            .iter()
            .take(self.ends.len().saturating_sub(1))
            .filter(|e| e.4)
            .min_by(|a, b| {
                let off = |e: &&(usize, f64, f64, f64, bool)| (e.1 - (self.y - e.1)).abs();
                off(a).total_cmp(&off(b))
            })
            .copied()?;
        let second_width = self.ends.iter().filter(|e| e.0 > at).map(|e| e.3).fold(0.0, f64::max);
        let width = first_width + gap + second_width;
        if width > max_width {
            return None;
        }
        let mut first = Svg::new();
        first.push_raw(&body[..at]);
        let mut second = Svg::new();
        second.push_raw(&body[at..]);
        let mut drawing = Svg::new();
        drawing.push_raw(first.body());
        drawing.translated(first_width + gap, -first_height, &second);
        Some((drawing, width, first_height.max(self.y - first_height)))
    }

    /// An empty legend for the map of `canvas`: its text at the canvas's size, its markers
    /// at the map's, and its labels wrapped to the printed width less the panel's margins of
    /// 0.9 font sizes (`axes::panel` puts a legend below the map from the figure's left edge).
    pub fn for_canvas(canvas: &Canvas) -> Legend {
        // Below the map, half that, for two columns side by side (`in_columns`), where a
        // column holds 12 font sizes (a panel of figure3 at a column's width does not).
        let full = canvas.width_sizes() - 1.5;
        let half = (full - 1.2) / 2.0;
        let sizes = if canvas.legend_below() && half >= 12.0 { half } else { full };
        Legend::new(canvas.font_size(), canvas.unit()).wrapped_at(sizes * f64::from(canvas.font_size()))
    }

    /// The legend with labels wrapped at spaces to fit `max_width` (from the key's edge):
    /// a legend below a map at a column's width holds no line wider than the figure.
    pub fn wrapped_at(mut self, max_width: f64) -> Legend {
        self.max_width = max_width;
        self
    }

    /// The width its contents take, in pixels: the widest entry or bar.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// The height its contents take so far, in pixels: where the next entry goes.
    pub fn height(&self) -> f64 {
        self.y
    }

    fn measure(&self, s: &str) -> f64 {
        f64::from(text_width(self.size as f32, s))
    }

    /// `s` from `x` with its first baseline at `baseline`, wrapped at spaces to
    /// `max_width`; returns how many lines it took.
    fn label(&mut self, x: f64, baseline: f64, s: &str) -> usize {
        let lines = wrap(self.size as f32, s, self.max_width - x);
        self.drawing.text_lines((x, baseline), self.size, 1.2 * self.size, EDGE, &lines);
        for line in &lines {
            self.widen(x + self.measure(line));
        }
        lines.len().max(1)
    }

    /// A line of text (more where it wraps).
    pub fn line(&mut self, s: &str) {
        let baseline = self.y + 0.95 * self.size;
        let lines = self.label(0.0, baseline, s);
        self.y += (1.35 + 1.2 * (lines - 1) as f64) * self.size;
        self.end_item();
    }

    /// Empty space, `sizes` font sizes high.
    pub fn space(&mut self, sizes: f64) {
        self.y += sizes * self.size;
        self.end_item();
    }

    /// An entry: its key, then its label.
    pub fn entry(&mut self, key: Key, label: &str) {
        let s = self.size;
        let centre = (0.5 * s, self.y + 0.6 * s);
        match key {
            Key::Swatch(c) => self.drawing.rect(
                0.0,
                self.y + 0.15 * s,
                0.9 * s,
                0.9 * s,
                Some(c),
                Some((EDGE, s / LINE_SIZES)),
            ),
            Key::Marker(m) => m.draw(&mut self.drawing, centre, self.unit.min(s / 9.0)),
            Key::Blank => {}
        }
        let lines = self.label(1.4 * s, self.y + 0.95 * s, label);
        self.y += (1.45 + 1.2 * (lines - 1) as f64) * s;
        self.end_item();
    }

    /// Each of `entries` in turn, as `entry` draws one.
    pub fn entries(&mut self, entries: &[(Key, String)]) {
        for (key, label) in entries {
            self.entry(*key, label);
        }
    }

    /// A vertical colour bar `height` high: `colour(t)` for t from 0 at the bottom to 1 at
    /// the top, ticks at positions in [0, 1] with their labels on the right, and triangles
    /// at the ends where values beyond them were drawn in the end colours.
    pub fn vertical_bar(
        &mut self,
        colour: &dyn Fn(f64) -> Rgb<u8>,
        height: f64,
        ticks: &[(f64, String)],
        clipped: (bool, bool),
    ) {
        self.keep_with_previous();
        let s = self.size;
        let bar_w = 1.2 * s;
        let cap = 0.8 * s;
        let top = self.y + 0.5 * s + if clipped.1 { cap } else { 0.0 };
        let steps = 256u32;
        let strip = RgbImage::from_fn(1, steps, |_, y| colour(1.0 - (f64::from(y) + 0.5) / f64::from(steps)));
        self.drawing.image_scaled(0.0, top, bar_w, height, &strip);
        self.drawing.rect(0.0, top, bar_w, height, None, Some((EDGE, s / LINE_SIZES)));
        // Extended ends: the colour beyond the range, as a triangle pointing away.
        if clipped.1 {
            let c = colour(1.0);
            self.drawing.polygon(
                &[(0.0, top), (bar_w, top), (0.5 * bar_w, top - cap)],
                c,
                Some((EDGE, s / LINE_SIZES)),
            );
        }
        if clipped.0 {
            let (b, c) = (top + height, colour(0.0));
            self.drawing.polygon(
                &[(0.0, b), (bar_w, b), (0.5 * bar_w, b + cap)],
                c,
                Some((EDGE, s / LINE_SIZES)),
            );
        }
        for (t, label) in ticks {
            let y = top + (1.0 - t) * height;
            let line = s / LINE_SIZES;
            self.drawing.rect(bar_w, y - 0.5 * line, 0.3 * s, line, Some(EDGE), None);
            self.label(bar_w + 0.5 * s, y + 0.35 * s, label);
        }
        self.widen(bar_w);
        self.y = top + height + if clipped.0 { cap } else { 0.0 } + 0.9 * s;
        self.end_item();
    }

    /// A horizontal colour bar `length` font sizes long, `colour(t)` from 0 at the left, with
    /// ticks at positions in [0, 1] and their labels below, each centred on its tick but
    /// kept right of the bar's left end; a label that would touch the one left of it is left out
    /// (its tick stays), as the uneven steps of a log scale crowd 1000 and 2000.
    pub fn horizontal_bar(&mut self, colour: &dyn Fn(f64) -> Rgb<u8>, length: f64, ticks: &[(f64, String)]) {
        self.keep_with_previous();
        let s = self.size;
        // No longer than a line may be.
        let (w, h) = ((length * s).min(self.max_width), 0.9 * s);
        let steps = 256u32;
        let strip = RgbImage::from_fn(steps, 1, |x, _| colour((f64::from(x) + 0.5) / f64::from(steps)));
        let top = self.y + 0.2 * s;
        self.drawing.image_scaled(0.0, top, w, h, &strip);
        self.drawing.rect(0.0, top, w, h, None, Some((EDGE, s / LINE_SIZES)));
        let tick = 0.3 * s;
        let baseline = top + h + tick + 0.95 * s;
        let mut free_from = f64::NEG_INFINITY;
        for (t, label) in ticks {
            let x = t.clamp(0.0, 1.0) * w;
            let line = s / LINE_SIZES;
            self.drawing.rect(x - 0.5 * line, top + h, line, tick, Some(EDGE), None);
            let half = 0.5 * self.measure(label);
            let centre = x.max(half);
            if centre - half < free_from {
                continue;
            }
            self.drawing.text(centre, baseline, s, Anchor::Middle, EDGE, label);
            self.widen(centre + half);
            free_from = centre + half + 0.6 * s;
        }
        self.widen(w);
        self.y = baseline + 0.6 * s;
        self.end_item();
    }
}

/// Ticks for a colour bar over `(lo, hi)` on a linear scale, with their labels: multiples of
/// the largest step of 1, 2 or 5 times a power of ten that puts at least three inside, so a
/// bar is never read from its two ends alone. Labels are the shortest decimals ("24", "22.5",
/// never "24.0" or "2.4e1"), minus signs typeset as such.
pub fn bar_ticks((lo, hi): (f64, f64)) -> Vec<(f64, String)> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Vec::new();
    }
    let top = span.log10().floor() as i32;
    for e in (top - 3..=top).rev() {
        for m in [5i64, 2, 1] {
            let step: f64 = format!("{m}e{e}").parse().expect("a decimal");
            let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
            if last - first + 1 >= 3 {
                return (first..=last)
                    .map(|k| {
                        // The value from its decimal form: k m 10^e, exact where it is short.
                        let v: f64 = format!("{}e{e}", k * m).parse().expect("a decimal");
                        let label = navfield_math::numbers::fmt(v);
                        let label = match label.strip_prefix('-') {
                            Some(rest) => format!("\u{2212}{rest}"),
                            None => label,
                        };
                        ((v - lo) / span, label)
                    })
                    .collect();
            }
        }
    }
    Vec::new()
}

#[cfg(test)]
mod tests {
    use super::bar_ticks;

    #[test]
    fn colour_bars_get_three_or_more_round_ticks_inside() {
        for (range, want) in [
            ((21.0, 27.5), vec!["22", "24", "26"]),
            ((23.5, 27.7), vec!["24", "25", "26", "27"]),
            ((-0.3, 0.35), vec!["\u{2212}0.2", "0", "0.2"]),
            ((0.0, 1.0), vec!["0", "0.5", "1"]),
            ((1e-7, 3.1e-7), vec!["1e-7", "2e-7", "3e-7"]),
        ] {
            let ticks = bar_ticks(range);
            let labels: Vec<&str> = ticks.iter().map(|(_, l)| l.as_str()).collect();
            assert_eq!(labels, want, "{range:?}");
            assert!(ticks.iter().all(|(t, _)| (0.0..=1.0).contains(t)), "{ticks:?}");
        }
    }
}
