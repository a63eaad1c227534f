//! Grids of points over a world: the pixel centres of a picture, the starts of a basin map.
//! A backend rasterises over one, so it lives with the engines.

use navfield_math::consts::MIN_PIXEL_SPACING_ULPS;

use crate::error::{Error, Result};

/// The most pixels per side of any grid: of a picture, a basin map, a seed map.
pub const MAX_RES: u32 = 8192;

/// Refuses `res` pixels a side outside `1..=max` for the grids `what` names (with the flag
/// and keyword that set it, as the caller spells them).
pub fn check_res(res: u32, max: u32, what: &str) -> Result<()> {
    if (1..=max).contains(&res) {
        Ok(())
    } else {
        Err(Error::Input(format!("{what} must be 1 to {max} pixels a side, found {res}")))
    }
}

/// `width x height` pixel centres on the plane through `origin` spanned by coordinate axes
/// `axes.0` (columns, left to right) and `axes.1` (rows, top to bottom: row 0 is the largest
/// value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// A point of the plane, padded to 3-D: its coordinates off the two axes fix the slice
    /// (those on them are overwritten).
    pub origin: [f64; 3],
    /// The coordinate indices (0, 1 or 2, different) along columns and along rows.
    pub axes: (usize, usize),
    /// `(min, max)` of the box along `axes.0`, in world coordinates; the pixel centres lie
    /// half a pixel inside it.
    pub u_range: (f64, f64),
    /// `(min, max)` along `axes.1`; row 0 is nearest `max`.
    pub v_range: (f64, f64),
    /// Pixels per row, at least 1.
    pub width: u32,
    /// Rows, at least 1.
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

    /// Fails with `Error::Input` for a grid no backend should rasterise: a box that is empty
    /// or not finite, a zero resolution, pixels closer than `MIN_PIXEL_SPACING_ULPS` ulps of
    /// the box's coordinates (the picture would show rounding), or two equal axes or one
    /// beyond 2.
    pub fn check(&self) -> Result<()> {
        let (u0, u1) = self.u_range;
        let (v0, v1) = self.v_range;
        if !(u0.is_finite() && u1.is_finite() && v0.is_finite() && v1.is_finite() && u0 < u1 && v0 < v1) {
            return Err(Error::Input(format!("the box {u0:?},{u1:?},{v0:?},{v1:?} is empty or not finite")));
        }
        if self.width == 0 || self.height == 0 {
            return Err(Error::Input("the resolution must be at least 1x1".into()));
        }
        for (lo, hi, pixels) in [(u0, u1, self.width), (v0, v1, self.height)] {
            let span = hi - lo;
            if !span.is_finite() {
                return Err(Error::Input(format!("the box {u0:?},{u1:?},{v0:?},{v1:?} is too wide for f64")));
            }
            let magnitude = lo.abs().max(hi.abs());
            let ulp = magnitude.next_up() - magnitude;
            let spacing = span / f64::from(pixels);
            if spacing < MIN_PIXEL_SPACING_ULPS * ulp {
                return Err(Error::Input(format!(
                    "the box {u0:?},{u1:?},{v0:?},{v1:?} is too narrow for {}x{} pixels: a pixel spacing of \
                     {spacing:.3e} is below {MIN_PIXEL_SPACING_ULPS} ulps ({ulp:.3e} each) of its coordinates",
                    self.width, self.height
                )));
            }
        }
        if self.axes.0 == self.axes.1 || self.axes.0 > 2 || self.axes.1 > 2 {
            return Err(Error::Input("a grid needs two different axes".into()));
        }
        Ok(())
    }

    /// The number of pixels, `width * height`.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True for a zero-pixel grid, which `check` refuses.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The centre of pixel `i` (row-major from the top-left).
    pub fn pixel_centre(&self, i: usize) -> [f64; 3] {
        let (col, row) = ((i % self.width as usize) as f64, (i / self.width as usize) as f64);
        self.centre_at(col, row)
    }

    /// The centre of pixel `(col, row)`, by the same rule for a column or row just outside
    /// the grid (-1, or `width` and `height`).
    pub fn centre_at(&self, col: f64, row: f64) -> [f64; 3] {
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

    /// The same grid with its box widened about its centre along one axis so that pixels
    /// are square: a non-square resolution or box never stretches the world in a picture.
    pub fn with_square_pixels(self) -> Grid {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let (du, dv) = ((self.u_range.1 - self.u_range.0) / w, (self.v_range.1 - self.v_range.0) / h);
        let widen = |(lo, hi): (f64, f64), half: f64| {
            let mid = 0.5 * (lo + hi);
            (mid - half, mid + half)
        };
        let mut g = self;
        if du < dv {
            g.u_range = widen(g.u_range, 0.5 * dv * w);
        } else if dv < du {
            g.v_range = widen(g.v_range, 0.5 * du * h);
        }
        g
    }
}
