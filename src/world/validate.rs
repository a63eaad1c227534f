//! From a spec to a `World`: every rule of DESIGN.md §2, each with its own error.

use nalgebra::{DMatrix, DVector};

use super::{Obstacle, World, WorldError, WorldSpec};
use crate::geometry::{contact_value, max_distance_from, symmetric_eigenvalues};

type R<T> = Result<T, WorldError>;

pub(super) fn validate(spec: WorldSpec) -> R<World> {
    let dim = spec.workspace.center.len();
    if dim != 2 && dim != 3 {
        return Err(WorldError::BadDimension { what: "workspace.center".into(), found: dim });
    }
    let center0 = vector("workspace.center", &spec.workspace.center, dim)?;
    let radius0 = positive("workspace.radius", spec.workspace.radius)?;
    let target = vector("potential.target", &spec.potential.target, dim)?;
    let q = match &spec.potential.q {
        Some(rows) => spd("potential.Q", rows, dim)?,
        None => DMatrix::identity(dim, dim),
    };

    let obstacles =
        spec.obstacles.iter().enumerate().map(|(i, o)| obstacle(i, o, dim)).collect::<R<Vec<_>>>()?;

    for (i, o) in obstacles.iter().enumerate() {
        let reach = max_distance_from(&o.ellipsoid(), &center0);
        if reach.is_nan() || reach >= radius0 {
            return Err(WorldError::OutsideWorkspace { index: i, reach, radius: radius0 });
        }
    }
    for i in 0..obstacles.len() {
        for j in i + 1..obstacles.len() {
            let contact = contact_value(&obstacles[i].ellipsoid(), &obstacles[j].ellipsoid());
            if contact.is_nan() || contact <= 1.0 {
                return Err(WorldError::Overlap { first: i, second: j, contact });
            }
        }
    }

    if let Some(run) = &spec.run {
        run_table(run, dim)?;
    }

    let world = World { spec, dim, center0, radius0, target, q, obstacles };
    if let Some(reason) = world.not_free_reason(&world.target) {
        return Err(WorldError::TargetNotFree { reason });
    }
    Ok(world)
}

fn finite(what: &str, v: f64) -> R<f64> {
    if v.is_finite() { Ok(v) } else { Err(WorldError::NonFinite { what: what.into(), value: v }) }
}

fn positive(what: &str, v: f64) -> R<f64> {
    finite(what, v)?;
    if v > 0.0 { Ok(v) } else { Err(WorldError::NotPositive { what: what.into(), value: v }) }
}

fn vector(what: &str, v: &[f64], dim: usize) -> R<DVector<f64>> {
    if v.len() != dim {
        return Err(WorldError::DimensionMismatch { what: what.into(), expected: dim, found: v.len() });
    }
    for &x in v {
        finite(what, x)?;
    }
    Ok(DVector::from_column_slice(v))
}

fn matrix(what: &str, rows: &[Vec<f64>], dim: usize) -> R<DMatrix<f64>> {
    if rows.len() != dim {
        return Err(WorldError::DimensionMismatch {
            what: format!("{what} (rows)"),
            expected: dim,
            found: rows.len(),
        });
    }
    for row in rows {
        vector(what, row, dim)?;
    }
    Ok(DMatrix::from_fn(dim, dim, |i, j| rows[i][j]))
}

/// A symmetric positive definite matrix. Symmetry is exact up to rounding of the written
/// digits, relative to the largest entry.
fn spd(what: &str, rows: &[Vec<f64>], dim: usize) -> R<DMatrix<f64>> {
    let m = matrix(what, rows, dim)?;
    let scale = m.amax();
    for i in 0..dim {
        for j in 0..i {
            if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * scale {
                return Err(WorldError::NotSymmetric { what: what.into() });
            }
        }
    }
    let sym = (&m + m.transpose()) * 0.5;
    let min_eigenvalue = symmetric_eigenvalues(&sym)[0];
    if min_eigenvalue.is_nan() || min_eigenvalue <= 0.0 || sym.clone().cholesky().is_none() {
        return Err(WorldError::NotPositiveDefinite { what: what.into(), min_eigenvalue });
    }
    Ok(sym)
}

