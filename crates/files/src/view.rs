//! Where a picture lies over a world: its resolution, its box, and for 3-D worlds the slice.
//! One rule for the command line (`--res`, `--box`, `--slice`) and the Python bindings.

use crate::error::{Error, Result};
use navfield_engine::Grid;
use navfield_math::world::World;

/// The most pixels per side of a picture: the engine's for every grid.
pub use navfield_engine::grid::MAX_RES;

/// The message for a resolution outside `1..=MAX_RES` per side; `what` is as the user wrote it.
pub fn bad_res(what: &str) -> String {
    format!("'{what}' is not a resolution: expected N or WxH with 1 <= N <= {MAX_RES}")
}

fn axis(c: char) -> Option<usize> {
    match c {
        'x' => Some(0),
        'y' => Some(1),
        'z' => Some(2),
        _ => None,
    }
}

/// Parses a slice `xy@0,0,2`: two axes and a point.
fn parse_slice(s: &str) -> Result<((usize, usize), [f64; 3])> {
    let bad = || Error::input(format!("--slice '{s}': expected two axes and a point, e.g. xy@0,0,2"));
    let (ax, point) = s.split_once('@').ok_or_else(bad)?;
    let mut chars = ax.chars();
    let (Some(a), Some(b), None) = (chars.next().and_then(axis), chars.next().and_then(axis), chars.next())
    else {
        return Err(bad());
    };
    if a == b {
        return Err(bad());
    }
    let p: Vec<f64> = point
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad())?;
    if p.len() != 3 || p.iter().any(|v| !v.is_finite()) {
        return Err(bad());
    }
    Ok(((a, b), [p[0], p[1], p[2]]))
}

/// The grid of `res` = (width, height) pixels over `bbox` = [umin, umax, vmin, vmax] in the
/// picture's two axes (default: the workspace's bounding square), widened about its centre to
/// square pixels. 3-D worlds are cut by `slice` (default: the x-y plane through the target).
pub fn view_grid(
    world: &World,
    res: (u32, u32),
    bbox: Option<[f64; 4]>,
    slice: Option<&str>,
) -> Result<Grid> {
    let (w, h) = res;
    if !((1..=MAX_RES).contains(&w) && (1..=MAX_RES).contains(&h)) {
        return Err(Error::input(bad_res(&format!("{w}x{h}"))));
    }
    let mut origin = [0.0; 3];
    let axes = match (slice, world.dim) {
        (Some(_), 2) => return Err(Error::input("--slice is for 3-D worlds")),
        (None, 2) => (0, 1),
        (None, _) => {
            origin.copy_from_slice(world.target.as_slice());
            (0, 1)
        }
        (Some(s), _) => {
            let (axes, point) = parse_slice(s)?;
            origin = point;
            axes
        }
    };
    if let Some([u0, u1, v0, v1]) = bbox
        && !(u0 < u1 && v0 < v1 && [u0, u1, v0, v1].iter().all(|x| x.is_finite()))
    {
        return Err(Error::input(format!(
            "the box {u0:?},{u1:?},{v0:?},{v1:?} is not XMIN,XMAX,YMIN,YMAX with XMIN < XMAX and YMIN < YMAX"
        )));
    }
    let [u0, u1, v0, v1] = bbox.unwrap_or_else(|| {
        let (r, c) = (world.radius0, &world.center0);
        [c[axes.0] - r, c[axes.0] + r, c[axes.1] - r, c[axes.1] + r]
    });
    let g =
        Grid { origin, axes, u_range: (u0, u1), v_range: (v0, v1), width: w, height: h }.with_square_pixels();
    g.check()?;
    Ok(g)
}
