//! One chunk of agents through the discrete flow, `W` agents at a time in struct-of-arrays
//! lanes; a lane whose agent finishes takes the chunk's next agent.
//!
//! Every lane performs the f64 operations of `flow::run_agent` on its own agent, in the same
//! order (docs/guide/src/math.md, `field::field_h`), so results equal the oracle's bit for bit. The one
//! value the oracle computes twice, `beta_i` (for the outcome test and for the field), is
//! computed once. The rare per-lane decisions (an outcome, the step limit, a stall check, a
//! refill) run in scalar code that calls the oracle's own `outcome_at` and `stall_update`.

use super::lane_world::{LaneWorld, ObstacleLanes};
use super::lanes::{F64s, Mask, W};
use crate::Batch;
use navfield_math::consts::{EXPONENT_CLAMP, PAIR_GROUP, STALL_WINDOW};
use navfield_math::field::{self, PAIR_MAX, PAIR_MIN, ScaledProduct};
use navfield_math::flow::{
    AgentResult, FlowParams, Outcome, StallState, at_known_equilibrium, in_free_space, may_stop, outcome_at,
    stall_update, stop_tolerance, tolerance,
};

/// The moving part of a chunk: positions, step counters and who runs in which lane.
struct Lanes<const N: usize> {
    x: [F64s; N],
    t: F64s,
    /// The next step at which the lane must stop for a scalar decision (a stall check or the
    /// step limit), so that the vector loop needs one comparison for both.
    next_event: F64s,
    active: Mask,
    /// Position of the lane's agent in the chunk.
    slot: [usize; W],
    stall: [StallState<N>; W],
}

/// The first step after `t` at which the flow needs a scalar look: the next stall window
/// boundary (when stall detection is on) or the step limit, whichever comes first.
fn next_event(flow: &FlowParams, t: u32) -> f64 {
    let limit = u64::from(flow.max_steps);
    let window = u64::from(STALL_WINDOW);
    let next = if flow.stall { limit.min((u64::from(t) / window + 1) * window) } else { limit };
    next as f64
}

struct Chunk<'a, const N: usize> {
    batch: &'a Batch,
    agents: &'a [u32],
    queued: usize,
    results: Vec<Option<AgentResult>>,
    world: LaneWorld<N>,
    lanes: Lanes<N>,
}

fn finish<const N: usize>(outcome: Outcome, steps: u32, obstacle: Option<u32>, x: &[f64; N]) -> AgentResult {
    let mut position = [0.0; 3];
    position[..N].copy_from_slice(x);
    AgentResult { outcome, steps, obstacle, position }
}

impl<const N: usize> Chunk<'_, N> {
    fn lane_x(&self, l: usize) -> [f64; N] {
        std::array::from_fn(|d| self.lanes.x[d].0[l])
    }

    /// Gives lane `l` the next agent with a valid start; starts outside the free space are
    /// answered on the way, as the oracle does before its first step.
    fn refill(&mut self, l: usize) {
        while self.queued < self.agents.len() {
            let slot = self.queued;
            self.queued += 1;
            let agent = &self.batch.agents()[self.agents[slot] as usize];
            let scene = &self.batch.scenes()[agent.scene as usize];
            let job = &self.batch.jobs()[agent.job as usize];
            let x: [f64; N] = std::array::from_fn(|d| agent.start[d]);
            if !in_free_space(&x, scene) {
                self.results[slot] = Some(finish(Outcome::InvalidStart, 0, None, &x));
                continue;
            }
            self.world.load(l, scene, job);
            for d in 0..N {
                self.lanes.x[d].0[l] = x[d];
            }
            self.lanes.t.0[l] = 0.0;
            self.lanes.next_event.0[l] = next_event(&job.flow, 0);
            self.lanes.active.set(l, true);
            self.lanes.slot[l] = slot;
            self.lanes.stall[l] = StallState { anchor: x, quiet_windows: 0 };
            return;
        }
        self.lanes.active.set(l, false);
    }

    /// The oracle's decisions for lane `l` before its step: true when the lane steps now.
    #[cold]
    #[inline(never)]
    fn decide(&mut self, l: usize) -> bool {
        let slot = self.lanes.slot[l];
        let agent = &self.batch.agents()[self.agents[slot] as usize];
        let scene = &self.batch.scenes()[agent.scene as usize];
        let flow = &self.batch.jobs()[agent.job as usize].flow;
        let x = self.lane_x(l);
        let t = self.lanes.t.0[l] as u32;
        let tol = tolerance(flow.tol);
        let stops = self.batch.stops(agent.job);
        let verdict = if let Some((outcome, obstacle)) = outcome_at(&x, scene, tol) {
            Some((outcome, obstacle))
        } else if t == flow.max_steps {
            Some((Outcome::StepLimit, None))
        } else if (flow.stall && stall_update(&mut self.lanes.stall[l], t, &x, flow.eta))
            // The detector's update first: a stop reads its count of quiet windows.
            || (!stops.is_empty()
                && may_stop(self.lanes.stall[l].quiet_windows, t, flow.max_steps)
                && at_known_equilibrium(&x, stops, stop_tolerance(flow)))
        {
            Some((Outcome::Stalled, None))
        } else {
            None
        };
        match verdict {
            Some((outcome, obstacle)) => {
                self.results[slot] = Some(finish(outcome, t, obstacle, &x));
                self.refill(l);
                false
            }
            None => {
                self.lanes.next_event.0[l] = next_event(flow, t);
                true
            }
        }
    }
}

