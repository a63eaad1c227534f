//! The one drawing layer every figure goes through: SVG elements written as text, and a
//! `Figure` (a size and its elements) that becomes SVG, PNG (rasterized by resvg) or PDF
//! (svg2pdf). Maps are raster images embedded at their computed resolution, pixel for pixel;
//! everything else (text, axes, outlines, paths, markers, colour bars) is vector.

use std::fmt::Write as _;

use image::{Rgb, RgbImage};

use super::print::Print;

/// `c` as an SVG colour.
pub fn colour(c: Rgb<u8>) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0[0], c.0[1], c.0[2])
}

/// A coordinate or length: four decimals (1e-4 px is far below what any renderer resolves),
/// without trailing zeros.
pub fn num(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

/// `s` with XML's special characters escaped, for text content and attribute values.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Where a text's `x` lies on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// At the text's start: the text runs right from `x`.
    Start,
    /// At the text's middle: the text is centred on `x`.
    Middle,
    /// At the text's end: the text runs left from `x`.
    End,
}

/// SVG elements, appended in drawing order.
#[derive(Clone, Debug, Default)]
pub struct Svg {
    body: String,
}

impl Svg {
    /// A drawing with no elements yet.
    pub fn new() -> Svg {
        Svg::default()
    }

    /// The elements drawn so far, as SVG text without an enclosing `<svg>` element, for
    /// another drawing to embed (`push_raw`).
    pub fn body(&self) -> &str {
        &self.body
    }

    /// Appends raw elements (another layer's body, already valid SVG).
    pub fn push_raw(&mut self, elements: &str) {
        self.body.push_str(elements);
    }

