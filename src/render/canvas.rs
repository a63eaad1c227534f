//! A picture of a world on a grid: pixel-centre masks of the workspace and obstacles, world
//! to pixel coordinates, markers, lines and text in an embedded font (no system fonts).

use ab_glyph::{FontRef, PxScale};
use image::{Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_line_segment_mut, draw_text_mut,
};
use imageproc::rect::Rect;
use nalgebra::DVector;

use super::colormap::{BACKGROUND, EDGE, OBSTACLE};
use crate::basin::Grid;
use crate::world::World;

/// DejaVu Sans, embedded in the binary.
pub fn font() -> FontRef<'static> {
    FontRef::try_from_slice(dejavu::sans::regular()).expect("DejaVu Sans parses")
}

/// Font size for labels on a picture `height` pixels high.
pub fn label_size(height: u32) -> f32 {
    (height as f32 / 32.0).clamp(11.0, 48.0)
}

/// The width the legend space needs for `title` and a swatch and label per entry of `labels`,
/// measured in the embedded font at `size`, so that no text is cut.
pub fn legend_width<'a>(size: f32, title: &str, labels: impl IntoIterator<Item = &'a str>) -> u32 {
    let widest =
        labels.into_iter().map(|l| 1.4 * size + text_width(size, l)).fold(text_width(size, title), f32::max);
    (widest + 1.8 * size).ceil() as u32
}

/// The width of `s` in the embedded font at `size`, in pixels.
pub fn text_width(size: f32, s: &str) -> f32 {
    imageproc::drawing::text_size(PxScale::from(size), &font(), s).0 as f32
}

/// The height a legend of a title and `entries` rows takes at font `size` (as `legend` lays it out).
pub fn legend_height(size: f32, entries: usize) -> u32 {
    (size * 0.8 + size * 1.6 + entries as f32 * size * 1.45 + size * 0.5).ceil() as u32
}

/// What lies under each pixel centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    Outside,
    Obstacle(u16),
    Free,
}

/// The top-left `size` of an image as a drawing surface of that size: imageproc skips
/// pixels outside it.
struct MapView<'a> {
    img: &'a mut RgbImage,
    size: (u32, u32),
}

impl imageproc::drawing::Canvas for MapView<'_> {
    type Pixel = Rgb<u8>;

    fn dimensions(&self) -> (u32, u32) {
        self.size
    }

    fn get_pixel(&self, x: u32, y: u32) -> Rgb<u8> {
        *self.img.get_pixel(x, y)
    }

    fn draw_pixel(&mut self, x: u32, y: u32, colour: Rgb<u8>) {
        self.img.put_pixel(x, y, colour);
    }
}

pub struct Canvas {
    pub img: RgbImage,
    pub grid: Grid,
    pub regions: Vec<Region>,
    font: FontRef<'static>,
}

impl Canvas {
    /// A `grid.width x grid.height` map with `extra_width` pixels of legend space on the right.
    /// The image is at least `min_height` high, so a legend taller than the map fits.
    pub fn new(world: &World, grid: &Grid, extra_width: u32, min_height: u32) -> Canvas {
        let regions = (0..grid.len())
            .map(|i| {
                let p = grid.pixel_centre(i);
                let x = DVector::from_column_slice(&p[..world.dim]);
                if world.beta0(&x) <= 0.0 {
                    Region::Outside
                } else if let Some(o) = world.obstacles.iter().position(|o| o.beta(&x) <= 0.0) {
                    Region::Obstacle(o as u16)
                } else {
                    Region::Free
                }
            })
            .collect();
        let img = RgbImage::from_pixel(grid.width + extra_width, grid.height.max(min_height), BACKGROUND);
        Canvas { img, grid: *grid, regions, font: font() }
    }

    pub fn width(&self) -> u32 {
        self.grid.width
    }

    pub fn height(&self) -> u32 {
        self.grid.height
    }

    /// A length in pixels that scales with the picture.
    pub fn unit(&self) -> f32 {
        (self.grid.width.min(self.grid.height) as f32 / 400.0).max(1.0)
    }

    /// Pixel coordinates (continuous, 0 at the left/top edge) of a world point. In f64: on a
    /// narrow box, points far from the view lie ~1e9 pixels or more away, and the clipping
    /// of a line toward them must still land on the right pixel.
    pub fn to_px(&self, x: &[f64; 3]) -> (f64, f64) {
        let g = &self.grid;
        let u = (x[g.axes.0] - g.u_range.0) / (g.u_range.1 - g.u_range.0) * f64::from(g.width);
        let v = (g.v_range.1 - x[g.axes.1]) / (g.v_range.1 - g.v_range.0) * f64::from(g.height);
        (u, v)
    }

    /// Paints every free pixel with `colour(i)`, obstacles filled, outside white, and the
    /// edges of both in black.
    pub fn paint(&mut self, colour: impl Fn(usize) -> Rgb<u8>) {
        let w = self.grid.width as usize;
        for i in 0..self.grid.len() {
            let c = match self.regions[i] {
                Region::Outside => BACKGROUND,
                Region::Obstacle(_) => OBSTACLE,
                Region::Free => colour(i),
            };
            self.img.put_pixel((i % w) as u32, (i / w) as u32, c);
        }
        self.draw_edges();
    }