/// `normalize` of `field.rs`, lane by lane: the oracle's own bit operations, which LLVM
/// vectorizes. The exponent is carried as an integer-valued f64 (exact).
#[inline(always)]
fn normalize(mantissa: F64s, exponent: F64s) -> (F64s, F64s) {
    let (mut m, mut e) = ([0.0; W], [0.0; W]);
    for l in 0..W {
        let p = field::normalize(ScaledProduct { mantissa: mantissa.0[l], exponent: 0 });
        m[l] = p.mantissa;
        e[l] = exponent.0[l] + f64::from(p.exponent);
    }
    (F64s(m), F64s(e))
}

/// `scaled_mul` of `field.rs`, lane by lane.
#[inline(always)]
fn scaled_mul(mantissa: F64s, exponent: F64s, factor: F64s) -> (F64s, F64s) {
    normalize(mantissa * factor, exponent)
}

/// `2^52`: an integer-valued f64 `v` in `[0, 2^52)` has the bits of `v + 2^52` minus those of
/// `2^52` as its value, which turns exact f64 integers into u64 without a conversion
/// instruction (f64-to-int conversions do not vectorize under AVX2, and Rust's saturating
/// `as` does not vectorize at all).
const TWO_52: f64 = 4_503_599_627_370_496.0;

/// `eps_over_p` of `field.rs`, lane by lane: the exponent clamped, split into the same two
/// halves (`e >> 1` and `e - (e >> 1)`, here from `u = e + 2048 >= 0` as `u >> 1` and
/// `u - (u >> 1)`, each offset by 1024) and applied as the same powers of two.
#[inline(always)]
fn eps_over_p(eps: F64s, mantissa: F64s, exponent: F64s) -> F64s {
    let clamp = f64::from(EXPONENT_CLAMP);
    let mut v = [0.0; W];
    for l in 0..W {
        let e = exponent.0[l];
        let e = if e < -clamp {
            -clamp
        } else if e > clamp {
            clamp
        } else {
            e
        };
        let u = (e + 2048.0 + TWO_52).to_bits() - TWO_52.to_bits();
        let (lo, hi) = (u >> 1, u - (u >> 1));
        v[l] = eps.0[l] * mantissa.0[l] * f64::from_bits((lo - 1) << 52) * f64::from_bits((hi - 1) << 52);
    }
    F64s(v)
}

/// One obstacle's `x - c_i`, `A_i (x - c_i)` and `beta_i`, as `field::beta_i` computes them.
#[inline(always)]
pub(super) fn obstacle_terms<const N: usize>(
    x: &[F64s; N],
    ob: &ObstacleLanes<N>,
) -> ([F64s; N], [F64s; N], F64s) {
    let zero = F64s::splat(0.0);
    let mut d = [zero; N];
    for i in 0..N {
        d[i] = x[i] - ob.center[i];
    }
    // The oracle starts these sums from 0.0; starting from the first term gives the same
    // value and at most another sign of a zero sum, which `s - r2` (r2 > 0) and `rep + v q`
    // (rep starts at +0 and never becomes -0) both erase.
    let mut ad = [zero; N];
    for i in 0..N {
        ad[i] = ob.a[i][0] * d[0];
        for j in 1..N {
            ad[i] = ad[i] + ob.a[i][j] * d[j];
        }
    }
    let mut s = d[0] * ad[0];
    for j in 1..N {
        s = s + d[j] * ad[j];
    }
    (d, ad, F64s::splat(0.5) * (s - ob.r2))
}

