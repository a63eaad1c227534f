//! The manifest beside every trials file: `OUT.json` for `OUT` (and `OUT.partial.json` for the
//! journal of a running sweep). It records everything that decides the rows — navfield's
//! version, the seed, the plan, the flow parameters, the backend — and the shard, the row
//! count and the file's SHA-256, so that `--resume` and `merge` can refuse rows made
//! differently, and a cut or edited file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
pub use crate::output::manifest_path;
use crate::output::with_suffix;
use crate::provenance::VERSION;
use navfield_analysis::sweep::plan::{SweepField, SweepPlan};
use navfield_math::flow::FlowParams;

/// Shard `index` of `count`: every `count`-th (m, trial) from the `index`-th.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: u32,
    /// How many shards the sweep is split into.
    pub count: u32,
}

/// One trials file a merged file was made from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MergedPart {
    /// The file as the merge was given it.
    pub file: String,
    /// The shard it held (`None`: the whole sweep).
    pub shard: Option<Shard>,
    /// The SHA-256 of its bytes, which its own manifest recorded.
    pub sha256: String,
}

/// What made a sweep's file (`FILE.json` beside `FILE`): the plan, the flow parameters, the
/// backend, the shard, and the file's row count and hash; what `--resume` and `merge` check
/// before they trust a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepManifest {
    /// navfield's version.
    pub navfield: String,
    /// What the file is: `sweep trials`, `sweep journal` or `sweep summary`.
    pub output: String,
    /// The command line that wrote the file, where it was a command.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command: Option<Vec<String>>,
    /// The seed of the paper's generator: a trial's world depends on (seed, m, trial) alone.
    pub seed: u64,
    /// The obstacle counts swept.
    pub m: Vec<u32>,
    /// Trials 0 to `trials - 1` of every m (a shard takes some of them).
    pub trials: u32,
    /// The fields by name (`navigation`, `corrected`, `corrected+outer`).
    pub fields: Vec<String>,
    /// The values of k, increasing.
    pub k: Vec<f64>,
    /// The step sizes eta.
    pub eta: Vec<f64>,
    /// The flow's normalization constant.
    pub eps: f64,
    /// The step budget of every trial.
    pub max_steps: u32,
    /// `None`: the success radius is each eta.
    pub tol: Option<f64>,
    /// Whether trapped agents end as `stalled` before the step budget.
    pub stall_detection: bool,
    /// A critical-k sweep (`k` are then the scanned values); absent for a flow sweep.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub critical_k: bool,
    /// The backend's identity (`Backend::identity`): what decides the results.
    pub backend: String,
    /// The backend as reported (kernel, threads), for information only.
    pub backend_name: String,
    /// The shard the file holds (`None`: the whole sweep).
    pub shard: Option<Shard>,
    /// The (m, trial) units this file covers.
    pub units: u64,
    /// The file's data rows (absent for a journal).
    pub rows: Option<u64>,
    /// The SHA-256 of the file's bytes (absent for a journal).
    pub sha256: Option<String>,
    /// For a merged file, the files it was merged from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub merged_from: Vec<MergedPart>,
}

/// The backend a critical-k sweep's manifest names.
pub const NO_BACKEND: &str = "none (f64 equilibria search, no flow)";

/// The journal a running sweep appends rows to: `OUT.partial`.
pub fn journal_path(out: &Path) -> PathBuf {
    with_suffix(out, ".partial")
}

impl SweepManifest {
    /// The manifest of `plan` run as `shard` on a backend (`None` for a critical-k sweep); rows and hash are filled in when
    /// the file is written.
    pub fn new(
        output: &str,
        plan: &SweepPlan,
        shard: Option<(u32, u32)>,
        backend: Option<&dyn navfield_engine::Backend>,
        command: Option<Vec<String>>,
    ) -> SweepManifest {
        // A critical-k sweep runs no flow: its numbers come from the f64 equilibria search
        // whatever backend was chosen, so no backend may make its files differ.
        let (identity, name) = backend
            .map_or_else(|| (NO_BACKEND.to_string(), NO_BACKEND.to_string()), |b| (b.identity(), b.name()));
        SweepManifest {
            navfield: VERSION.to_string(),
            output: output.to_string(),
            command,
            seed: plan.seed,
            m: plan.ms.clone(),
            trials: plan.trials,
            fields: plan.fields.iter().map(|f| f.name().to_string()).collect(),
            k: plan.ks.clone(),
            eta: plan.etas.clone(),
            eps: plan.flow.eps,
            max_steps: plan.flow.max_steps,
            tol: plan.tol,
            stall_detection: plan.flow.stall,
            critical_k: plan.critical_k,
            backend: identity,
            backend_name: name,
            shard: shard.map(|(index, count)| Shard { index, count }),
            units: plan.shard_units(shard).len() as u64,
            rows: None,
            sha256: None,
            merged_from: Vec::new(),
        }
    }

