//! The analytic Jacobian of the field in its factored form `g = P h` (docs/guide/src/math.md).
//!
//! With `s = grad log P = sum_i A_i (x - c_i) / beta_i (+ grad beta0 / beta0)`,
//! `grad g = P (grad h + h s^T)`. `P` over- or underflows long before `h` does, so the
//! Jacobian of `h` is kept on its own: it is what Newton's method on `h = 0` needs, and at an
//! equilibrium (`h = 0`) `grad g = P grad h`, so both have the same eigenvectors and, `P`
//! being positive in free space, eigenvalues of the same signs.
//!
//! Term by term, with `d_i = x - c_i`, `d0 = x - c0`, `u(x) / beta(x)` differentiates to
//! `grad u / beta - u (grad beta)^T / beta^2`:
//! * attraction: `-2 Q` (navigation) or `-I` (corrected);
//! * `f0 / k` times the repulsion `r`: `(r (grad f0)^T + f0 grad r) / k`, `grad f0 = 2 Q (x - x*)`;
//! * navigation, obstacle i: `grad (A d / beta) = A / beta - (A d)(A d)^T / beta^2`;
//! * corrected, obstacle i: `grad (d / beta) = I / beta - d (A d)^T / beta^2`;
//! * navigation, workspace: `grad (-2 d0 / beta0) = -2 I / beta0 - 4 d0 d0^T / beta0^2`;
//! * corrected, workspace: `grad (-d0 / beta0) = -I / beta0 - 2 d0 d0^T / beta0^2`.

use crate::field::{Field, FieldKind, Scene, beta0, f0, field_h};

/// The field and its derivatives at one free point, in factored form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FactoredJacobian<const N: usize> {
    /// `h`, from `field::field_h`: the very numbers the flow steps with.
    pub h: [f64; N],
    /// `log P = sum_i log beta_i (+ log beta0)`.
    pub log_p: f64,
    /// `s = grad log P`.
    pub grad_log_p: [f64; N],
    /// `grad h`, row `i` the gradient of `h_i`.
    pub jh: [[f64; N]; N],
}

impl<const N: usize> FactoredJacobian<N> {
    /// `P`, or `None` where it is not a finite, non-zero f64.
    pub fn p(&self) -> Option<f64> {
        let p = self.log_p.exp();
        (p.is_finite() && p > 0.0).then_some(p)
    }

    /// `g = P h`, where `P` is a finite f64.
    pub fn g(&self) -> Option<[f64; N]> {
        let p = self.p()?;
        let g = self.h.map(|v| p * v);
        g.iter().all(|v| v.is_finite()).then_some(g)
    }

    /// `grad g = P (grad h + h s^T)`, where it is finite.
    pub fn jg(&self) -> Option<[[f64; N]; N]> {
        let p = self.p()?;
        let j: [[f64; N]; N] = std::array::from_fn(|i| {
            std::array::from_fn(|k| p * (self.jh[i][k] + self.h[i] * self.grad_log_p[k]))
        });
        j.iter().flatten().all(|v| v.is_finite()).then_some(j)
    }
}

/// The field, `log P`, `grad log P` and `grad h` at a point of free space; `None` outside it
/// (inside an obstacle or beyond the workspace boundary a factor of `P` is not positive and
/// the numbers mean nothing).
pub fn field_jacobian<const N: usize>(
    x: &[f64; N],
    scene: &Scene,
    field: &Field,
) -> Option<FactoredJacobian<N>> {
    factored::<N, true>(x, scene, field)
}

/// `h` and `grad h` alone, what Newton's method on `h = 0` needs: without `log P` and its
/// gradient, which cost a logarithm per obstacle (an eighth of an equilibrium search's time).
pub fn h_jacobian<const N: usize>(
    x: &[f64; N],
    scene: &Scene,
    field: &Field,
) -> Option<([f64; N], [[f64; N]; N])> {
    factored::<N, false>(x, scene, field).map(|f| (f.h, f.jh))
}

/// The parts of `h` that do not depend on k: `h = a + (f0 / k) r`, with `a` the attraction
/// (`-2 Q (x - x*)` or `-(x - x*)`) and `r` the repulsion in brackets, so that
/// `grad h = grad a + (r (grad f0)^T + f0 grad r) / k`. Over every k at once the equilibria
/// are the free points where `a` and `r` are antiparallel, each at the one k that
/// `KParts::k_zero` gives (`curves` traces them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KParts<const N: usize> {
    /// The attraction `a`.
    pub a: [f64; N],
    /// `grad a`: `-2 Q` or `-I`.
    pub ja: [[f64; N]; N],
    /// `f0 = (x - x*)^T Q (x - x*)`.
    pub f0: f64,
    /// `grad f0 = 2 Q (x - x*)`.
    pub grad_f0: [f64; N],
    /// The repulsion `r`, the factor of `f0 / k`.
    pub r: [f64; N],
    /// `grad r`, row `i` the gradient of `r_i`.
    pub jr: [[f64; N]; N],
}

impl<const N: usize> KParts<N> {
    /// `h` at this k: `a + (f0 / k) r`.
    pub fn h(&self, k: f64) -> [f64; N] {
        std::array::from_fn(|i| self.a[i] + self.f0 * self.r[i] / k)
    }

