//! `h` and `grad h` of `navfield_math::jacobian::h_jacobian`, `W` points at a time in f64
//! lanes: what a batched equilibrium search (Levenberg–Marquardt on `h = 0`) evaluates.
//!
//! Function for function this mirrors `jacobian::factored` (without `log P`) and the `h` of
//! `field::field_h` that it calls: every lane does the scalar code's IEEE operations in the
//! scalar code's order, nothing fused, so the numbers equal `h_jacobian`'s bit for bit. The
//! scalar code computes each obstacle's `x - c_i`, `A_i (x - c_i)` and `beta_i` twice (once
//! for the Jacobian, once in `field_h`); here they are computed once, which gives the same
//! numbers (`kernel::obstacle_terms` starts its sums from the first term, as the scalar
//! `sum()` does from -0.0). `field_h`'s paired reciprocals are taken as the flow kernel
//! takes them; a lane whose pair falls outside the paired range (never in worlds of sensible
//! size) is evaluated by the scalar `h_jacobian` itself.

use super::kernel::obstacle_terms;
use super::lane_world::LaneWorld;
use super::lanes::{F64s, Mask, W};
use super::{Isa, LANES};
use crate::Job;
use crate::error::{Error, Result};
use navfield_math::field::{Field, FieldKind, PAIR_MAX, PAIR_MIN, Scene};
use navfield_math::flow::FlowParams;

/// `h` and `grad h` at one point, padded to 3-D (row `i` of the matrix is the gradient of
/// `h_i`); `None` outside the free space.
pub type HJacobian = Option<([f64; 3], [[f64; 3]; 3])>;

/// One scene and field in every lane, ready for `h_jacobian` on many batches of points.
#[derive(Clone, Debug)]
pub struct JacobianLanes {
    scene: Scene,
    field: Field,
    isa: Isa,
    d2: Option<World<2>>,
    d3: Option<World<3>>,
}

#[derive(Clone, Debug)]
struct World<const N: usize> {
    lanes: LaneWorld<N>,
    /// `k`, which `factored` divides by (`field_h` multiplies by `1 / k`, `LaneWorld::inv_k`).
    k: F64s,
}

impl<const N: usize> World<N> {
    fn new(scene: &Scene, field: &Field) -> Self {
        let mut lanes = LaneWorld::new(scene.obstacles.len());
        let job = Job { field: *field, flow: FlowParams::default() };
        for l in 0..W {
            lanes.load(l, scene, &job);
        }
        World { lanes, k: F64s::splat(field.k) }
    }
}

impl JacobianLanes {
    /// The scene and field in lanes for the kernel compiled for `isa`; a set this machine
    /// cannot run is `Error::Input`.
    pub fn new(scene: &Scene, field: &Field, isa: Isa) -> Result<Self> {
        if !isa.available() {
            return Err(Error::Input(format!("this machine cannot run the {} kernel", isa.name())));
        }
        let (d2, d3) = match scene.dim {
            2 => (Some(World::new(scene, field)), None),
            _ => (None, Some(World::new(scene, field))),
        };
        Ok(JacobianLanes { scene: scene.clone(), field: *field, isa, d2, d3 })
    }

    /// `h_jacobian` at each point (padded to 3-D), on the calling thread; `out` is cleared
    /// and gets one entry per point, in order.
    pub fn h_jacobian(&self, points: &[[f64; 3]], out: &mut Vec<HJacobian>) {
        out.clear();
        out.reserve(points.len());
        let nav = self.field.kind == FieldKind::Navigation;
        let outer = self.field.outer_barrier;
        match (&self.d2, &self.d3) {
            (Some(w), _) => dispatch::<2>(self, w, nav, outer, points, out),
            (_, Some(w)) => dispatch::<3>(self, w, nav, outer, points, out),
            _ => unreachable!("a scene is 2-D or 3-D"),
        }
    }
}

fn dispatch<const N: usize>(
    j: &JacobianLanes,
    w: &World<N>,
    nav: bool,
    outer: bool,
    points: &[[f64; 3]],
    out: &mut Vec<HJacobian>,
) {
    match (nav, outer) {
        (true, true) => compiled_for::<N, true, true>(j, w, points, out),
        (true, false) => compiled_for::<N, true, false>(j, w, points, out),
        (false, true) => compiled_for::<N, false, true>(j, w, points, out),
        (false, false) => compiled_for::<N, false, false>(j, w, points, out),
    }
}

