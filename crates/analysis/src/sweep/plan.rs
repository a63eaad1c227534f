//! What a sweep runs: obstacle counts, trials, fields, k and eta values, and how its trials
//! split into shards. A trial's world depends only on (seed, m, trial index).

use std::cmp::Ordering;

use crate::{Error, Result};
use navfield_math::field::{Field, FieldKind};
use navfield_math::flow::FlowParams;
use navfield_math::numbers::fmt;

/// A field as a sweep names it: the paper's two, and the corrected field with the outer
/// barrier (our extension, docs/guide/src/math.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SweepField {
    /// `navigation`: the Rimon–Koditschek function's gradient dynamics, with the outer
    /// barrier (its default, as in the paper).
    Navigation,
    /// `corrected`: the paper's curvature-corrected dynamics, without the outer barrier
    /// (its default, as in the paper).
    Corrected,
    /// `corrected+outer`: the corrected dynamics with the outer barrier `beta0`, our
    /// extension.
    CorrectedOuter,
}

impl SweepField {
    /// Every sweep field, in the order rows and cells sort by.
    pub const ALL: [SweepField; 3] =
        [SweepField::Navigation, SweepField::Corrected, SweepField::CorrectedOuter];

    /// The name `--fields` takes and the files' `field` column holds.
    pub fn name(self) -> &'static str {
        match self {
            SweepField::Navigation => "navigation",
            SweepField::Corrected => "corrected",
            SweepField::CorrectedOuter => "corrected+outer",
        }
    }

    /// The field named `s` (as `name` writes it); any other name is an `Error::Input`
    /// listing the three.
    pub fn parse(s: &str) -> Result<SweepField> {
        SweepField::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            Error::Input(format!("unknown field '{s}' (expected navigation, corrected or corrected+outer)"))
        })
    }

    /// The field to run at `k`, with the outer barrier this sweep field names.
    pub fn field(self, k: f64) -> Field {
        match self {
            SweepField::Navigation => Field::new(FieldKind::Navigation, None, k),
            SweepField::Corrected => Field::new(FieldKind::Corrected, None, k),
            SweepField::CorrectedOuter => Field::new(FieldKind::Corrected, Some(true), k),
        }
    }
}

/// A sweep's defaults, for every front end: the paper's obstacle counts, its values of k
/// (a flow sweep's), the scanned k of a critical-k sweep, its step size, every field.
pub const DEFAULT_M: &str = "2..7";
/// The paper's values of k (a flow sweep).
pub const DEFAULT_K: &str = "20,40,60";
/// The scanned values of a critical-k sweep.
pub const DEFAULT_CRITICAL_K: &str = "1..100:1";
/// The paper's step size.
pub const DEFAULT_ETA: &str = "0.01";
/// Every field.
pub const DEFAULT_FIELDS: &str = "navigation,corrected,corrected+outer";

/// A sweep's fields from their names, in the plan's canonical order without repeats.
pub fn parse_fields<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Vec<SweepField>> {
    let mut fields: Vec<SweepField> =
        names.into_iter().map(|f| SweepField::parse(f.trim())).collect::<Result<_>>()?;
    fields.sort();
    fields.dedup();
    Ok(fields)
}

/// Parses `a,b,c`, `lo..hi` (step 1) or `lo..hi:step` (inclusive, the step landing on hi),
/// sorted and without repeats: the one parser of value ranges
/// (`navfield_math::numbers::parse_values`), for the flag `--{what}`.
pub fn parse_values(what: &str, s: &str) -> Result<Vec<f64>> {
    navfield_math::numbers::parse_values(s).map_err(|e| Error::Input(format!("--{what} '{s}': {e}")))
}

/// The sweep: every field x k x eta for every trial of every m.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPlan {
    /// The seed of every trial's world: with (m, trial) it decides the world, whatever the
    /// shard or backend.
    pub seed: u64,
    /// The obstacle counts m; each runs `trials` worlds.
    pub ms: Vec<u32>,
    /// Trials per m: trial indices `0..trials`.
    pub trials: u32,
    /// The fields every world runs, paired: each with the same world and start.
    pub fields: Vec<SweepField>,
    /// The values of k: variants of a flow sweep, the scanned range of a critical-k sweep.
    pub ks: Vec<f64>,
    /// The step sizes eta, each a variant of a flow sweep.
    pub etas: Vec<f64>,
    /// eps, max_steps and stall; eta comes from `etas`, tol from `tol` (default: eta).
    pub flow: FlowParams,
    /// The success radius around the target; `None`: each variant's eta.
    pub tol: Option<f64>,
    /// A critical-k sweep: per trial and field, the critical k over the scanned values `ks`
    /// (`sweep::critical`); no flow is run, so the flow parameters decide nothing.
    pub critical_k: bool,
}

/// One (m, trial): a world with its start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Unit {
    /// The world's number of obstacles.
    pub m: u32,
    /// The trial index within m, from 0.
    pub trial: u32,
}

/// One agent of a unit: a field, a k and an eta.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// The field the agent follows.
    pub field: SweepField,
    /// The field's k (0 in a critical-k sweep's row keys, whose rows cover every k).
    pub k: f64,
    /// The step size (0 in a critical-k sweep's row keys).
    pub eta: f64,
}

