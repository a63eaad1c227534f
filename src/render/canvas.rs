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

/// What lies under each pixel centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    Outside,
    Obstacle(u16),
    Free,
}

pub struct Canvas {
    pub img: RgbImage,
    pub grid: Grid,
    pub regions: Vec<Region>,
    font: FontRef<'static>,
}

impl Canvas {
    /// A `grid.width x grid.height` map with `extra_width` pixels of legend space on the right.
    pub fn new(world: &World, grid: &Grid, extra_width: u32) -> Canvas {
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
        let img = RgbImage::from_pixel(grid.width + extra_width, grid.height, BACKGROUND);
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

    /// Pixel coordinates (continuous, 0 at the left/top edge) of a world point.
    pub fn to_px(&self, x: &[f64; 3]) -> (f32, f32) {
        let g = &self.grid;
        let u = (x[g.axes.0] - g.u_range.0) / (g.u_range.1 - g.u_range.0) * f64::from(g.width);
        let v = (g.v_range.1 - x[g.axes.1]) / (g.v_range.1 - g.v_range.0) * f64::from(g.height);
        (u as f32, v as f32)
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

    pub fn disc(&mut self, at: (f32, f32), radius: f32, fill: Rgb<u8>, outline: Rgb<u8>) {
        let c = (at.0.round() as i32, at.1.round() as i32);
        let outer = (radius + self.unit()).round() as i32;
        draw_filled_circle_mut(&mut self.img, c, outer, outline);
        draw_filled_circle_mut(&mut self.img, c, radius.round() as i32, fill);
    }

    pub fn square(&mut self, at: (f32, f32), half: f32, fill: Rgb<u8>, outline: Rgb<u8>) {
        let o = half + self.unit();
        let rect = |h: f32| {
            Rect::at((at.0 - h).round() as i32, (at.1 - h).round() as i32)
                .of_size((2.0 * h).round().max(1.0) as u32, (2.0 * h).round().max(1.0) as u32)
        };
        draw_filled_rect_mut(&mut self.img, rect(o), outline);
        draw_filled_rect_mut(&mut self.img, rect(half), fill);
    }

    /// A line `width` pixels wide.
    pub fn line(&mut self, a: (f32, f32), b: (f32, f32), width: f32, colour: Rgb<u8>) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt().max(1e-6);
        let (nx, ny) = (-dy / len, dx / len);
        let n = width.round().max(1.0) as i32;
        for k in 0..n {
            let off = k as f32 - (n - 1) as f32 / 2.0;
            draw_line_segment_mut(
                &mut self.img,
                (a.0 + nx * off, a.1 + ny * off),
                (b.0 + nx * off, b.1 + ny * off),
                colour,
            );
        }
    }

    pub fn text(&mut self, x: i32, y: i32, size: f32, colour: Rgb<u8>, s: &str) {
        draw_text_mut(&mut self.img, colour, x, y, PxScale::from(size), &self.font, s);
    }

    /// Font size for labels on this picture.
    pub fn font_size(&self) -> f32 {
        (self.grid.height as f32 / 32.0).clamp(11.0, 48.0)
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
            draw_filled_rect_mut(&mut self.img, Rect::at(x0, y).of_size(s, s), EDGE);
            draw_filled_rect_mut(&mut self.img, Rect::at(x0 + 1, y + 1).of_size(s - 2, s - 2), *colour);
            self.text(x0 + (size * 1.4) as i32, y - (size * 0.1) as i32, size, EDGE, label);
            y += (size * 1.45) as i32;
        }
    }
}
