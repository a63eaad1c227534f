//! The critical k over the paper's random worlds (`navfield sweep --critical-k`): for each
//! trial's world and each field, k* — the smallest k above which the only stable equilibrium
//! in free space is the target — as `continuation::continue_in_k` finds it over the scanned
//! values of k, its windows of spurious stability, and per (field, m) the quartiles of k*, the
//! share of worlds with k* below 20, 40 and 60, the share whose count of spurious stable
//! equilibria is not monotone in k, and the lengths of the windows.
//!
//! The worlds are those of the flow sweep for the same (seed, m, trial); the rows go through
//! the same journal, manifests, shards and merge (`Row`). k* counts equilibria only: starts the
//! corrected field without its outer barrier loses through the workspace boundary are no
//! equilibria, so they do not raise k*.

use rayon::prelude::*;

use super::generator::paper_world;
use super::plan::RowKey;
use super::plan::{SweepField, SweepPlan, Unit};
use super::trials::Row;
use crate::continuation::{CriticalK, Method, continue_in_k};
use crate::{Error, Result};

/// The thresholds the summary reports the share of worlds below, after the paper's k values.
pub const THRESHOLDS: [f64; 3] = [20.0, 40.0, 60.0];

/// Units per journal append: 16 worlds keep two cores busy for about a minute, so an
/// interruption loses little.
pub const CRITICAL_CHUNK: usize = 16;

/// One (trial, field) of a critical-k sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalRow {
    /// The world's number of obstacles.
    pub m: u32,
    /// The field whose k* this is.
    pub field: SweepField,
    /// The trial: with the seed and m, it decides the world (`paper_world`).
    pub trial: u32,
    /// k* over the sweep's values of k: bisected, at or below the first k, or none up to
    /// the last.
    pub critical: CriticalK,
    /// Spurious stable equilibria (stable branches other than the target's) that exist
    /// somewhere in the scanned range, also those that live only between two scanned values.
    pub spurious_stable: u32,
    /// The world's target `x*`.
    pub target: [f64; 2],
    /// The second eigenvalue of the world's `Q = diag(1, lambda)`.
    pub lambda: f64,
    /// Whether the branches came from the traced curves; false where `continue_in_k` fell
    /// back to the search at every scanned k (`Method::Scan`), which sees only the windows
    /// that hold a scanned k.
    pub traced: bool,
    /// How many times the count of spurious stable equilibria rises with k above the first
    /// scanned value (`Continuation::spurious_rises`): 0 where it is monotone.
    pub rises: u32,
    /// The windows of spurious stability within the scanned range, in order
    /// (`Continuation::spurious_windows`).
    pub windows: Vec<[f64; 2]>,
}

const HEADER: &str =
    "m,field,trial,status,k_star,spurious_stable,target_x,target_y,lambda,method,rises,windows";

/// The windows column: `lo:hi` per window, `;` between them, empty where there is none.
fn windows_text(windows: &[[f64; 2]]) -> String {
    windows.iter().map(|[lo, hi]| format!("{lo:?}:{hi:?}")).collect::<Vec<_>>().join(";")
}

fn parse_windows(s: &str) -> Option<Vec<[f64; 2]>> {
    if s.is_empty() {
        return Some(Vec::new());
    }
    s.split(';')
        .map(|w| {
            let (lo, hi) = w.split_once(':')?;
            let (lo, hi) = (lo.parse::<f64>().ok()?, hi.parse::<f64>().ok()?);
            (lo.is_finite() && hi.is_finite() && lo < hi).then_some([lo, hi])
        })
        .collect()
}

impl CriticalRow {
    /// The status column: `found` (bisected between two scanned values), `at-or-below` (no
    /// spurious stable equilibrium even at the first k, which k_star then holds) or `none`
    /// (one remains at the last k; k_star is empty).
    pub fn status(&self) -> &'static str {
        match self.critical {
            CriticalK::At(_) => "found",
            CriticalK::AtOrBelow(_) => "at-or-below",
            CriticalK::NoneUpTo(_) => "none",
        }
    }
}

impl Row for CriticalRow {
    fn header(_with_eta: bool) -> String {
        HEADER.to_string()
    }

    fn key(&self) -> RowKey {
        RowKey { m: self.m, trial: self.trial, field: self.field, k: 0.0, eta: 0.0 }
    }

    fn line(&self, _with_eta: bool) -> String {
        let k = match self.critical {
            CriticalK::At(k) | CriticalK::AtOrBelow(k) => format!("{k:?}"),
            CriticalK::NoneUpTo(_) => String::new(),
        };
        format!(
            "{},{},{},{},{k},{},{:?},{:?},{:?},{},{},{}",
            self.m,
            self.field.name(),
            self.trial,
            self.status(),
            self.spurious_stable,
            self.target[0],
            self.target[1],
            self.lambda,
            if self.traced { "curves" } else { "scan" },
            self.rises,
            windows_text(&self.windows)
        )
    }