/// The obstacles' part of `field_h` and of the outcome test, lane by lane.
struct ObstacleSums<const N: usize> {
    /// The repulsive sum over the obstacles.
    rep: [F64s; N],
    /// `1/P` over the obstacles as mantissa and exponent.
    pm: F64s,
    pe: F64s,
    /// Lanes inside some obstacle (`beta_i <= 0`).
    inside: Mask,
    /// Lanes whose every pair had its product in range.
    paired: Mask,
}

/// `beta_i` once per obstacle, for the outcome test and `field_h` alike; then the
/// reciprocals in pairs and `1/P` as `field_h` takes them. With `UNPAIRED` false every lane
/// takes the paired branch and `paired` says where that was right; with `UNPAIRED` true each
/// lane takes its own branch.
#[inline(always)]
fn obstacle_sums<const N: usize, const NAV: bool, const UNPAIRED: bool>(
    x: &[F64s; N],
    w: &LaneWorld<N>,
) -> ObstacleSums<N> {
    let zero = F64s::splat(0.0);
    let one = F64s::splat(1.0);
    let mut o =
        ObstacleSums { rep: [zero; N], pm: one, pe: zero, inside: Mask::none(), paired: !Mask::none() };
    let pairs = w.obstacles.chunks_exact(2);
    let last = pairs.remainder();
    let count = pairs.len();
    for (n, pair) in pairs.enumerate() {
        let (da, ada, a) = obstacle_terms(x, &pair[0]);
        let (db, adb, b) = obstacle_terms(x, &pair[1]);
        o.inside = o.inside | a.le(zero) | b.le(zero);
        // `pair_reciprocal`
        let p = a * b;
        let paired = p.ge(F64s::splat(PAIR_MIN)) & p.le(F64s::splat(PAIR_MAX));
        o.paired = o.paired & paired;
        let r = one / p;
        let (mut qa, mut qb) = (b * r, a * r);
        let mut pm = o.pm * r;
        if UNPAIRED {
            let (sa, sb) = (one / a, one / b);
            let (m, e) = normalize(o.pm, o.pe);
            let (m, e) = scaled_mul(m, e, sa);
            let (m, e) = scaled_mul(m, e, sb);
            qa = paired.select(qa, sa);
            qb = paired.select(qb, sb);
            pm = paired.select(pm, m);
            o.pe = paired.select(o.pe, e);
        }
        o.pm = pm;
        if n % PAIR_GROUP == PAIR_GROUP - 1 || n + 1 == count {
            (o.pm, o.pe) = normalize(o.pm, o.pe);
        }
        for i in 0..N {
            o.rep[i] = o.rep[i] + (if NAV { ada[i] } else { da[i] }) * qa;
        }
        for i in 0..N {
            o.rep[i] = o.rep[i] + (if NAV { adb[i] } else { db[i] }) * qb;
        }
    }
    for ob in last {
        let (d, ad, b) = obstacle_terms(x, ob);
        o.inside = o.inside | b.le(zero);
        let q = one / b;
        (o.pm, o.pe) = scaled_mul(o.pm, o.pe, q);
        for i in 0..N {
            o.rep[i] = o.rep[i] + (if NAV { ad[i] } else { d[i] }) * q;
        }
    }
    o
}