    /// `grad h` at this k, in the order of operations `field_jacobian` uses.
    pub fn jh(&self, k: f64) -> [[f64; N]; N] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                self.ja[i][j] + (self.r[i] * self.grad_f0[j] + self.f0 * self.jr[i][j]) / k
            })
        })
    }

    /// The k at which `h` would vanish here if `a` and `r` were antiparallel: the k that
    /// best cancels them, `-f0 |r|^2 / (a . r)`. Negative where they point the same way, not a
    /// number at the target (`f0 = 0`, `a = 0`) or where `r` vanishes.
    pub fn k_zero(&self) -> f64 {
        let rr: f64 = self.r.iter().map(|v| v * v).sum();
        let ar: f64 = (0..N).map(|i| self.a[i] * self.r[i]).sum();
        -self.f0 * rr / ar
    }
}

/// `a`, `f0`, `r` and their gradients at a point of free space (`field`'s k ignored); `None`
/// outside it.
pub fn k_parts<const N: usize>(x: &[f64; N], scene: &Scene, field: &Field) -> Option<KParts<N>> {
    parts::<N, false>(x, scene, field).map(|(p, ..)| p)
}

/// `field_jacobian`, with `log P` and `grad log P` left at zero unless `LOG_P`. Free space is
/// told by the very `beta_i` the Jacobian is made of (the same numbers as
/// `flow::in_free_space`'s), so a point outside it costs no more than that test.
fn factored<const N: usize, const LOG_P: bool>(
    x: &[f64; N],
    scene: &Scene,
    field: &Field,
) -> Option<FactoredJacobian<N>> {
    let (p, log_p, s) = parts::<N, LOG_P>(x, scene, field)?;
    let jh = p.jh(field.k);
    let (h, _) = field_h(x, scene, field);
    Some(FactoredJacobian { h, log_p, grad_log_p: s, jh })
}

/// The k-free parts at `x`, with `log P` and `grad log P` where `LOG_P` (else zeros).
fn parts<const N: usize, const LOG_P: bool>(
    x: &[f64; N],
    scene: &Scene,
    field: &Field,
) -> Option<(KParts<N>, f64, [f64; N])> {
    let b0 = beta0(x, scene);
    if b0 <= 0.0 {
        return None;
    }
    let mut log_p = 0.0;
    let mut s = [0.0; N];
    // `r` is the repulsion in brackets (the factor of f0 / k), `jr` its Jacobian.
    let mut r = [0.0; N];
    let mut jr = [[0.0; N]; N];
    for ob in &scene.obstacles {
        let d: [f64; N] = std::array::from_fn(|i| x[i] - ob.center[i]);
        let ad: [f64; N] = std::array::from_fn(|i| (0..N).map(|j| ob.a[i][j] * d[j]).sum());
        let b = 0.5 * ((0..N).map(|i| d[i] * ad[i]).sum::<f64>() - ob.r2);
        if b <= 0.0 {
            return None;
        }
        let q = 1.0 / b;
        if LOG_P {
            log_p += b.ln();
            for i in 0..N {
                s[i] += ad[i] * q;
            }
        }
        // The repelling vector `v` (A d or d) and its own Jacobian `grad v` (A or I).
        let v = match field.kind {
            FieldKind::Navigation => ad,
            FieldKind::Corrected => d,
        };
        for i in 0..N {
            r[i] += v[i] * q;
            for k in 0..N {
                let grad_v = match field.kind {
                    FieldKind::Navigation => ob.a[i][k],
                    FieldKind::Corrected => f64::from(u8::from(i == k)),
                };
                jr[i][k] += grad_v * q - v[i] * ad[k] * q * q;
            }
        }
    }
    if field.outer_barrier {
        let q0 = 1.0 / b0;
        if LOG_P {
            log_p += b0.ln();
        }
        let d0: [f64; N] = std::array::from_fn(|i| x[i] - scene.center0[i]);
        // The workspace term is `c d0 / beta0`, c = -2 (navigation) or -1 (corrected), and
        // grad beta0 = -2 d0.
        let c = match field.kind {
            FieldKind::Navigation => -2.0,
            FieldKind::Corrected => -1.0,
        };
        for i in 0..N {
            if LOG_P {
                s[i] += -2.0 * d0[i] * q0;
            }
            r[i] += c * d0[i] * q0;
            for k in 0..N {
                let diag = if i == k { c * q0 } else { 0.0 };
                jr[i][k] += diag + 2.0 * c * d0[i] * d0[k] * q0 * q0;
            }
        }
    }
    let f0 = f0(x, scene);
    let dt: [f64; N] = std::array::from_fn(|i| x[i] - scene.target[i]);
    let qd: [f64; N] = std::array::from_fn(|i| (0..N).map(|j| scene.q[i][j] * dt[j]).sum::<f64>());
    let grad_f0: [f64; N] = std::array::from_fn(|i| 2.0 * qd[i]);
    let (a, ja) = match field.kind {
        FieldKind::Navigation => (
            std::array::from_fn(|i| -2.0 * qd[i]),
            std::array::from_fn(|i| std::array::from_fn(|k| -2.0 * scene.q[i][k])),
        ),
        FieldKind::Corrected => (
            std::array::from_fn(|i| -dt[i]),
            std::array::from_fn(|i| std::array::from_fn(|k| -f64::from(u8::from(i == k)))),
        ),
    };
    Some((KParts { a, ja, f0, grad_f0, r, jr }, log_p, s))
}
