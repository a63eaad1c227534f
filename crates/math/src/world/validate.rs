//! From a spec to a `World`: every rule of docs/guide/src/world-format.md, each with its own error.

use nalgebra::{DMatrix, DVector};

use super::{Obstacle, World, WorldError, WorldSpec};
use crate::geometry::{first_overlap, max_distance_from, symmetric_eigenvalues};

type R<T> = Result<T, WorldError>;

/// The rule for numbers that must be neither 0 nor beyond f64's range: normal, positive,
/// finite. A subnormal loses digits in every product, and products of such numbers are what
/// the field evaluates.
const NORMAL: &str = "a normal positive f64 (between 2.2e-308 and 1.8e308)";
const FINITE: &str = "finite";

pub(super) fn validate(spec: WorldSpec) -> R<World> {
    let dim = spec.workspace.center.len();
    if dim != 2 && dim != 3 {
        return Err(WorldError::BadDimension { what: "workspace.center".into(), found: dim });
    }
    let center0 = vector("workspace.center", &spec.workspace.center, dim)?;
    let radius0 = positive("workspace.radius", spec.workspace.radius)?;
    // beta0 = R0^2 - |x - c0|^2, and every point of the workspace ball, must be finite.
    normal("workspace", "R0^2", radius0 * radius0)?;
    finite_derived("workspace", "the largest coordinate of a point in it", center0.amax() + radius0)?;
    let target = vector("potential.target", &spec.potential.target, dim)?;
    let q = match &spec.potential.q {
        Some(rows) => spd("potential.Q", rows, dim)?,
        None => DMatrix::identity(dim, dim),
    };
    let lam = eigenvalues("potential.Q", &q)?;
    // f0 <= lambda_max(Q) |x - x*|^2 and |x - x*| <= |x* - c0| + R0 on the workspace ball.
    let reach = (&target - &center0).norm() + radius0;
    finite_derived("potential", "the largest f0 over the workspace", lam[dim - 1] * reach * reach)?;

    let obstacles =
        spec.obstacles.iter().enumerate().map(|(i, o)| obstacle(i, o, dim)).collect::<R<Vec<_>>>()?;

    for (i, o) in obstacles.iter().enumerate() {
        let mu_max = eigenvalues(&format!("obstacle {i}: A"), &o.a)?[dim - 1];
        let reach = (&o.center - &center0).norm() + radius0;
        finite_derived(
            &format!("obstacle {i}"),
            "the largest beta_i over the workspace",
            0.5 * mu_max * reach * reach,
        )?;
        let reach = max_distance_from(&o.ellipsoid(), &center0);
        if reach.is_nan() || reach >= radius0 {
            return Err(WorldError::OutsideWorkspace { index: i, reach, radius: radius0 });
        }
    }
    let ellipsoids: Vec<_> = obstacles.iter().map(Obstacle::ellipsoid).collect();
    if let Some((first, second, contact)) = first_overlap(&ellipsoids) {
        return Err(WorldError::Overlap { first, second, contact });
    }

    let world = World { spec, dim, center0, radius0, target, q, obstacles };
    if let Some(reason) = world.not_free_reason(&world.target) {
        return Err(WorldError::TargetNotFree { reason });
    }
    if let Some(run) = &world.spec.run {
        run_table(run, &world)?;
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

/// A quantity navfield derives from the written numbers, which must be normal and positive.
fn normal(what: &str, quantity: &str, v: f64) -> R<f64> {
    if v.is_normal() && v > 0.0 {
        Ok(v)
    } else {
        Err(WorldError::Extreme { what: what.into(), quantity: quantity.into(), value: v, rule: NORMAL })
    }
}

/// A derived quantity that must be finite.
fn finite_derived(what: &str, quantity: &str, v: f64) -> R<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(WorldError::Extreme { what: what.into(), quantity: quantity.into(), value: v, rule: FINITE })
    }
}

/// The eigenvalues of a symmetric positive definite matrix, ascending, each of which must be
/// normal. The solver runs on the matrix scaled to largest entry 1, so that neither 1e308
/// nor 1e-308 overflows or underflows inside it.
fn eigenvalues(what: &str, m: &DMatrix<f64>) -> R<Vec<f64>> {
    let scale = m.amax();
    let ev: Vec<f64> = symmetric_eigenvalues(&(m / scale)).into_iter().map(|v| v * scale).collect();
    for &v in &ev {
        normal(what, "an eigenvalue", v)?;
    }
    Ok(ev)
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
/// digits, relative to the largest entry; definiteness is tested on the matrix scaled to
/// largest entry 1, so that the test says the same of `A` and of `1e300 A`.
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
    // Halves first: m + m^T overflows for entries near f64::MAX.
    let sym = &m * 0.5 + m.transpose() * 0.5;
    let scaled = if scale > 0.0 { &sym / scale } else { sym.clone() };
    let min_eigenvalue = symmetric_eigenvalues(&scaled)[0];
    if min_eigenvalue.is_nan() || min_eigenvalue <= 0.0 || scaled.cholesky().is_none() {
        return Err(WorldError::NotPositiveDefinite {
            what: what.into(),
            min_eigenvalue: min_eigenvalue * scale,
        });
    }
    Ok(sym)
}

