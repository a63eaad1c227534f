//! The field at given points: free or not, `g`, its factored form `h` and `log P`, `log10 |g|`,
//! the unit direction, `log phi_k`, and optionally the Jacobians of `g` and `h`
//! (`navfield eval`). Every value comes from the f64 reference math (`field`, `jacobian`).

use rayon::prelude::*;

use crate::{Error, Result};
use navfield_math::field::{Field, FieldKind, Scene, log_phi, norm};
use navfield_math::jacobian::field_jacobian;
use navfield_math::run_range::k_problem;

/// The field at one point, padded to 3-D. Outside the free space every number is NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// Whether the point lies in free space (inside the workspace, outside every obstacle);
    /// where it does not, every number is NaN.
    pub free: bool,
    /// `g = P h`; NaN where `P` over- or underflows f64 (use `h` and `log_p` there).
    pub g: [f64; 3],
    /// The factored field `h` (`g = P h`), finite wherever the point is free, also where
    /// `P` over- or underflows.
    pub h: [f64; 3],
    /// `ln P`, the natural logarithm of the product of the barriers.
    pub log_p: f64,
    /// `log10 |g| = (ln |h| + log P) / ln 10`, finite wherever `h` is not zero.
    pub log10_norm_g: f64,
    /// `g / |g| = h / |h|`.
    pub direction: [f64; 3],
    /// `log phi_k` of the navigation function (NaN for the corrected field, which has no
    /// potential).
    pub log_phi: f64,
    /// `grad g` (row i: the gradient of `g_i`), NaN where `P` over- or underflows.
    pub jacobian_g: [[f64; 3]; 3],
    /// `grad h`, finite wherever the point is free.
    pub jacobian_h: [[f64; 3]; 3],
}

impl Evaluation {
    const OUTSIDE: Evaluation = Evaluation {
        free: false,
        g: [f64::NAN; 3],
        h: [f64::NAN; 3],
        log_p: f64::NAN,
        log10_norm_g: f64::NAN,
        direction: [f64::NAN; 3],
        log_phi: f64::NAN,
        jacobian_g: [[f64::NAN; 3]; 3],
        jacobian_h: [[f64::NAN; 3]; 3],
    };
}

fn evaluate_n<const N: usize>(x: &[f64; N], scene: &Scene, field: &Field) -> Evaluation {
    let Some(fj) = field_jacobian(x, scene, field) else {
        return Evaluation::OUTSIDE;
    };
    let mut e = Evaluation { free: true, log_p: fj.log_p, ..Evaluation::OUTSIDE };
    let n = norm(&fj.h);
    e.log10_norm_g = (n.ln() + fj.log_p) / std::f64::consts::LN_10;
    let g = fj.g();
    let jg = fj.jg();
    for i in 0..N {
        e.h[i] = fj.h[i];
        e.direction[i] = fj.h[i] / n;
        e.g[i] = g.map_or(f64::NAN, |g| g[i]);
        for k in 0..N {
            e.jacobian_h[i][k] = fj.jh[i][k];
            e.jacobian_g[i][k] = jg.map_or(f64::NAN, |j| j[i][k]);
        }
    }
    if field.kind == FieldKind::Navigation {
        e.log_phi = log_phi(x, scene, field);
    }
    e
}

/// The field at `x` (`scene.dim` coordinates). A k outside the range rule
/// (`run_range::k_problem`) is refused: there `h` and its direction are no numbers.
pub fn evaluate(x: &[f64], scene: &Scene, field: &Field) -> Result<Evaluation> {
    check_k(scene, field)?;
    evaluate_checked(x, scene, field)
}

fn check_k(scene: &Scene, field: &Field) -> Result<()> {
    k_problem(scene, field).map_or(Ok(()), |why| Err(Error::Input(why)))
}

/// `evaluate` with k already checked.
fn evaluate_checked(x: &[f64], scene: &Scene, field: &Field) -> Result<Evaluation> {
    match (scene.dim, x) {
        (2, &[a, b]) => Ok(evaluate_n(&[a, b], scene, field)),
        (3, &[a, b, c]) => Ok(evaluate_n(&[a, b, c], scene, field)),
        _ => Err(Error::Input(format!("a point has {} coordinates, the world is {}-D", x.len(), scene.dim))),
    }
}

/// The field at every point, in parallel, in order; k is checked once, as in `evaluate`.
pub fn evaluate_points(points: &[Vec<f64>], scene: &Scene, field: &Field) -> Result<Vec<Evaluation>> {
    check_k(scene, field)?;
    points.par_iter().map(|x| evaluate_checked(x, scene, field)).collect()
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The columns of an evaluation table for a `dim`-D world, in order: `free` (1 or 0), `g_x..`,
/// `h_x..`, `log_p`, `log10_norm_g`, `dir_x..`, `log_phi`, and with `jacobian` the Jacobians
/// row-major, `jg_xy` = d g_x / d y, then `jh_xy` = d h_x / d y.
pub fn columns(dim: usize, jacobian: bool) -> Vec<String> {
    let axes = &AXES[..dim];
    let vector = |name: &str| axes.iter().map(move |a| format!("{name}_{a}")).collect::<Vec<_>>();
    let matrix = |name: &str| {
        axes.iter().flat_map(|a| axes.iter().map(move |b| format!("{name}_{a}{b}"))).collect::<Vec<_>>()
    };
    let mut c = vec!["free".to_string()];
    c.extend(vector("g"));
    c.extend(vector("h"));
    c.push("log_p".into());
    c.push("log10_norm_g".into());
    c.extend(vector("dir"));
    c.push("log_phi".into());
    if jacobian {
        c.extend(matrix("jg"));
        c.extend(matrix("jh"));
    }
    c
}

impl Evaluation {
    /// The row of an evaluation table, in the order of `columns(dim, jacobian)`.
    pub fn row(&self, dim: usize, jacobian: bool) -> Vec<f64> {
        let mut r = vec![f64::from(u8::from(self.free))];
        r.extend(&self.g[..dim]);
        r.extend(&self.h[..dim]);
        r.push(self.log_p);
        r.push(self.log10_norm_g);
        r.extend(&self.direction[..dim]);
        r.push(self.log_phi);
        if jacobian {
            for m in [&self.jacobian_g, &self.jacobian_h] {
                for row in &m[..dim] {
                    r.extend(&row[..dim]);
                }
            }
        }
        r
    }
}