    /// Black where the region changes between neighbouring pixels, a little thicker on
    /// large pictures.
    fn draw_edges(&mut self) {
        let (w, h) = (self.grid.width as usize, self.grid.height as usize);
        let reach = (self.unit() / 1.5).round().max(1.0) as usize;
        let mut edge = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let r = self.regions[y * w + x];
                if x + 1 < w && self.regions[y * w + x + 1] != r
                    || y + 1 < h && self.regions[(y + 1) * w + x] != r
                {
                    for dy in 0..reach.min(h - y) {
                        for dx in 0..reach.min(w - x) {
                            edge[(y + dy) * w + x + dx] = true;
                        }
                    }
                }
            }
        }
        for (i, _) in edge.iter().enumerate().filter(|(_, e)| **e) {
            self.img.put_pixel((i % w) as u32, (i / w) as u32, EDGE);
        }
    }

    /// The map part of the image, left of the legend: overlays in world coordinates are
    /// drawn on it, so they are clipped to the map and never spill into the legend.
    fn map_view(&mut self) -> MapView<'_> {
        MapView { size: (self.grid.width, self.grid.height), img: &mut self.img }
    }

    /// Whether a marker reaching `reach` pixels from its centre `at` touches the map. Markers
    /// wholly off it are skipped, so the drawing code only ever sees coordinates within a
    /// marker's size of the map.
    fn touches_map(&self, at: (f64, f64), reach: f64) -> bool {
        let (w, h) = (f64::from(self.grid.width), f64::from(self.grid.height));
        at.0 + reach >= 0.0 && at.0 - reach <= w && at.1 + reach >= 0.0 && at.1 - reach <= h
    }

    pub fn disc(&mut self, at: (f64, f64), radius: f32, fill: Rgb<u8>, outline: Rgb<u8>) {
        let outer = (radius + self.unit()).round() as i32;
        if !self.touches_map(at, f64::from(outer) + 1.0) {
            return;
        }
        let c = (at.0.round() as i32, at.1.round() as i32);
        let mut map = self.map_view();
        draw_filled_circle_mut(&mut map, c, outer, outline);
        draw_filled_circle_mut(&mut map, c, radius.round() as i32, fill);
    }

    pub fn square(&mut self, at: (f64, f64), half: f32, fill: Rgb<u8>, outline: Rgb<u8>) {
        let o = half + self.unit();
        if !self.touches_map(at, f64::from(o) + 1.0) {
            return;
        }
        let rect = |h: f32| {
            let h = f64::from(h);
            Rect::at((at.0 - h).round() as i32, (at.1 - h).round() as i32)
                .of_size((2.0 * h).round().max(1.0) as u32, (2.0 * h).round().max(1.0) as u32)
        };
        let mut map = self.map_view();
        draw_filled_rect_mut(&mut map, rect(o), outline);
        draw_filled_rect_mut(&mut map, rect(half), fill);
    }

    /// A line `width` pixels wide, clipped to the map first: a segment toward a point far
    /// off the map is drawn as its visible part, not walked pixel by pixel.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f32, colour: Rgb<u8>) {
        // The parallel strokes lie within width / 2 of the segment: clip to the map grown by
        // a full width so every visible stroke pixel is kept.
        let margin = f64::from(width) + 1.0;
        let (w, h) = (f64::from(self.grid.width), f64::from(self.grid.height));
        let Some((a, b)) = clip_segment(a, b, (-margin, -margin), (w + margin, h + margin)) else {
            return;
        };
        let (a, b) = ((a.0 as f32, a.1 as f32), (b.0 as f32, b.1 as f32));
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt().max(1e-6);
        let (nx, ny) = (-dy / len, dx / len);
        let n = width.round().max(1.0) as i32;
        let mut map = self.map_view();
        for k in 0..n {
            let off = k as f32 - (n - 1) as f32 / 2.0;
            draw_line_segment_mut(
                &mut map,
                (a.0 + nx * off, a.1 + ny * off),
                (b.0 + nx * off, b.1 + ny * off),
                colour,
            );
        }
    }

    /// A filled rectangle in image coordinates, clipped to the image.
    pub fn fill_rect(&mut self, x: i32, y: i32, width: u32, height: u32, colour: Rgb<u8>) {
        if width > 0 && height > 0 {
            draw_filled_rect_mut(&mut self.img, Rect::at(x, y).of_size(width, height), colour);
        }
    }

    pub fn text(&mut self, x: i32, y: i32, size: f32, colour: Rgb<u8>, s: &str) {
        draw_text_mut(&mut self.img, colour, x, y, PxScale::from(size), &self.font, s);
    }

    /// Font size for labels on this picture.
    pub fn font_size(&self) -> f32 {
        label_size(self.grid.height)
    }

    /// A legend in the space right of the map: a swatch and a label per entry.
    pub fn legend(&mut self, title: &str, entries: &[(Rgb<u8>, String)]) {
        let size = self.font_size();
        let x0 = self.grid.width as i32 + (size * 0.8) as i32;
        let mut y = (size * 0.8) as i32;
        self.text(x0, y, size, EDGE, title);
        y += (size * 1.6) as i32;
        for (colour, label) in entries {
            let s = size.round() as u32;
            self.fill_rect(x0, y, s, s, EDGE);
            self.fill_rect(x0 + 1, y + 1, s.saturating_sub(2), s.saturating_sub(2), *colour);
            self.text(x0 + (size * 1.4) as i32, y - (size * 0.1) as i32, size, EDGE, label);
            y += (size * 1.45) as i32;
        }
    }
}

/// The part of the segment `a`-`b` inside the box `lo`..`hi` (Liang–Barsky), or `None` when
/// it misses the box or an end is not finite.
pub fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - lo.0), (dx, hi.0 - a.0), (-dy, a.1 - lo.1), (dy, hi.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    // An end inside the box stays exactly where it was.
    let start = if t0 == 0.0 { a } else { (a.0 + t0 * dx, a.1 + t0 * dy) };
    let end = if t1 == 1.0 { b } else { (a.0 + t1 * dx, a.1 + t1 * dy) };
    Some((start, end))
}