fn compiled_for<const N: usize, const NAV: bool, const OUTER: bool>(
    j: &JacobianLanes,
    w: &World<N>,
    points: &[[f64; 3]],
    out: &mut Vec<HJacobian>,
) {
    match j.isa {
        // SAFETY: `JacobianLanes::new` checked at run time that the machine has the features.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { x86::avx512::<N, NAV, OUTER>(j, w, points, out) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { x86::avx2::<N, NAV, OUTER>(j, w, points, out) },
        _ => points_in_lanes::<N, NAV, OUTER>(j, w, points, out),
    }
}

/// The kernel inlined into functions compiled with wider instruction sets; as for the flow
/// kernel, FMA is not among the features.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{HJacobian, JacobianLanes, World, points_in_lanes};

    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    pub fn avx512<const N: usize, const NAV: bool, const OUTER: bool>(
        j: &JacobianLanes,
        w: &World<N>,
        points: &[[f64; 3]],
        out: &mut Vec<HJacobian>,
    ) {
        points_in_lanes::<N, NAV, OUTER>(j, w, points, out)
    }

    #[target_feature(enable = "avx2")]
    pub fn avx2<const N: usize, const NAV: bool, const OUTER: bool>(
        j: &JacobianLanes,
        w: &World<N>,
        points: &[[f64; 3]],
        out: &mut Vec<HJacobian>,
    ) {
        points_in_lanes::<N, NAV, OUTER>(j, w, points, out)
    }
}

/// The points `W` at a time (the last vector padded with copies of its last point).
#[inline(always)]
fn points_in_lanes<const N: usize, const NAV: bool, const OUTER: bool>(
    j: &JacobianLanes,
    w: &World<N>,
    points: &[[f64; 3]],
    out: &mut Vec<HJacobian>,
) {
    debug_assert_eq!(LANES, W);
    for chunk in points.chunks(W) {
        let x: [F64s; N] =
            std::array::from_fn(|d| F64s(std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)][d])));
        let f = factored::<N, NAV, OUTER>(&x, w);
        for (l, p) in chunk.iter().enumerate() {
            if f.outside.get(l) {
                out.push(None);
            } else if !f.paired.get(l) {
                out.push(scalar(p, &j.scene, &j.field));
            } else {
                let mut h = [0.0; 3];
                let mut jh = [[0.0; 3]; 3];
                for i in 0..N {
                    h[i] = f.h[i].0[l];
                    for k in 0..N {
                        jh[i][k] = f.jh[i][k].0[l];
                    }
                }
                out.push(Some((h, jh)));
            }
        }
    }
}

/// The scalar `h_jacobian` at a point padded to 3-D, padded back.
pub fn scalar(p: &[f64; 3], scene: &Scene, field: &Field) -> HJacobian {
    fn pad<const N: usize>(r: Option<([f64; N], [[f64; N]; N])>) -> HJacobian {
        let (h, jh) = r?;
        let mut hp = [0.0; 3];
        let mut jp = [[0.0; 3]; 3];
        hp[..N].copy_from_slice(&h);
        for i in 0..N {
            jp[i][..N].copy_from_slice(&jh[i]);
        }
        Some((hp, jp))
    }
    match scene.dim {
        2 => pad(navfield_math::jacobian::h_jacobian(&[p[0], p[1]], scene, field)),
        _ => pad(navfield_math::jacobian::h_jacobian(p, scene, field)),
    }
}

/// What `factored` gives, lane by lane.
struct Factored<const N: usize> {
    /// Lanes outside the free space (some `beta <= 0`): their numbers mean nothing.
    outside: Mask,
    /// Lanes whose every pair of obstacles had its product in `field_h`'s paired range.
    paired: Mask,
    h: [F64s; N],
    jh: [[F64s; N]; N],
}