impl SweepPlan {
    /// Refuses, with an `Error::Input`, a plan with no m, k, eta or field, no trials, a k
    /// that is not positive, or an eta that makes invalid flow parameters
    /// (`FlowParams::problem`).
    pub fn check(&self) -> Result<()> {
        if self.ms.is_empty() || self.ks.is_empty() || self.etas.is_empty() || self.fields.is_empty() {
            return Err(Error::Input("a sweep needs at least one m, k, eta and field".into()));
        }
        if self.trials == 0 {
            return Err(Error::Input("--trials must be at least 1".into()));
        }
        if let Some(k) = self.ks.iter().find(|k| k.is_nan() || **k <= 0.0) {
            return Err(Error::Input(format!("--k values must be positive, found {}", fmt(*k))));
        }
        for &eta in &self.etas {
            if let Some(p) = self.flow_for(eta).problem() {
                return Err(Error::Input(p));
            }
        }
        Ok(())
    }

    /// The flow parameters of the variants with step size `eta`: the plan's `flow`, with
    /// `tol` where given, else eta.
    pub fn flow_for(&self, eta: f64) -> FlowParams {
        FlowParams { eta, tol: self.tol.unwrap_or(eta), ..self.flow }
    }

    /// Every unit in canonical order: m, then trial.
    pub fn units(&self) -> Vec<Unit> {
        self.ms.iter().flat_map(|&m| (0..self.trials).map(move |trial| Unit { m, trial })).collect()
    }

    /// The units of shard `i` of `n`: every n-th unit from the i-th.
    pub fn shard_units(&self, shard: Option<(u32, u32)>) -> Vec<Unit> {
        let all = self.units();
        match shard {
            None => all,
            Some((i, n)) => {
                all.into_iter().enumerate().filter(|(u, _)| *u as u32 % n == i).map(|(_, u)| u).collect()
            }
        }
    }

    /// Draws the first world of every m the shard runs, so that an m whose obstacles do not
    /// fit the workspace is refused before any work starts.
    pub fn check_worlds(&self, shard: Option<(u32, u32)>) -> Result<()> {
        let units = self.shard_units(shard);
        for &m in &self.ms {
            if let Some(u) = units.iter().find(|u| u.m == m) {
                super::generator::paper_world(self.seed, u.m, u.trial)?;
            }
        }
        Ok(())
    }

    /// The keys of the rows `units` give, in canonical order: one per variant for a flow
    /// sweep; one per field for a critical-k sweep, whose rows cover the whole range of k and
    /// so have k and eta keys of 0.
    pub fn row_keys(&self, units: &[Unit]) -> Vec<RowKey> {
        let variants = if self.critical_k {
            self.fields.iter().map(|&field| Variant { field, k: 0.0, eta: 0.0 }).collect()
        } else {
            self.variants()
        };
        let mut keys: Vec<RowKey> = units
            .iter()
            .flat_map(|u| {
                variants.iter().map(move |v| RowKey {
                    m: u.m,
                    trial: u.trial,
                    field: v.field,
                    k: v.k,
                    eta: v.eta,
                })
            })
            .collect();
        keys.sort_by(|a, b| a.canonical_cmp(b));
        keys
    }

    /// Units per run of the sweep on `backend`: each unit is an agent per variant, and a run
    /// takes as many agents as the backend takes per call (`Backend::batch_len`), so a GPU
    /// gets a sweep of the paper's size (54 000 agents) in one call and every agent of it
    /// in flight at once, not 20 000-agent calls each waiting on its slowest agent; the CPU
    /// runs 65 536 agents per call. A run is also what an interruption loses (the journal).
    pub fn units_per_run(&self, backend: &dyn navfield_engine::Backend) -> usize {
        (backend.batch_len() / self.variants().len().max(1)).max(1)
    }

    /// Every variant in canonical order: field, then k, then eta.
    pub fn variants(&self) -> Vec<Variant> {
        let mut v = Vec::new();
        for &field in &self.fields {
            for &k in &self.ks {
                for &eta in &self.etas {
                    v.push(Variant { field, k, eta });
                }
            }
        }
        v
    }
}

/// The obstacle counts of a sweep from the values given for m: whole numbers from 0 to 1000.
pub fn obstacle_counts(values: &[f64]) -> Result<Vec<u32>> {
    values
        .iter()
        .map(|&v| {
            if v >= 0.0 && v.fract() == 0.0 && v <= 1000.0 {
                Ok(v as u32)
            } else {
                Err(Error::Input(format!("--m values are whole numbers from 0 to 1000, found {}", fmt(v))))
            }
        })
        .collect()
}

/// Parses `I/N` with 0 <= I < N.
pub fn parse_shard(s: &str) -> Result<(u32, u32)> {
    let bad = || Error::Input(format!("--shard '{s}': expected I/N with 0 <= I < N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u32, u32) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// A row's position in the canonical order: m, trial, field, k, eta.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowKey {
    /// The world's number of obstacles.
    pub m: u32,
    /// The trial index within m.
    pub trial: u32,
    /// The field the row's agent followed.
    pub field: SweepField,
    /// The field's k; 0 for a critical-k row, which covers every k.
    pub k: f64,
    /// The step size; 0 for a critical-k row.
    pub eta: f64,
}

impl RowKey {
    /// The order of the rows in every trials file: m, trial, field (in `SweepField::ALL`
    /// order), then k and eta by `f64::total_cmp`.
    pub fn canonical_cmp(&self, other: &RowKey) -> Ordering {
        (self.m, self.trial, self.field)
            .cmp(&(other.m, other.trial, other.field))
            .then(self.k.total_cmp(&other.k))
            .then(self.eta.total_cmp(&other.eta))
    }
}