/// Runs the agents `agents` (indices into the batch, all with the same dimension `N`,
/// obstacle count, field kind `NAV` and barrier choice `OUTER`); results in the same order.
#[inline(always)]
pub fn run_chunk<const N: usize, const NAV: bool, const OUTER: bool>(
    batch: &Batch,
    agents: &[u32],
) -> Vec<AgentResult> {
    let first = agents.first().map(|&a| &batch.agents()[a as usize]);
    let m = first.map_or(0, |a| batch.scenes()[a.scene as usize].obstacles.len());
    let zero = F64s::splat(0.0);
    let mut c = Chunk {
        batch,
        agents,
        queued: 0,
        results: vec![None; agents.len()],
        world: LaneWorld::new(m),
        lanes: Lanes {
            x: [zero; N],
            t: zero,
            next_event: zero,
            active: Mask::none(),
            slot: [0; W],
            stall: [StallState { anchor: [0.0; N], quiet_windows: 0 }; W],
        },
    };
    for l in 0..W {
        c.refill(l);
    }
    let one = F64s::splat(1.0);
    let minus_two = F64s::splat(-2.0);
    while c.lanes.active.any() {
        let w = &c.world;
        let x = c.lanes.x;
        // The outcome test's quantities (`outcome_at`).
        let mut dt = [zero; N];
        let mut r2 = zero;
        for d in 0..N {
            dt[d] = x[d] - w.target[d];
            let v = dt[d] * w.tol_scale;
            r2 = r2 + v * v;
        }
        let converged = r2.lt(w.tol_scaled_sq);
        let mut d0 = [zero; N];
        let mut s0 = zero;
        for d in 0..N {
            d0[d] = x[d] - w.center0[d];
            s0 = s0 + d0[d] * d0[d];
        }
        let b0 = w.radius0_sq - s0;
        let outside = b0.le(zero);
        // Lanes with an unpaired product (see `pair_reciprocal`; in worlds of sensible size
        // none has one) take the oracle's other branch in a second pass; idle lanes, whose
        // values nobody reads, do not ask for it.
        let mut obs = obstacle_sums::<N, NAV, false>(&x, w);
        if !(obs.paired | !c.lanes.active).all() {
            obs = obstacle_sums::<N, NAV, true>(&x, w);
        }
        let ObstacleSums { mut rep, mut pm, mut pe, .. } = obs;
        let outside = outside | obs.inside;
        if OUTER {
            let q0 = one / b0;
            for i in 0..N {
                rep[i] = if NAV { rep[i] + (minus_two * d0[i]) * q0 } else { rep[i] - d0[i] * q0 };
            }
            (pm, pe) = scaled_mul(pm, pe, q0);
        }
        // `f0` and the rest of `field_h`.
        let mut qd = [zero; N];
        for i in 0..N {
            for j in 0..N {
                qd[i] = qd[i] + w.q[i][j] * dt[j];
            }
        }
        let mut f = zero;
        for j in 0..N {
            f = f + dt[j] * qd[j];
        }
        let coef = f * w.inv_k;
        let mut h = [zero; N];
        for i in 0..N {
            h[i] = (if NAV { minus_two * qd[i] } else { -dt[i] }) + coef * rep[i];
        }
        // `normalized_step`.
        let eps_p = eps_over_p(w.eps, pm, pe);
        let mut hh = zero;
        for i in 0..N {
            hh = hh + h[i] * h[i];
        }
        let s = w.eta / (hh.sqrt() + eps_p);
        let mut moved = [zero; N];
        for i in 0..N {
            moved[i] = x[i] + s * h[i];
        }
        // A lane whose sum of squares left f64's normal range (never in worlds of ordinary
        // size) steps as the oracle's `normalized_step` does, with `|h|` scaled.
        let abnormal =
            c.lanes.active & !(hh.ge(F64s::splat(f64::MIN_POSITIVE)) & hh.le(F64s::splat(f64::MAX)));
        if abnormal.any() {
            for l in 0..W {
                if abnormal.get(l) {
                    let xl: [f64; N] = std::array::from_fn(|d| x[d].0[l]);
                    let hl: [f64; N] = std::array::from_fn(|d| h[d].0[l]);
                    let y = field::normalized_step(&xl, &hl, eps_p.0[l], w.eta.0[l]);
                    for d in 0..N {
                        moved[d].0[l] = y[d];
                    }
                }
            }
        }

        let event = c.lanes.active & (converged | outside | c.lanes.t.eq(c.lanes.next_event));
        let mut step = c.lanes.active & !event;
        if event.any() {
            for l in 0..W {
                if event.get(l) {
                    let steps = c.decide(l);
                    step.set(l, steps);
                }
            }
        }
        for d in 0..N {
            c.lanes.x[d] = step.select(moved[d], c.lanes.x[d]);
        }
        c.lanes.t = step.select(c.lanes.t + one, c.lanes.t);
    }
    c.results.into_iter().map(|r| r.expect("every agent of a chunk ends with a result")).collect()
}