/// One obstacle from its spec; `i` is its index, for messages.
pub fn obstacle(i: usize, o: &super::ObstacleSpec, dim: usize) -> R<Obstacle> {
    let name = |field: &str| format!("obstacle {i}: {field}");
    let center = vector(&name("center"), &o.center, dim)?;
    let by_matrix = o.a.is_some() || o.r.is_some();
    let by_axes = o.semi_axes.is_some() || o.rotation_deg.is_some() || o.rotation.is_some();
    let shape_error =
        |message: &str| WorldError::BadShape { what: format!("obstacle {i}"), message: message.into() };
    let (a, r) = match (by_matrix, by_axes) {
        (true, true) => {
            return Err(shape_error("give either A and r, or semi_axes and a rotation, not both"));
        }
        (false, false) => return Err(shape_error("needs A and r, or semi_axes")),
        (true, false) => {
            let (Some(a), Some(r)) = (&o.a, o.r) else {
                return Err(shape_error("A and r must be given together"));
            };
            (spd(&name("A"), a, dim)?, positive(&name("r"), r)?)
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
            // Rows of `rot` are the axis directions: A = sum_k (r / a_k)^2 v_k v_k^T. Its
            // eigenvalues are the (r / a_k)^2: the semi-axes' ratios must stay in range.
            for &a in axes.iter() {
                normal(&name("A"), "(r / a_k)^2 for the semi-axes", (r / a) * (r / a))?;
            }
            let scale = DMatrix::from_diagonal(&axes.map(|a| (r / a) * (r / a)));
            let a = rot.transpose() * scale * &rot;
            (&a * 0.5 + a.transpose() * 0.5, r)
        }
    };
    // The rule of the guide's world-format page (docs/guide/src/world-format.md): A, r^2 and
    // the shape A / r^2 are finite, r^2 and the eigenvalues of A and of A / r^2 normal.
    for &v in a.iter() {
        finite_derived(&name("A"), "an entry", v)?;
    }
    let r2 = normal(&name("r"), "r^2", r * r)?;
    let mu = eigenvalues(&name("A"), &a)?;
    for &v in &mu {
        normal(&format!("obstacle {i}"), "an eigenvalue of the shape A / r^2", v / r2)?;
    }
    for &v in (&a / r2).iter() {
        finite_derived(&format!("obstacle {i}"), "an entry of the shape A / r^2", v)?;
    }
    Ok(Obstacle { center, a, r })
}

fn rotation(i: usize, o: &super::ObstacleSpec, dim: usize) -> R<DMatrix<f64>> {
    let what = format!("obstacle {i}");
    let bad = |message: &str| WorldError::BadShape { what: what.clone(), message: message.into() };
    match dim {
        2 => {
            if o.rotation.is_some() {
                return Err(bad(
                    "2-D obstacles take rotation_deg = <angle in degrees>, not a rotation matrix",
                ));
            }
            let deg = finite(&format!("{what}: rotation_deg"), o.rotation_deg.unwrap_or(0.0))?;
            let (s, c) = deg.to_radians().sin_cos();
            Ok(DMatrix::from_row_slice(2, 2, &[c, s, -s, c]))
        }
        _ => {
            if o.rotation_deg.is_some() {
                return Err(bad(
                    "3-D obstacles take rotation = [[...], [...], [...]] (orthonormal rows, the semi-axis directions), not rotation_deg",
                ));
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

fn run_table(run: &super::RunSpec, world: &World) -> R<()> {
    let dim = world.dim;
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
    if let Some(start) = &run.start {
        if start.len() != dim || start.iter().any(|v| !v.is_finite()) {
            return Err(bad("start", format!("must be {dim} finite numbers")));
        }
        if let Some(reason) = world.not_free_reason(&DVector::from_column_slice(start)) {
            return Err(bad("start", format!("{start:?} is not in free space: {reason}")));
        }
    }
    Ok(())
}
