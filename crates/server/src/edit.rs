//! A world in the form the page edits: the world format's tables as JSON, each obstacle by
//! its centre, semi-axes and rotation (an obstacle written as `A` and `r` is turned into the
//! same ellipsoid in that form), so that dragging a handle changes one number.

use navfield_files::{Error, Result};
use navfield_math::World;
use navfield_math::world::ObstacleSpec;

/// The world's spec as JSON, obstacles by geometry.
pub fn edit_form(world: &World) -> Result<serde_json::Value> {
    let mut spec = world.spec().clone();
    for (o, written) in world.obstacles.iter().zip(spec.obstacles.iter_mut()) {
        if written.semi_axes.is_none() {
            *written = by_geometry(o, world.dim);
        }
    }
    serde_json::to_value(&spec).map_err(|e| Error::internal(format!("a world as JSON: {e}")))
}

/// The obstacle `(x - c)^T (A / r^2) (x - c) <= 1` by semi-axes `1 / sqrt(eigenvalue)` of
/// `A / r^2` and, in 2-D, the angle of the first one's axis; in 3-D the axes' directions as
/// the rows of a rotation (right-handed).
fn by_geometry(o: &navfield_math::world::Obstacle, dim: usize) -> ObstacleSpec {
    let shape = &o.a / (o.r * o.r);
    let eig = shape.symmetric_eigen();
    let semi_axes: Vec<f64> = eig.eigenvalues.iter().map(|l| 1.0 / l.sqrt()).collect();
    let v = &eig.eigenvectors;
    let mut spec = ObstacleSpec {
        center: o.center.as_slice().to_vec(),
        semi_axes: Some(semi_axes),
        ..Default::default()
    };
    if dim == 2 {
        spec.rotation_deg = Some(v[(1, 0)].atan2(v[(0, 0)]).to_degrees());
    } else {
        let mut rows: Vec<Vec<f64>> = (0..3).map(|k| (0..3).map(|i| v[(i, k)]).collect()).collect();
        if v.determinant() < 0.0 {
            rows[2].iter_mut().for_each(|x| *x = -*x);
        }
        spec.rotation = Some(rows);
    }
    spec
}
