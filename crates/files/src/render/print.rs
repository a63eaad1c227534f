//! A figure's printed size: its width on the page and the size of its text, in points
//! (1/72 in), independent of a map's resolution (`--width`, `--font-pt`). Every figure is
//! laid out so that its text prints at `font_pt` when the figure is `width_pt` wide, and its
//! files say that size: SVG `width`/`height` in points, the PDF's page, the PNG's pHYs.

use crate::error::{Error, Result};

/// Points per inch.
pub const PT_PER_IN: f64 = 72.0;

/// The smallest text a figure may print: journals ask for 7 to 8 pt.
pub const MIN_FONT_PT: f64 = 7.0;

/// The range of a figure's width: from a thumbnail to a poster.
pub const WIDTH_RANGE_PT: (f64, f64) = (72.0, 72.0 * 60.0);

/// The range of the text size: from the journals' least to a poster's.
pub const FONT_RANGE_PT: (f64, f64) = (MIN_FONT_PT, 72.0);

/// A single column of a two-column paper (3.5 in).
pub const COLUMN_PT: f64 = 3.5 * PT_PER_IN;

/// A page width of a two-column paper (7 in).
pub const PAGE_PT: f64 = 7.0 * PT_PER_IN;

/// The least share of a map figure's width the map keeps with its legend beside it; below
/// that the legend goes below the map (`axes::panel`, `canvas::label_size`).
pub const MAP_SHARE_BESIDE: f64 = 0.55;

/// The default text size, in points.
pub const DEFAULT_FONT_PT: f64 = 8.0;

/// How an SVG file carries its text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SvgText {
    /// `<text>` elements in DejaVu Sans: editable, laid out as navfield measured it where
    /// the reader has DejaVu Sans (`--svg-text text`, the default).
    Text,
    /// Every glyph as a path: the same picture in every reader, no font needed
    /// (`--svg-text paths`).
    Paths,
}

/// How a figure is printed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Print {
    /// The figure's width on the page, in points.
    pub width_pt: f64,
    /// The text's size at that width, in points (the em, as SVG's `font-size` means it).
    pub font_pt: f64,
    /// How an SVG file carries the text.
    pub svg_text: SvgText,
}

impl Print {
    /// One panel at a column's width with 8 pt text: a single map, field or plot.
    pub const COLUMN: Print =
        Print { width_pt: COLUMN_PT, font_pt: DEFAULT_FONT_PT, svg_text: SvgText::Text };

    /// A figure at a page's width with 8 pt text: the demo's figure3, side-by-side panels.
    pub const PAGE: Print = Print { width_pt: PAGE_PT, font_pt: DEFAULT_FONT_PT, svg_text: SvgText::Text };

    /// `width` (a length: `3.5in`, `8.9cm`, `89mm`, `252pt`) and `font_pt` as given, each
    /// falling back to `default`'s; refused outside the ranges above.
    pub fn from_flags(
        width: Option<&str>,
        font_pt: Option<f64>,
        svg_text: SvgText,
        default: Print,
    ) -> Result<Print> {
        let width_pt = match width {
            Some(s) => parse_length(s)?,
            None => default.width_pt,
        };
        let font_pt = font_pt.unwrap_or(default.font_pt);
        let p = Print { width_pt, font_pt, svg_text };
        p.check()?;
        Ok(p)
    }

    /// Why the size cannot be printed, as an input error.
    pub fn check(&self) -> Result<()> {
        let (lo, hi) = WIDTH_RANGE_PT;
        if !(self.width_pt.is_finite() && (lo..=hi).contains(&self.width_pt)) {
            return Err(Error::input(format!(
                "--width: {} pt is outside {} to {} pt (1 to 60 in)",
                navfield_math::numbers::fmt(self.width_pt),
                lo,
                hi
            )));
        }
        let (lo, hi) = FONT_RANGE_PT;
        if !(self.font_pt.is_finite() && (lo..=hi).contains(&self.font_pt)) {
            return Err(Error::input(format!(
                "--font-pt: {} is outside {lo} to {hi} pt",
                navfield_math::numbers::fmt(self.font_pt)
            )));
        }
        Ok(())
    }

    /// The width in inches.
    pub fn width_in(&self) -> f64 {
        self.width_pt / PT_PER_IN
    }

    /// The same size at another width, text unchanged: one panel of a composed figure.
    pub fn at_width(&self, width_pt: f64) -> Print {
        Print { width_pt, ..*self }
    }
}

/// A length with its unit (`in`, `cm`, `mm` or `pt`; a bare number is refused, since no
/// unit is the obvious one), in points.
pub fn parse_length(s: &str) -> Result<f64> {
    let t = s.trim();
    let units = [("in", PT_PER_IN), ("cm", PT_PER_IN / 2.54), ("mm", PT_PER_IN / 25.4), ("pt", 1.0)];
    let bad = || {
        Error::input(format!(
            "--width '{}': expected a length with its unit, e.g. 3.5in, 8.9cm, 89mm or 252pt",
            navfield_math::text::printable(s)
        ))
    };
    let (number, per) =
        units.iter().find_map(|&(u, per)| t.strip_suffix(u).map(|n| (n.trim(), per))).ok_or_else(bad)?;
    let v: f64 = number.parse().map_err(|_| bad())?;
    if !v.is_finite() || v <= 0.0 {
        return Err(bad());
    }
    Ok(v * per)
}
