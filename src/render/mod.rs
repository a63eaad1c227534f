//! Pictures: colour maps, the canvas with its overlays, basin maps, field pictures and
//! trajectories, and side-by-side figures.

pub mod basin;
pub mod canvas;
pub mod colormap;
pub mod field;
pub mod formats;

use image::RgbImage;

/// Panels side by side in a grid of `columns`, on white, with a gap between them.
pub fn compose(panels: &[RgbImage], columns: usize) -> RgbImage {
    let gap = 8u32;
    let cell_w = panels.iter().map(|p| p.width()).max().unwrap_or(1);
    let cell_h = panels.iter().map(|p| p.height()).max().unwrap_or(1);
    let rows = panels.len().div_ceil(columns.max(1)) as u32;
    let cols = columns.min(panels.len()).max(1) as u32;
    let mut out = RgbImage::from_pixel(
        cols * cell_w + (cols + 1) * gap,
        rows * cell_h + (rows + 1) * gap,
        image::Rgb([255, 255, 255]),
    );
    for (k, p) in panels.iter().enumerate() {
        let (c, r) = ((k % columns) as u32, (k / columns) as u32);
        image::imageops::overlay(
            &mut out,
            p,
            i64::from(gap + c * (cell_w + gap)),
            i64::from(gap + r * (cell_h + gap)),
        );
    }
    out
}
