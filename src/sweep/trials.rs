//! Running a sweep's trials as one batch of many worlds, and the rows of `trials.csv`:
//! formatting, parsing (for `--resume` and `merge`) and their canonical order.

use std::cmp::Ordering;

use super::generator::paper_world;
use super::manifest::SweepManifest;
use super::plan::{SweepField, SweepPlan, Unit};
use crate::engine::{Agent, Backend, Batch, Job};
use crate::error::{Error, Result};
use crate::field::Scene;
use crate::flow::Outcome;

/// One (trial, field, k, eta) of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRow {
    pub m: u32,
    pub k: f64,
    pub eta: f64,
    pub field: SweepField,
    pub trial: u32,
    pub outcome: Outcome,
    pub steps: u32,
    pub obstacle: Option<u32>,
    pub start: [f64; 2],
    pub target: [f64; 2],
    pub lambda: f64,
}

/// A row of a trials file, as the journal, `--resume` and `merge` handle it: the flow
/// sweep's [`TrialRow`] and the critical-k sweep's `CriticalRow` share one machinery.
pub trait Row: Sized {
    /// The CSV header; `with_eta`: the sweep has several values of eta.
    fn header(with_eta: bool) -> String;
    fn key(&self) -> RowKey;
    /// The CSV line (without newline), the same bytes for the same row in every run.
    fn line(&self, with_eta: bool) -> String;
    /// Parses a line written by `line` for the sweep `manifest` describes.
    fn parse(line: &str, manifest: &SweepManifest) -> Option<Self>;
}

/// The CSV header; `eta` is a column only when the sweep has several.
pub fn header(with_eta: bool) -> String {
    let mut h =
        String::from("m,k,field,trial,outcome,steps,obstacle,start_x,start_y,target_x,target_y,lambda");
    if with_eta {
        h.push_str(",eta");
    }
    h
}

/// A row's position in the canonical order: m, trial, field, k, eta.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowKey {
    pub m: u32,
    pub trial: u32,
    pub field: SweepField,
    pub k: f64,
    pub eta: f64,
}

impl RowKey {
    pub fn canonical_cmp(&self, other: &RowKey) -> Ordering {
        (self.m, self.trial, self.field)
            .cmp(&(other.m, other.trial, other.field))
            .then(self.k.total_cmp(&other.k))
            .then(self.eta.total_cmp(&other.eta))
    }
}

impl Row for TrialRow {
    fn header(with_eta: bool) -> String {
        header(with_eta)
    }

    fn key(&self) -> RowKey {
        RowKey { m: self.m, trial: self.trial, field: self.field, k: self.k, eta: self.eta }
    }

    /// Numbers in their shortest exact form, so the same row is the same bytes in every run.
    fn line(&self, with_eta: bool) -> String {
        let mut s = format!(
            "{},{:?},{},{},{},{},{},{:?},{:?},{:?},{:?},{:?}",
            self.m,
            self.k,
            self.field.name(),
            self.trial,
            self.outcome.name(),
            self.steps,
            self.obstacle.map(|o| o.to_string()).unwrap_or_default(),
            self.start[0],
            self.start[1],
            self.target[0],
            self.target[1],
            self.lambda
        );
        if with_eta {
            s.push_str(&format!(",{:?}", self.eta));
        }
        s
    }

    /// A file without an eta column has the sweep's single eta.
    fn parse(line: &str, manifest: &SweepManifest) -> Option<TrialRow> {
        let with_eta = manifest.eta.len() > 1;
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 12 + usize::from(with_eta) {
            return None;
        }
        let num = |i: usize| f[i].parse::<f64>().ok().filter(|v| v.is_finite());
        Some(TrialRow {
            m: f[0].parse().ok()?,
            k: num(1)?,
            field: SweepField::parse(f[2]).ok()?,
            trial: f[3].parse().ok()?,
            outcome: f[4].parse().ok()?,
            steps: f[5].parse().ok()?,
            obstacle: if f[6].is_empty() { None } else { Some(f[6].parse().ok()?) },
            start: [num(7)?, num(8)?],
            target: [num(9)?, num(10)?],
            lambda: num(11)?,
            eta: if with_eta { num(12)? } else { *manifest.eta.first()? },
        })
    }
}

/// Runs every variant of every unit as one batch; rows in canonical order.
pub fn run_units(
    plan: &SweepPlan,
    units: &[Unit],
    skip: &dyn Fn(&RowKey) -> bool,
    backend: &dyn Backend,
) -> Result<Vec<TrialRow>> {
    let variants = plan.variants();
    let jobs: Vec<Job> =
        variants.iter().map(|v| Job { field: v.field.field(v.k), flow: plan.flow_for(v.eta) }).collect();
    let mut scenes = Vec::new();
    let mut agents = Vec::new();
    let mut meta = Vec::new();
    for u in units {
        let pw = paper_world(plan.seed, u.m, u.trial)?;
        let scene_index = scenes.len() as u32;
        let target = [pw.world.target[0], pw.world.target[1]];
        for (j, v) in variants.iter().enumerate() {
            let key = RowKey { m: u.m, trial: u.trial, field: v.field, k: v.k, eta: v.eta };
            if skip(&key) {
                continue;
            }
            agents.push(Agent { scene: scene_index, job: j as u32, start: [pw.start[0], pw.start[1], 0.0] });
            meta.push((key, pw.start, target, pw.lambda));
        }
        scenes.push(Scene::from_world(&pw.world));
    }
    if agents.is_empty() {
        return Ok(Vec::new());
    }
    let results = backend.run(&Batch::new(scenes, jobs, agents)?)?;
    if results.len() != meta.len() {
        return Err(Error::Internal("the backend lost agents".into()));
    }
    let mut rows: Vec<TrialRow> = meta
        .into_iter()
        .zip(results)
        .map(|((key, start, target, lambda), r)| TrialRow {
            m: key.m,
            k: key.k,
            eta: key.eta,
            field: key.field,
            trial: key.trial,
            outcome: r.outcome,
            steps: r.steps,
            obstacle: r.obstacle,
            start,
            target,
            lambda,
        })
        .collect();
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    Ok(rows)
}
