//! The column beside a map: swatches, markers and colour bars with their labels, stacked
//! from the top. It measures its text as it goes, so the figure is laid out around what it
//! holds and nothing is cut at any size.

use image::{Rgb, RgbImage};

use super::canvas::{Marker, text_width};
use super::colormap::EDGE;
use super::svg::{Anchor, Svg};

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
}

impl Legend {
    /// An empty column with text of font `size`, markers at the map's `unit`.
    pub fn new(size: f32, unit: f32) -> Legend {
        Legend { drawing: Svg::new(), size: f64::from(size), unit: f64::from(unit), width: 0.0, y: 0.0 }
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

    fn label(&mut self, x: f64, baseline: f64, s: &str) {
        self.drawing.text(x, baseline, self.size, Anchor::Start, EDGE, s);
        self.width = self.width.max(x + self.measure(s));
    }

    /// A line of text.
    pub fn line(&mut self, s: &str) {
        let baseline = self.y + 0.95 * self.size;
        self.label(0.0, baseline, s);
        self.y += 1.35 * self.size;
    }

    /// Empty space, `sizes` font sizes high.
    pub fn space(&mut self, sizes: f64) {
        self.y += sizes * self.size;
    }

    /// An entry: its key, then its label.
    pub fn entry(&mut self, key: Key, label: &str) {
        let s = self.size;
        let centre = (0.5 * s, self.y + 0.6 * s);
        match key {
            Key::Swatch(c) => {
                self.drawing.rect(0.0, self.y + 0.15 * s, 0.9 * s, 0.9 * s, Some(c), Some((EDGE, 1.0)))
            }
            Key::Marker(m) => m.draw(&mut self.drawing, centre, self.unit.min(s / 9.0)),
            Key::Blank => {}
        }
        self.label(1.4 * s, self.y + 0.95 * s, label);
        self.y += 1.45 * s;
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
        let s = self.size;
        let bar_w = 1.2 * s;
        let cap = 0.8 * s;
        let top = self.y + 0.5 * s + if clipped.1 { cap } else { 0.0 };
        let steps = 256u32;
        let strip = RgbImage::from_fn(1, steps, |_, y| colour(1.0 - (f64::from(y) + 0.5) / f64::from(steps)));
        self.drawing.image_scaled(0.0, top, bar_w, height, &strip);
        self.drawing.rect(0.0, top, bar_w, height, None, Some((EDGE, 1.0)));
        // Extended ends: the colour beyond the range, as a triangle pointing away.
        if clipped.1 {
            let c = colour(1.0);
            self.drawing.polygon(&[(0.0, top), (bar_w, top), (0.5 * bar_w, top - cap)], c, Some((EDGE, 1.0)));
        }
        if clipped.0 {
            let (b, c) = (top + height, colour(0.0));
            self.drawing.polygon(&[(0.0, b), (bar_w, b), (0.5 * bar_w, b + cap)], c, Some((EDGE, 1.0)));
        }
        for (t, label) in ticks {
            let y = top + (1.0 - t) * height;
            self.drawing.rect(bar_w, y - 0.5, 0.3 * s, 1.0, Some(EDGE), None);
            self.label(bar_w + 0.5 * s, y + 0.35 * s, label);
        }
        self.width = self.width.max(bar_w);
        self.y = top + height + if clipped.0 { cap } else { 0.0 } + 0.9 * s;
    }

    /// A horizontal colour bar `length` font sizes long, `colour(t)` from 0 at the left, with
    /// ticks at positions in [0, 1] and their labels below, each centred on its tick but
    /// kept right of the bar's left end; a label that would touch the one left of it is left out
    /// (its tick stays), as the uneven steps of a log scale crowd 1000 and 2000.
    pub fn horizontal_bar(&mut self, colour: &dyn Fn(f64) -> Rgb<u8>, length: f64, ticks: &[(f64, String)]) {
        let s = self.size;
        let (w, h) = (length * s, 0.9 * s);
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
            self.drawing.rect(x - 0.5, top + h, 1.0, tick, Some(EDGE), None);
            let half = 0.5 * self.measure(label);
            let centre = x.max(half);
            if centre - half < free_from {
                continue;
            }
            self.drawing.text(centre, baseline, s, Anchor::Middle, EDGE, label);
            self.width = self.width.max(centre + half);
            free_from = centre + half + 0.6 * s;
        }
        self.width = self.width.max(w);
        self.y = baseline + 0.6 * s;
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