/// `jacobian::factored` without `log P`, with `field_h`'s `h`, lane by lane.
#[inline(always)]
fn factored<const N: usize, const NAV: bool, const OUTER: bool>(x: &[F64s; N], w: &World<N>) -> Factored<N> {
    let lw = &w.lanes;
    let zero = F64s::splat(0.0);
    let one = F64s::splat(1.0);
    // `beta0`
    let mut d0 = [zero; N];
    let mut s0 = zero;
    for d in 0..N {
        d0[d] = x[d] - lw.center0[d];
        s0 = s0 + d0[d] * d0[d];
    }
    let b0 = lw.radius0_sq - s0;
    let mut outside = b0.le(zero);
    let mut paired = !Mask::none();
    // `r` and `jr`: `factored`'s repulsion and its Jacobian, from `q = 1 / beta_i`;
    // `rep`: `field_h`'s repulsion, from the paired reciprocals.
    let mut r = [zero; N];
    let mut jr = [[zero; N]; N];
    let mut rep = [zero; N];
    let pairs = lw.obstacles.chunks_exact(2);
    let last = pairs.remainder();
    for pair in pairs {
        let ta = obstacle_terms(x, &pair[0]);
        let tb = obstacle_terms(x, &pair[1]);
        outside = outside | ta.2.le(zero) | tb.2.le(zero);
        // `pair_reciprocal`
        let p = ta.2 * tb.2;
        paired = paired & p.ge(F64s::splat(PAIR_MIN)) & p.le(F64s::splat(PAIR_MAX));
        let rp = one / p;
        let (qa, qb) = (tb.2 * rp, ta.2 * rp);
        repulsion_terms::<N, NAV>(&mut r, &mut jr, &ta, &pair[0].a);
        repulsion_terms::<N, NAV>(&mut r, &mut jr, &tb, &pair[1].a);
        for i in 0..N {
            rep[i] = rep[i] + (if NAV { ta.1[i] } else { ta.0[i] }) * qa;
        }
        for i in 0..N {
            rep[i] = rep[i] + (if NAV { tb.1[i] } else { tb.0[i] }) * qb;
        }
    }
    for ob in last {
        let t = obstacle_terms(x, ob);
        outside = outside | t.2.le(zero);
        let q = repulsion_terms::<N, NAV>(&mut r, &mut jr, &t, &ob.a);
        for i in 0..N {
            rep[i] = rep[i] + (if NAV { t.1[i] } else { t.0[i] }) * q;
        }
    }
    if OUTER {
        let q0 = one / b0;
        let c = F64s::splat(if NAV { -2.0 } else { -1.0 });
        let two_c = F64s::splat(2.0) * c;
        for i in 0..N {
            r[i] = r[i] + c * d0[i] * q0;
            for k in 0..N {
                let diag = if i == k { c * q0 } else { zero };
                jr[i][k] = jr[i][k] + (diag + two_c * d0[i] * d0[k] * q0 * q0);
            }
        }
        for i in 0..N {
            rep[i] = if NAV { rep[i] + (F64s::splat(-2.0) * d0[i]) * q0 } else { rep[i] - d0[i] * q0 };
        }
    }
    // `f0`, and `grad f0 = 2 Q (x - x*)` with the scalar `sum()` (from the first term).
    let mut dt = [zero; N];
    for d in 0..N {
        dt[d] = x[d] - lw.target[d];
    }
    let mut qd = [zero; N];
    for i in 0..N {
        for j in 0..N {
            qd[i] = qd[i] + lw.q[i][j] * dt[j];
        }
    }
    let mut f = zero;
    for j in 0..N {
        f = f + dt[j] * qd[j];
    }
    let mut grad_f0 = [zero; N];
    for i in 0..N {
        let mut s = lw.q[i][0] * dt[0];
        for j in 1..N {
            s = s + lw.q[i][j] * dt[j];
        }
        grad_f0[i] = F64s::splat(2.0) * s;
    }
    let mut jh = [[zero; N]; N];
    for i in 0..N {
        for k in 0..N {
            let attraction =
                if NAV { F64s::splat(-2.0) * lw.q[i][k] } else { -F64s::splat(f64::from(u8::from(i == k))) };
            jh[i][k] = attraction + (r[i] * grad_f0[k] + f * jr[i][k]) / w.k;
        }
    }
    // The rest of `field_h`.
    let coef = f * lw.inv_k;
    let mut h = [zero; N];
    for i in 0..N {
        h[i] = (if NAV { F64s::splat(-2.0) * qd[i] } else { -dt[i] }) + coef * rep[i];
    }
    Factored { outside, paired, h, jh }
}

/// One obstacle's terms of `factored`'s repulsion `r` and its Jacobian `jr`: `v q` and
/// `grad v q - v (A d)^T q^2`, `v` being `A d` (navigation) or `d` (corrected). Returns `q`.
#[inline(always)]
fn repulsion_terms<const N: usize, const NAV: bool>(
    r: &mut [F64s; N],
    jr: &mut [[F64s; N]; N],
    t: &([F64s; N], [F64s; N], F64s),
    a: &[[F64s; N]; N],
) -> F64s {
    let (d, ad, b) = t;
    let q = F64s::splat(1.0) / *b;
    let v = if NAV { ad } else { d };
    for i in 0..N {
        r[i] = r[i] + v[i] * q;
        for k in 0..N {
            let grad_v = if NAV { a[i][k] } else { F64s::splat(f64::from(u8::from(i == k))) };
            jr[i][k] = jr[i][k] + (grad_v * q - v[i] * ad[k] * q * q);
        }
    }
    q
}