    /// A `none` row's k_max is the sweep's last k, which the manifest holds.
    fn parse(line: &str, k: &[f64], _eta: &[f64]) -> Option<CriticalRow> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 12 {
            return None;
        }
        let num = |i: usize| f[i].parse::<f64>().ok().filter(|v| v.is_finite());
        let critical = match (f[3], f[4]) {
            ("found", _) => CriticalK::At(num(4)?),
            ("at-or-below", _) => CriticalK::AtOrBelow(num(4)?),
            ("none", "") => CriticalK::NoneUpTo(*k.last()?),
            _ => return None,
        };
        Some(CriticalRow {
            m: f[0].parse().ok()?,
            field: SweepField::parse(f[1]).ok()?,
            trial: f[2].parse().ok()?,
            critical,
            spurious_stable: f[5].parse().ok()?,
            target: [num(6)?, num(7)?],
            lambda: num(8)?,
            traced: match f[9] {
                "curves" => true,
                "scan" => false,
                _ => return None,
            },
            rises: f[10].parse().ok()?,
            windows: parse_windows(f[11])?,
        })
    }
}

/// k* of every field of every unit (but the keys `skip` names), over the plan's k values;
/// rows in canonical order. Worlds and fields run in parallel: each is independent.
pub fn run_critical_units(
    plan: &SweepPlan,
    units: &[Unit],
    skip: &dyn Fn(&RowKey) -> bool,
) -> Result<Vec<CriticalRow>> {
    let mut jobs = Vec::new();
    for u in units {
        let pw = paper_world(plan.seed, u.m, u.trial)?;
        for &field in &plan.fields {
            let key = RowKey { m: u.m, trial: u.trial, field, k: 0.0, eta: 0.0 };
            if !skip(&key) {
                jobs.push((*u, field, pw.clone()));
            }
        }
    }
    let mut rows: Vec<CriticalRow> = jobs
        .par_iter()
        .map(|(u, field, pw)| {
            let c = continue_in_k(&pw.world, &field.field(plan.ks[0]), &plan.ks, None, &|_| {})?;
            let windows = c.spurious_windows();
            let spurious_stable = c.branches.iter().filter(|b| !b.target && b.unstable == 0).count();
            Ok(CriticalRow {
                m: u.m,
                field: *field,
                trial: u.trial,
                critical: c.critical_k.clone(),
                spurious_stable: spurious_stable as u32,
                target: [pw.world.target[0], pw.world.target[1]],
                lambda: pw.lambda,
                traced: c.method == Method::Curves,
                rises: c.spurious_rises().len() as u32,
                windows,
            })
        })
        .collect::<Result<_>>()?;
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    Ok(rows)
}

/// The statistics of k* for one (field, m).
#[derive(Clone, Debug, PartialEq)]
pub struct CriticalCell {
    /// The field of the cell's rows.
    pub field: SweepField,
    /// The number of obstacles of the cell's worlds.
    pub m: u32,
    /// Worlds in the cell, one row each.
    pub trials: usize,
    /// Worlds whose k* was bisected between two scanned values (status `found`).
    pub found: usize,
    /// Worlds with no spurious stable equilibrium even at the first k (status
    /// `at-or-below`).
    pub at_or_below: usize,
    /// Worlds where a spurious stable equilibrium remains at the last k (status `none`).
    pub none: usize,
    /// The first quartile, median and third quartile of k*, where an `at-or-below` world
    /// counts at the first k (an upper bound) and a `none` world as infinite (k* > k_max).
    pub quartiles: [f64; 3],
    /// The share of worlds with k* below each of `THRESHOLDS`; `None` where some world's k*
    /// is not known to be on either side (a threshold above k_max, or not above the first k).
    pub below: [Option<f64>; 3],
    /// Worlds whose count of spurious stable equilibria is not monotone in k: it rises
    /// somewhere above the first k.
    pub non_monotone: usize,
    /// Windows of spurious stability in all the cell's worlds.
    pub windows: usize,
    /// The lengths of the windows inside the range (opened by a birth above the first k and
    /// closed by a death below the last), whose whole length the range shows, in increasing
    /// order.
    pub inside: Vec<f64>,
    /// Windows that contain none of the scanned values of k: a search at those values alone
    /// misses them.
    pub between_ks: usize,
    /// Worlds whose branches came from the search at every scanned k, not from the traced
    /// curves (`CriticalRow::traced`).
    pub scanned: usize,
}

