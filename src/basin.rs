//! Grids of points over a world: pixel centres of a picture, starts of a basin map.

use crate::error::{Error, Result};

/// `width x height` pixel centres on the plane through `origin` spanned by coordinate axes
/// `axes.0` (columns, left to right) and `axes.1` (rows, top to bottom: row 0 is the largest
/// value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub origin: [f64; 3],
    pub axes: (usize, usize),
    pub u_range: (f64, f64),
    pub v_range: (f64, f64),
    pub width: u32,
    pub height: u32,
}

impl Grid {
    /// A grid over the box `[xmin, xmax] x [ymin, ymax]` of the x-y plane.
    pub fn planar(xmin: f64, xmax: f64, ymin: f64, ymax: f64, width: u32, height: u32) -> Result<Grid> {
        let g = Grid {
            origin: [0.0; 3],
            axes: (0, 1),
            u_range: (xmin, xmax),
            v_range: (ymin, ymax),
            width,
            height,
        };
        g.check()?;
        Ok(g)
    }

    pub fn check(&self) -> Result<()> {
        let (u0, u1) = self.u_range;
        let (v0, v1) = self.v_range;
        if !(u0.is_finite() && u1.is_finite() && v0.is_finite() && v1.is_finite() && u0 < u1 && v0 < v1) {
            return Err(Error::Input(format!("the box {u0},{u1},{v0},{v1} is empty or not finite")));
        }
        if self.width == 0 || self.height == 0 {
            return Err(Error::Input("the resolution must be at least 1x1".into()));
        }
        if self.axes.0 == self.axes.1 || self.axes.0 > 2 || self.axes.1 > 2 {
            return Err(Error::Input("a grid needs two different axes".into()));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The centre of pixel `i` (row-major from the top-left).
    pub fn pixel_centre(&self, i: usize) -> [f64; 3] {
        let (col, row) = ((i % self.width as usize) as f64, (i / self.width as usize) as f64);
        let mut x = self.origin;
        let (u0, u1) = self.u_range;
        let (v0, v1) = self.v_range;
        x[self.axes.0] = u0 + (col + 0.5) * (u1 - u0) / self.width as f64;
        x[self.axes.1] = v1 - (row + 0.5) * (v1 - v0) / self.height as f64;
        x
    }

    /// Every pixel centre, row-major.
    pub fn points(&self) -> Vec<[f64; 3]> {
        (0..self.len()).map(|i| self.pixel_centre(i)).collect()
    }
}
