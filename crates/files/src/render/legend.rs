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

    /// A horizontal colour bar `length` font sizes long, `colour(t)` from 0 at the left,
    /// labelled at its ends.
    pub fn horizontal_bar(&mut self, colour: &dyn Fn(f64) -> Rgb<u8>, length: f64, ends: (&str, &str)) {
        let s = self.size;
        let (w, h) = (length * s, 0.9 * s);
        let steps = 256u32;
        let strip = RgbImage::from_fn(steps, 1, |x, _| colour((f64::from(x) + 0.5) / f64::from(steps)));
        let top = self.y + 0.2 * s;
        self.drawing.image_scaled(0.0, top, w, h, &strip);
        self.drawing.rect(0.0, top, w, h, None, Some((EDGE, 1.0)));
        let baseline = top + h + 1.05 * s;
        self.label(0.0, baseline, ends.0);
        self.drawing.text(w, baseline, s, Anchor::End, EDGE, ends.1);
        self.width = self.width.max(w).max(self.measure(ends.0) + self.measure(ends.1) + s);
        self.y = baseline + 0.6 * s;
    }
}