impl CriticalCell {
    /// The first quartile, median and third quartile of the lengths of the windows inside
    /// the range; NaN where there is none.
    pub fn window_quartiles(&self) -> [f64; 3] {
        [0.25, 0.5, 0.75].map(|p| quantile(&self.inside, p))
    }

    /// Windows inside the range shorter than `length` in k.
    pub fn inside_shorter_than(&self, length: f64) -> usize {
        self.inside.partition_point(|l| *l < length)
    }
}

/// Quantile `p` of sorted `v` by linear interpolation between order statistics (numpy's
/// default); infinite where it reaches an infinite value.
pub fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * p;
    let (lo, frac) = (h.floor() as usize, h - h.floor());
    if frac == 0.0 || lo + 1 >= v.len() {
        return v[lo];
    }
    if v[lo + 1].is_infinite() {
        return f64::INFINITY;
    }
    v[lo] + frac * (v[lo + 1] - v[lo])
}

/// The cells of `rows` per (field, m), in that order. `ks`: the scanned values of k.
pub fn critical_cells(rows: &[CriticalRow], ks: &[f64]) -> Result<Vec<CriticalCell>> {
    let (Some(&k_first), Some(&k_max)) = (ks.first(), ks.last()) else {
        return Err(Error::Input("a critical-k sweep needs at least one value of k".into()));
    };
    let mut keys: Vec<(SweepField, u32)> = rows.iter().map(|r| (r.field, r.m)).collect();
    keys.sort();
    keys.dedup();
    Ok(keys
        .into_iter()
        .map(|(field, m)| {
            let these: Vec<&CriticalRow> = rows.iter().filter(|r| r.field == field && r.m == m).collect();
            let count = |s: &str| these.iter().filter(|r| r.status() == s).count();
            let mut values: Vec<f64> = these
                .iter()
                .map(|r| match r.critical {
                    CriticalK::At(k) | CriticalK::AtOrBelow(k) => k,
                    CriticalK::NoneUpTo(_) => f64::INFINITY,
                })
                .collect();
            values.sort_by(f64::total_cmp);
            let windows: Vec<[f64; 2]> = these.iter().flat_map(|r| r.windows.iter().copied()).collect();
            let mut inside: Vec<f64> = windows
                .iter()
                .filter(|[lo, hi]| *lo > k_first && *hi < k_max)
                .map(|[lo, hi]| hi - lo)
                .collect();
            inside.sort_by(f64::total_cmp);
            let between_ks =
                windows.iter().filter(|[lo, hi]| !ks.iter().any(|k| (*lo..=*hi).contains(k))).count();
            let n = these.len();
            let below = THRESHOLDS.map(|t| {
                let unknown = (t > k_max && count("none") > 0) || (t <= k_first && count("at-or-below") > 0);
                (!unknown).then(|| values.iter().filter(|v| **v < t).count() as f64 / n as f64)
            });
            CriticalCell {
                field,
                m,
                trials: n,
                found: count("found"),
                at_or_below: count("at-or-below"),
                none: count("none"),
                quartiles: [0.25, 0.5, 0.75].map(|p| quantile(&values, p)),
                below,
                non_monotone: these.iter().filter(|r| r.rises > 0).count(),
                windows: windows.len(),
                inside,
                between_ks,
                scanned: these.iter().filter(|r| !r.traced).count(),
            }
        })
        .collect())
}

/// The summary CSV: one line per (field, m); an infinite quartile is `inf` (above k_max), an
/// undecided share empty, and the quartiles of window lengths empty where no window lies
/// inside the range.
pub fn critical_summary_csv(cells: &[CriticalCell]) -> String {
    let mut s = String::from("m,field,trials,found,at_or_below,none,k_star_q1,k_star_median,k_star_q3");
    for t in THRESHOLDS {
        s.push_str(&format!(",share_below_{t}"));
    }
    s.push_str(",non_monotone,windows,windows_inside,window_q1,window_median,window_q3,windows_below_1,windows_between_ks,scanned\n");
    for c in cells {
        let [q1, q2, q3] = c.quartiles;
        s.push_str(&format!(
            "{},{},{},{},{},{},{q1:.6},{q2:.6},{q3:.6}",
            c.m,
            c.field.name(),
            c.trials,
            c.found,
            c.at_or_below,
            c.none
        ));
        for b in c.below {
            s.push(',');
            if let Some(b) = b {
                s.push_str(&format!("{b:.6}"));
            }
        }
        s.push_str(&format!(",{},{},{}", c.non_monotone, c.windows, c.inside.len()));
        for q in c.window_quartiles() {
            s.push(',');
            if q.is_finite() {
                s.push_str(&format!("{q:.6}"));
            }
        }
        s.push_str(&format!(",{},{},{}\n", c.inside_shorter_than(1.0), c.between_ks, c.scanned));
    }
    s
}