    /// The plan this manifest describes.
    pub fn plan(&self) -> Result<SweepPlan> {
        let fields = self.fields.iter().map(|f| SweepField::parse(f)).collect::<Result<Vec<_>, _>>()?;
        let plan = SweepPlan {
            seed: self.seed,
            ms: self.m.clone(),
            trials: self.trials,
            fields,
            ks: self.k.clone(),
            etas: self.eta.clone(),
            flow: FlowParams {
                eps: self.eps,
                max_steps: self.max_steps,
                stall: self.stall_detection,
                ..FlowParams::default()
            },
            tol: self.tol,
            critical_k: self.critical_k,
        };
        plan.check()?;
        Ok(plan)
    }

    /// The shard as `(index, count)`, as plans take it.
    pub fn shard_pair(&self) -> Option<(u32, u32)> {
        self.shard.map(|s| (s.index, s.count))
    }

    /// What differs between the runs two manifests describe, one phrase each, `self` first:
    /// every parameter that decides the rows, and the shard unless `same_sweep_only` (then
    /// only the shard count).
    pub fn differences(&self, other: &SweepManifest, same_sweep_only: bool) -> Vec<String> {
        fn list<T: std::fmt::Debug>(v: &[T]) -> String {
            let s: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            s.join(",")
        }
        let shard = |s: Option<Shard>| s.map_or("none".to_string(), |s| format!("{}/{}", s.index, s.count));
        let mut d = Vec::new();
        let mut cmp = |what: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{what} {a} against {b}"));
            }
        };
        cmp("navfield version", self.navfield.clone(), other.navfield.clone());
        let kind = |critical: bool| if critical { "critical-k" } else { "flow" }.to_string();
        cmp("sweep kind", kind(self.critical_k), kind(other.critical_k));
        cmp("seed", self.seed.to_string(), other.seed.to_string());
        cmp("m", list(&self.m), list(&other.m));
        cmp("trials", self.trials.to_string(), other.trials.to_string());
        cmp("fields", self.fields.join(","), other.fields.join(","));
        cmp("k", list(&self.k), list(&other.k));
        cmp("eta", list(&self.eta), list(&other.eta));
        cmp("eps", format!("{:?}", self.eps), format!("{:?}", other.eps));
        cmp("max-steps", self.max_steps.to_string(), other.max_steps.to_string());
        cmp(
            "tol",
            self.tol.map_or("eta".into(), |t| format!("{t:?}")),
            other.tol.map_or("eta".into(), |t| format!("{t:?}")),
        );
        cmp(
            "stall detection",
            if self.stall_detection { "on" } else { "off" }.into(),
            if other.stall_detection { "on" } else { "off" }.into(),
        );
        cmp("backend", format!("'{}'", self.backend), format!("'{}'", other.backend));
        if same_sweep_only {
            cmp(
                "shard count",
                self.shard.map_or("none".into(), |s| s.count.to_string()),
                other.shard.map_or("none".into(), |s| s.count.to_string()),
            );
        } else {
            cmp("shard", shard(self.shard), shard(other.shard));
        }
        d
    }

    /// Reads the manifest beside `file`.
    pub fn read_beside(file: &Path) -> Result<SweepManifest> {
        let path = manifest_path(file);
        if !path.exists() {
            return Err(Error::input(format!(
                "{}: no manifest {} beside it, so what made it cannot be checked",
                file.display(),
                path.display()
            )));
        }
        let text = crate::input::read_text(&path)?;
        serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("{}: not a sweep manifest ({e})", path.display())))
    }

    /// The manifest as the JSON it is written as.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}
