//! What a refined basin map records of its making (`refine` makes it): the parameters, the
//! levels, the audit, and the computed pixel each pixel's label came from. Apart from the
//! refinement itself so that a map (`basin`) can carry it without importing the algorithm.

use crate::{Error, Result};

/// How a map is refined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineParams {
    /// Pixels between the coarsest level's samples: a power of two from 2 to 256.
    pub spacing: u32,
    /// A block is refined when a block within this many blocks of it (1 to 8) has another
    /// label or holds an edge.
    pub margin: u32,
    /// The share of the inherited pixels the audit runs, in (0, 1].
    pub audit_share: f64,
    /// Seeds the audit's choice of pixels.
    pub audit_seed: u64,
}

impl Default for RefineParams {
    /// Spacing 8 and margin 1: on the shipped and generated worlds these reproduced the exact
    /// maps on every pixel for 5.5-8.6% of their agent-steps at 1024²; margin 2 cost half as
    /// much again, spacing 16 saved under a tenth (BENCHMARKS.md). The audit's 1% costs
    /// about 1% of the exact map's work.
    fn default() -> Self {
        RefineParams { spacing: 8, margin: 1, audit_share: 0.01, audit_seed: 0 }
    }
}

impl RefineParams {
    /// Refuses parameters out of range (the spacing a power of two from 2 to 256, the
    /// margin 1 to 8, the audit share in `(0, 1]`) with an `Error::Input` naming the value.
    pub fn check(&self) -> Result<()> {
        if !(2..=256).contains(&self.spacing) || !self.spacing.is_power_of_two() {
            return Err(Error::Input(format!(
                "the refinement's coarse spacing must be a power of two from 2 to 256, found {}",
                self.spacing
            )));
        }
        if !(1..=8).contains(&self.margin) {
            return Err(Error::Input(format!(
                "the refinement's margin must be 1 to 8 blocks, found {}",
                self.margin
            )));
        }
        if !(self.audit_share > 0.0 && self.audit_share <= 1.0) {
            return Err(Error::Input(format!(
                "the refinement's audit share must be in (0, 1], found {}",
                self.audit_share
            )));
        }
        Ok(())
    }
}

/// One level of a refinement: its sample spacing and how many pixels it ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// The spacing of the samples this level ran: the coarse spacing at the first level,
    /// then half the previous one's, down to 1.
    pub spacing: u32,
    /// Pixels whose flow this level ran, inherited corners of split blocks included.
    pub computed: usize,
}

/// What the audit found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Audit {
    /// Inherited pixels chosen at random and run exactly.
    pub sample: usize,
    /// Those whose label differed from the inherited one.
    pub mismatches: usize,
    /// Pixels run around the mismatches, and how many of them had been inherited wrongly.
    pub around: usize,
    /// Of the pixels run around the mismatches, those whose inherited label was wrong; each
    /// starts another round of runs around it.
    pub corrected: usize,
}

/// How a refined map was made: parameters, levels, audit, and each pixel's source.
#[derive(Clone, Debug)]
pub struct Refinement {
    /// The parameters the map was refined with.
    pub params: RefineParams,
    /// Each level, coarsest first.
    pub levels: Vec<Level>,
    /// What the audit found.
    pub audit: Audit,
    /// The grid's width, to find a pixel's source.
    pub(crate) width: usize,
    /// Per pixel, where the computed pixel whose label it carries lies (`Sources`).
    pub(crate) sources: Sources,
}

/// Each pixel's source, one byte a pixel: an inherited pixel's label comes from the corner
/// of the block it was inherited in, and that corner's from the corner of a block around it
/// at a coarser level, so a pixel's source is always the top-left corner of the aligned
/// block of side `2^level` that holds it, `level` 0 where the pixel was computed (a u32
/// index per pixel would take 268 MB more at 8192²).
#[derive(Clone, Debug)]
pub(crate) struct Sources(pub(crate) Vec<u8>);

/// Not yet labelled, in `Sources`.
pub(crate) const UNKNOWN: u8 = u8::MAX;

impl Sources {
    pub(crate) fn computed(&self, i: usize) -> bool {
        self.0[i] == 0
    }

    /// The computed pixel pixel `i` of a grid `w` wide carries the label of.
    pub(crate) fn of(&self, i: usize, w: usize) -> usize {
        let mask = !((1usize << self.0[i]) - 1);
        ((i / w) & mask) * w + ((i % w) & mask)
    }
}

impl Refinement {
    /// Pixels whose flow was run, at any level or by the audit; every other pixel was
    /// inherited.
    pub fn computed_pixels(&self) -> usize {
        self.sources.0.iter().filter(|&&l| l == 0).count()
    }

    /// The computed pixel whose label pixel `i` carries (itself where it was computed).
    pub fn source_of(&self, i: usize) -> usize {
        self.sources.of(i, self.width)
    }

    /// The record summaries carry.
    pub fn record(&self) -> serde_json::Value {
        let levels: Vec<serde_json::Value> = self
            .levels
            .iter()
            .map(|l| serde_json::json!({ "spacing": l.spacing, "computed": l.computed }))
            .collect();
        let computed = self.computed_pixels();
        serde_json::json!({
            "method": "coarse-to-fine: a block is refined when the blocks within the margin hold more than one label (outcome with attractor or obstacle; invalid-start counts) or an edge of the free space; unrefined blocks pass their top-left sample's label on",
            "coarse_spacing": self.params.spacing,
            "margin": self.params.margin,
            "levels": levels,
            "computed_pixels": computed,
            "inherited_pixels": self.sources.0.len() - computed,
            "inherited_pixels_rule": "steps 0, final NaN, computed 0; label, attractor and obstacle those of the computed pixel they inherited from; the picture shades an inherited target-basin pixel by steps interpolated bilinearly between the target-basin corners of the block it was inherited in",
            "audit": {
                "share": self.params.audit_share,
                "seed": self.params.audit_seed,
                "sample": self.audit.sample,
                "mismatches": self.audit.mismatches,
                "mismatch_rate": self.audit.mismatches as f64 / self.audit.sample.max(1) as f64,
                "run_around_mismatches": self.audit.around,
                "corrected_pixels": self.audit.corrected,
            },
        })
    }
}