    /// A filled rectangle, optionally outlined with a stroke `stroke.1` wide.
    pub fn rect(
        &mut self,
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Rgb<u8>>,
        stroke: Option<(Rgb<u8>, f64)>,
    ) {
        let fill = fill.map_or("none".into(), colour);
        let stroke = stroke.map_or(String::new(), |(c, width)| {
            format!(" stroke=\"{}\" stroke-width=\"{}\"", colour(c), num(width))
        });
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"{stroke}/>",
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0))
        );
    }

    /// A circle, filled and outlined.
    pub fn circle(&mut self, at: (f64, f64), r: f64, fill: Rgb<u8>, stroke: Option<(Rgb<u8>, f64)>) {
        let stroke = stroke.map_or(String::new(), |(c, width)| {
            format!(" stroke=\"{}\" stroke-width=\"{}\"", colour(c), num(width))
        });
        let _ = writeln!(
            self.body,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"{stroke}/>",
            num(at.0),
            num(at.1),
            num(r),
            colour(fill)
        );
    }

    /// A closed polygon, filled and outlined.
    pub fn polygon(&mut self, points: &[(f64, f64)], fill: Rgb<u8>, stroke: Option<(Rgb<u8>, f64)>) {
        let stroke = stroke.map_or(String::new(), |(c, width)| {
            format!(" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"", colour(c), num(width))
        });
        let pts: Vec<String> = points.iter().map(|p| format!("{},{}", num(p.0), num(p.1))).collect();
        let _ =
            writeln!(self.body, "<polygon points=\"{}\" fill=\"{}\"{stroke}/>", pts.join(" "), colour(fill));
    }

    /// Polylines (each a run of points) stroked `width` wide with round joins and caps.
    pub fn polylines(&mut self, runs: &[Vec<(f64, f64)>], width: f64, c: Rgb<u8>) {
        let mut d = String::new();
        for run in runs.iter().filter(|r| r.len() >= 2) {
            for (k, p) in run.iter().enumerate() {
                let _ = write!(d, "{}{} {}", if k == 0 { "M" } else { " L" }, num(p.0), num(p.1));
            }
            d.push(' ');
        }
        if d.is_empty() {
            return;
        }
        let _ = writeln!(
            self.body,
            "<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"/>",
            d.trim_end(),
            colour(c),
            num(width)
        );
    }

    /// Text of font `size` with its baseline at `y`.
    pub fn text(&mut self, x: f64, y: f64, size: f64, anchor: Anchor, c: Rgb<u8>, s: &str) {
        let anchor = match anchor {
            Anchor::Start => "",
            Anchor::Middle => " text-anchor=\"middle\"",
            Anchor::End => " text-anchor=\"end\"",
        };
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\"{anchor} fill=\"{}\">{}</text>",
            num(x),
            num(y),
            num(size),
            colour(c),
            escape(s)
        );
    }

    /// Text of several lines (one text wrapped, `line_height` apart) as one `<text>` of
    /// `<tspan>`s, the first baseline at `y`: a reader or an editor keeps it one text.
    pub fn text_lines(
        &mut self,
        (x, y): (f64, f64),
        size: f64,
        line_height: f64,
        c: Rgb<u8>,
        lines: &[String],
    ) {
        let mut spans = String::new();
        for (k, line) in lines.iter().enumerate() {
            let dy = if k == 0 { 0.0 } else { line_height };
            let _ = write!(spans, "<tspan x=\"{}\" dy=\"{}\">{}</tspan>", num(x), num(dy), escape(line));
        }
        let _ = writeln!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{}\">{spans}</text>",
            num(x),
            num(y),
            num(size),
            colour(c)
        );
    }

    /// `img` at `(x, y)`, one image pixel per figure pixel, never smoothed.
    pub fn image(&mut self, x: f64, y: f64, img: &RgbImage) {
        self.image_scaled(x, y, f64::from(img.width()), f64::from(img.height()), img);
    }

    /// `img` stretched over `w x h` without smoothing: a colour bar's strip.
    pub fn image_scaled(&mut self, x: f64, y: f64, w: f64, h: f64, img: &RgbImage) {
        use base64::Engine;
        let mut png = Vec::new();
        let encoded = image::codecs::png::PngEncoder::new(&mut png);
        if image::ImageEncoder::write_image(
            encoded,
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .is_err()
        {
            return;
        }
        let _ = writeln!(
            self.body,
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" image-rendering=\"optimizeSpeed\" style=\"image-rendering:pixelated\" href=\"data:image/png;base64,{}\"/>",
            num(x),
            num(y),
            num(w),
            num(h),
            base64::engine::general_purpose::STANDARD.encode(&png)
        );
    }

    /// `inner` drawn in a viewport at `(x, y)` of `w x h`, clipped to it.
    pub fn viewport(&mut self, x: f64, y: f64, w: f64, h: f64, inner: &Svg) {
        let _ = writeln!(
            self.body,
            "<svg x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" overflow=\"hidden\">\n{}</svg>",
            num(x),
            num(y),
            num(w),
            num(h),
            num(w),
            num(h),
            inner.body
        );
    }

    /// `inner` scaled by `scale` about its origin, then moved by `(dx, dy)`.
    pub fn scaled(&mut self, dx: f64, dy: f64, scale: f64, inner: &Svg) {
        let _ = writeln!(
            self.body,
            "<g transform=\"translate({} {}) scale({})\">\n{}</g>",
            num(dx),
            num(dy),
            // A scale is a ratio of text sizes: more digits than a coordinate's.
            format!("{scale:.6}").trim_end_matches('0').trim_end_matches('.'),
            inner.body
        );
    }

    /// `inner` moved by `(dx, dy)`.
    pub fn translated(&mut self, dx: f64, dy: f64, inner: &Svg) {
        let _ =
            writeln!(self.body, "<g transform=\"translate({} {})\">\n{}</g>", num(dx), num(dy), inner.body);
    }
}

/// A whole figure: its size in pixels and what is drawn on it, on white.
#[derive(Clone, Debug)]
pub struct Figure {
    /// The width in pixels: SVG user units, PNG pixels, 1/96 inch in a PDF.
    pub width: u32,
    /// The height in pixels, as `width`.
    pub height: u32,
    /// Its elements, in the figure's pixel coordinates, (0, 0) at the top left.
    pub drawing: Svg,
}

impl Figure {
    /// The figure as a standalone SVG document, DejaVu Sans for its text.
    pub fn svg(&self) -> String {
        let (w, h) = (self.width.max(1), self.height.max(1));
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{}</svg>\n",
            self.drawing.body
        )
    }

    /// The figure as a standalone SVG document printed at `print`'s width: `width` and
    /// `height` in points, the drawing's units in the `viewBox` as in `svg`.
    pub fn svg_printed(&self, print: &Print) -> String {
        let (w, h) = (self.width.max(1), self.height.max(1));
        let (wp, hp) = self.printed_size(print);
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}pt\" height=\"{}pt\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{}</svg>\n",
            num(wp),
            num(hp),
            self.drawing.body
        )
    }

    /// Its width and height in points when printed at `print`'s width.
    pub fn printed_size(&self, print: &Print) -> (f64, f64) {
        let scale = print.width_pt / f64::from(self.width.max(1));
        (print.width_pt, f64::from(self.height.max(1)) * scale)
    }
}
