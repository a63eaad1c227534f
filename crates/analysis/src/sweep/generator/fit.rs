//! The generator's overlap rule, answered fast. A draw is redrawn while it meets an earlier
//! obstacle; near the densest m almost every draw meets one, and the exact Perram–Wertheim
//! test (`navfield_math::geometry::disjoint`) costs tens of microseconds. Two sufficient
//! tests on the line through the centres settle nearly every pair in a few flops, and only
//! the pairs they leave open go to the exact test, so the answer, and with it every world,
//! is the exact test's (tests/navfield/generator.rs holds the two to each other).

/// Relative margin of the sufficient tests: far above their rounding (a few ulps), far below
/// anything that changes a verdict, so a pair this close to touching goes to the exact test.
const MARGIN: f64 = 1e-9;

/// A 2-D ellipse `(x - c)^T M (x - c) <= 1` with `M` and `M^-1` as `[xx, xy, yy]`.
pub struct Ellipse {
    center: [f64; 2],
    m: [f64; 3],
    m_inv: [f64; 3],
}

/// What the sufficient tests say about a pair.
#[derive(Debug, PartialEq)]
pub enum Verdict {
    /// Surely disjoint: their shadows on the centre line do not meet.
    Disjoint,
    /// Surely overlapping: they cover the centre line between them together.
    Overlap,
    /// Left to the exact test.
    Unsure,
}

impl Ellipse {
    /// The ellipse with semi-axis `a` along `(cos theta, sin theta)` and `b` across it: the
    /// convention of `semi_axes` and `rotation_deg` in a world file.
    pub fn new(center: [f64; 2], a: f64, b: f64, theta_deg: f64) -> Self {
        let (s, c) = theta_deg.to_radians().sin_cos();
        let sym = |p: f64, q: f64| [p * c * c + q * s * s, (p - q) * c * s, p * s * s + q * c * c];
        Ellipse { center, m: sym(1.0 / (a * a), 1.0 / (b * b)), m_inv: sym(a * a, b * b) }
    }

    /// The pair's verdict from the centre line `d`: the ellipses are disjoint when their
    /// shadows on `d`, of half-widths `sqrt(d^T M^-1 d) / |d|`, do not meet; they overlap when
    /// the pieces of the segment between the centres that each covers, `1 / sqrt(d^T M d)`
    /// of it, do.
    pub fn verdict(&self, other: &Ellipse) -> Verdict {
        let d = [other.center[0] - self.center[0], other.center[1] - self.center[1]];
        let form = |m: &[f64; 3]| m[0] * d[0] * d[0] + 2.0 * m[1] * d[0] * d[1] + m[2] * d[1] * d[1];
        let dd = d[0] * d[0] + d[1] * d[1];
        if dd == 0.0 {
            return Verdict::Overlap;
        }
        if form(&self.m_inv).sqrt() + form(&other.m_inv).sqrt() < dd * (1.0 - MARGIN) {
            Verdict::Disjoint
        } else if 1.0 / form(&self.m).sqrt() + 1.0 / form(&other.m).sqrt() > 1.0 + MARGIN {
            Verdict::Overlap
        } else {
            Verdict::Unsure
        }
    }
}

/// The placed obstacles whose pair with the candidate `shape` the sufficient tests leave
/// open, for the exact test to decide; `None` when one surely overlaps it, so that the draw
/// is rejected without any exact test.
pub(super) fn unsure_pairs<T>(shape: &Ellipse, placed: &[(Ellipse, T)]) -> Option<Vec<usize>> {
    let mut unsure = Vec::new();
    for (i, (p, _)) in placed.iter().enumerate() {
        match p.verdict(shape) {
            Verdict::Overlap => return None,
            Verdict::Unsure => unsure.push(i),
            Verdict::Disjoint => {}
        }
    }
    Some(unsure)
}