/// One obstacle from its spec; `i` is its index, for messages.
pub(crate) fn obstacle(i: usize, o: &super::ObstacleSpec, dim: usize) -> R<Obstacle> {
    let name = |field: &str| format!("obstacle {i}: {field}");
    let center = vector(&name("center"), &o.center, dim)?;
    let by_matrix = o.a.is_some() || o.r.is_some();
    let by_axes = o.semi_axes.is_some() || o.rotation_deg.is_some() || o.rotation.is_some();
    let shape_error =
        |message: &str| WorldError::BadShape { what: format!("obstacle {i}"), message: message.into() };
    match (by_matrix, by_axes) {
        (true, true) => Err(shape_error("give either A and r, or semi_axes and a rotation, not both")),
        (false, false) => Err(shape_error("needs A and r, or semi_axes")),
        (true, false) => {
            let (Some(a), Some(r)) = (&o.a, o.r) else {
                return Err(shape_error("A and r must be given together"));
            };
            let a = spd(&name("A"), a, dim)?;
            let r = positive(&name("r"), r)?;
            Ok(Obstacle { center, a, r })
        }
        (false, true) => {
            let Some(axes) = &o.semi_axes else {
                return Err(shape_error("a rotation needs semi_axes"));
            };
            let axes = vector(&name("semi_axes"), axes, dim)?;
            for &a in axes.iter() {
                positive(&name("semi_axes"), a)?;
            }
            let rot = rotation(i, o, dim)?;
            let r = axes.max();
            // Rows of `rot` are the axis directions: A = sum_k (r / a_k)^2 v_k v_k^T.
            let scale = DMatrix::from_diagonal(&axes.map(|a| (r / a) * (r / a)));
            let a = rot.transpose() * scale * &rot;
            let a = (&a + a.transpose()) * 0.5;
            Ok(Obstacle { center, a, r })
        }
    }
}

fn rotation(i: usize, o: &super::ObstacleSpec, dim: usize) -> R<DMatrix<f64>> {
    let what = format!("obstacle {i}");
    let bad = |message: &str| WorldError::BadShape { what: what.clone(), message: message.into() };
    match dim {
        2 => {
            if o.rotation.is_some() {
                return Err(bad("2-D obstacles take rotation_deg, not a rotation matrix"));
            }
            let deg = finite(&format!("{what}: rotation_deg"), o.rotation_deg.unwrap_or(0.0))?;
            let (s, c) = deg.to_radians().sin_cos();
            Ok(DMatrix::from_row_slice(2, 2, &[c, s, -s, c]))
        }
        _ => {
            if o.rotation_deg.is_some() {
                return Err(bad("3-D obstacles take a rotation matrix, not rotation_deg"));
            }
            let Some(rows) = &o.rotation else { return Ok(DMatrix::identity(3, 3)) };
            let m = matrix(&format!("{what}: rotation"), rows, 3)?;
            let err = (&m * m.transpose() - DMatrix::identity(3, 3)).amax();
            if err > 1e-9 {
                return Err(bad(&format!("rotation rows are not orthonormal (error {err:?})")));
            }
            Ok(m)
        }
    }
}

fn run_table(run: &super::RunSpec, dim: usize) -> R<()> {
    let bad = |what: &str, message: String| WorldError::Run { what: what.into(), message };
    let positive_opt = |what: &str, v: Option<f64>| -> R<()> {
        match v {
            Some(v) if !(v.is_finite() && v > 0.0) => {
                Err(bad(what, format!("must be a positive number, found {v}")))
            }
            _ => Ok(()),
        }
    };
    positive_opt("k", run.k)?;
    positive_opt("eta", run.eta)?;
    if let Some(eps) = run.eps
        && !(eps.is_finite() && eps >= 0.0)
    {
        return Err(bad("eps", format!("must be a non-negative number, found {eps}")));
    }
    positive_opt("tol", run.tol)?;
    if let Some(start) = &run.start
        && (start.len() != dim || start.iter().any(|v| !v.is_finite()))
    {
        return Err(bad("start", format!("must be {dim} finite numbers")));
    }
    Ok(())
}
