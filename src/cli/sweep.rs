//! `navfield sweep` and `navfield merge`: the paper's Monte Carlo study, shardable and
//! resumable.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::output::{OutputSet, is_special};
use navfield::render::formats::Format;
use navfield::sweep::files::{write_summary, write_trials};
use navfield::sweep::journal::{Journal, resumable_rows, run_sweep};
use navfield::sweep::manifest::{SweepManifest, journal_path, manifest_path};
use navfield::sweep::merge::merge_parts;
use navfield::sweep::plan::{SweepField, SweepPlan, parse_shard, parse_values};
use navfield::sweep::plot::{Against, YRange, plot_success};
use navfield::sweep::summary::{Cell, cells, smallest_k, summary_csv};
use navfield::sweep::trials::{TrialRow, header};
use navfield::{Error, FlowParams, Result};

use super::args::{BackendArgs, command_line};
use super::view::progress;

/// Run the paper's Monte Carlo study (section "Obstacles in R^2", Figure 4): random worlds
/// with m obstacles, one start each, every field and k from the same trial.
#[derive(Args, Debug)]
#[command(after_help = "Examples:
  navfield sweep --out trials.csv
  navfield sweep --m 2..7 --k 20,40,60 --trials 1000 --fields navigation,corrected,corrected+outer --out trials.csv --summary summary.csv --plot sweep.png
  navfield sweep --m 4 --k 10..200:10 --fields corrected --out k.csv --plot k.png --plot-against k
  navfield sweep --trials 1000 --shard 0/8 --out part0.csv   # then: navfield merge part*.csv --out trials.csv

Lists are a,b,c; ranges lo..hi (step 1) or lo..hi:step, inclusive. A trial's world depends
only on (seed, m, trial index), so shards merged give the unsharded output byte for byte.
Every file gets a manifest beside it (OUT.json, SUMMARY.json): navfield's version, the
command, the seed, every parameter, the backend, the shard, the row count and the file's
SHA-256. Rows are written to OUT.partial as they finish; --resume picks up from there after an
interruption, and refuses (exit 2, saying what differs) a partial file made with other
parameters, seed, backend or shard. merge refuses an incomplete or inconsistent set of
shards, and a file that does not match its manifest.")]
pub struct SweepArgs {
    /// Obstacle counts
    #[arg(long, default_value = "2..7")]
    pub m: String,
    /// Values of k
    #[arg(long, default_value = "20,40,60")]
    pub k: String,
    /// Trials per m
    #[arg(long, default_value_t = 100)]
    pub trials: u32,
    /// Fields: navigation, corrected, corrected+outer (the corrected field with the outer barrier, our extension)
    #[arg(long, default_value = "navigation,corrected,corrected+outer")]
    pub fields: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Step sizes (a list or range, like --k)
    #[arg(long, default_value = "0.01")]
    pub eta: String,
    #[arg(long, default_value_t = navfield::consts::DEFAULT_EPS)]
    pub eps: f64,
    #[arg(long, default_value_t = navfield::consts::DEFAULT_MAX_STEPS)]
    pub max_steps: u32,
    /// Success radius [default: eta]
    #[arg(long)]
    pub tol: Option<f64>,
    /// Turn off stall detection
    #[arg(long)]
    pub no_stall: bool,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub outputs: SweepOutputs,
    /// Run shard I of N (0-based): every N-th (m, trial) from the I-th
    #[arg(long)]
    pub shard: Option<String>,
    /// Keep the rows already in OUT.partial (or OUT) and run only the rest; refused when they
    /// were made with other parameters
    #[arg(long)]
    pub resume: bool,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum AgainstArg {
    M,
    K,
}

/// What `sweep` and `merge` write.
#[derive(Args, Debug)]
pub struct SweepOutputs {
    /// One row per (trial, field, k); its manifest goes to OUT.json
    #[arg(long)]
    pub out: PathBuf,
    /// Per-cell statistics as CSV (also printed), with its manifest SUMMARY.json
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// The success plot, as .png, .svg or .pdf by the extension
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// What the plot's x axis shows
    #[arg(long, value_enum, default_value = "m")]
    pub plot_against: AgainstArg,
    /// The plot's y axis: fitted to the intervals, or the full 0 to 1
    #[arg(long, value_enum, default_value = "fit")]
    pub plot_y: PlotY,
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum PlotY {
    Fit,
    Full,
}

impl SweepOutputs {
    /// Declares every file these outputs write, before any work: each must be writable and
    /// none may be an input or another output. `journal`: the sweep's journal files too.
    fn declare(&self, outputs: &mut OutputSet, journal: bool) -> Result<()> {
        let out = &self.out;
        outputs.declare("--out", out)?;
        if !is_special(out) {
            outputs.declare("--out's manifest", &manifest_path(out))?;
            if journal {
                outputs.declare("the journal", &journal_path(out))?;
                outputs.declare("the journal's manifest", &manifest_path(&journal_path(out)))?;
            }
        }
        if let Some(s) = &self.summary {
            outputs.declare("--summary", s)?;
            if !is_special(s) {
                outputs.declare("--summary's manifest", &manifest_path(s))?;
            }
        }
        if let Some(p) = &self.plot {
            Format::of("--plot", p)?;
            outputs.declare("--plot", p)?;
        }
        Ok(())
    }

    /// Stages every output of a finished sweep or merge.
    fn stage(
        &self,
        outputs: &mut OutputSet,
        rows: &[TrialRow],
        cells: &[Cell],
        manifest: &SweepManifest,
    ) -> Result<()> {
        let written = if is_special(&self.out) {
            let with_eta = manifest.eta.len() > 1;
            outputs.write(&self.out, |w| {
                writeln!(w, "{}", header(with_eta))?;
                rows.iter().try_for_each(|r| writeln!(w, "{}", r.line(with_eta)))
            })?;
            manifest.clone()
        } else {
            write_trials(outputs, &self.out, rows, manifest)?
        };
        if let Some(path) = &self.summary {
            if is_special(path) {
                let text = summary_csv(cells, manifest.eta.len() > 1);
                outputs.write(path, |w| w.write_all(text.as_bytes()))?;
            } else {
                write_summary(outputs, path, cells, &written)?;
            }
        }
        if let Some(path) = &self.plot {
            let against = if matches!(self.plot_against, AgainstArg::K) { Against::K } else { Against::M };
            let mut record = written.clone();
            record.output = "sweep plot".into();
            let y = if matches!(self.plot_y, PlotY::Full) { YRange::Full } else { YRange::Fit };
            plot_success(outputs, path, cells, (against, y), &record.to_json())?;
        }
        Ok(())
    }
}

fn print_summary(cells: &[Cell], ks: usize, with_eta: bool) {
    let eta_col = |eta: String| if with_eta { format!(" {eta:>6}") } else { String::new() };
    println!(
        "{:<16} {:>3} {:>8}{} {:>7} {:>9}  {:<17}  failures (share of trials)",
        "field",
        "m",
        "k",
        eta_col("eta".into()),
        "trials",
        "success",
        "95% interval"
    );
    for c in cells {
        let (lo, hi) = c.interval();
        let fails: Vec<String> = navfield::Outcome::ALL[1..]
            .iter()
            .filter(|o| c.share(**o) > 0.0)
            .map(|o| format!("{} {:.1}%", o.name(), 100.0 * c.share(*o)))
            .collect();
        println!(
            "{:<16} {:>3} {:>8}{} {:>7} {:>8.1}%  [{:>5.1}%, {:>5.1}%]  {}",
            c.field.name(),
            c.m,
            c.k,
            eta_col(c.eta.to_string()),
            c.trials,
            100.0 * c.ratio(),
            100.0 * lo,
            100.0 * hi,
            fails.join(", ")
        );
    }
    if ks > 1 {
        println!("\nsmallest k with a success ratio of at least 95%:");
        for (field, m, eta, k) in smallest_k(cells, 0.95) {
            let k = k.map_or("none in the range".to_string(), |k| k.to_string());
            let eta = if with_eta { format!(" eta = {eta}") } else { String::new() };
            println!("  {:<16} m = {m:<3}{eta}: {k}", field.name());
        }
    }
}

pub fn run(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let ms: Vec<u32> = parse_values("m", &args.m)?
        .into_iter()
        .map(|v| {
            if v >= 0.0 && v.fract() == 0.0 && v <= 1000.0 {
                Ok(v as u32)
            } else {
                Err(Error::Input(format!("--m values are whole numbers from 0 to 1000, found {v}")))
            }
        })
        .collect::<Result<_>>()?;
    let mut fields: Vec<SweepField> =
        args.fields.split(',').map(|f| SweepField::parse(f.trim())).collect::<Result<_>>()?;
    fields.sort();
    fields.dedup();
    let plan = SweepPlan {
        seed: args.seed,
        ms,
        trials: args.trials,
        fields,
        ks: parse_values("k", &args.k)?,
        etas: parse_values("eta", &args.eta)?,
        flow: FlowParams {
            eps: args.eps,
            max_steps: args.max_steps,
            stall: !args.no_stall,
            ..FlowParams::default()
        },
        tol: args.tol,
    };
    plan.check()?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let out = &args.outputs.out;
    if args.resume && is_special(out) {
        return Err(Error::Input(format!(
            "--resume needs --out to be a regular file, not {}",
            out.display()
        ))
        .into());
    }
    let mut outputs = OutputSet::new();
    args.outputs.declare(&mut outputs, true)?;
    let selected = args.backend.select()?;
    let backend = selected.backend.as_ref();
    let manifest = SweepManifest::new("sweep trials", &plan, shard, backend, Some(command_line()));
    let kept = if args.resume { resumable_rows(out, &manifest)? } else { Vec::new() };
    plan.check_worlds(shard)?;
    selected.announce();

    let mut journal = Journal::start(out, &manifest, &kept)?;
    let bar = progress(args.quiet, plan.shard_units(shard).len(), "sweep");
    let rows = match run_sweep(&plan, shard, backend, &mut journal, kept, &|done, _| {
        bar.set_position(done as u64)
    }) {
        Ok(rows) => rows,
        Err(e) => {
            journal.keep_if_useful();
            return Err(e.into());
        }
    };
    bar.finish_and_clear();
    let cells = cells(&rows);
    // The journal stays until every output is in place: a failed write can still resume.
    args.outputs.stage(&mut outputs, &rows, &cells, &manifest)?;
    outputs.commit()?;
    journal.remove()?;
    print_summary(&cells, plan.ks.len(), plan.etas.len() > 1);
    Ok(ExitCode::SUCCESS)
}

/// Merge the trials files of a sharded sweep into the file one unsharded run writes.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  navfield merge part0.csv part1.csv part2.csv --out trials.csv --summary summary.csv --plot sweep.png"
)]
pub struct MergeArgs {
    /// Trials files of the shards (same sweep)
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    #[command(flatten)]
    pub outputs: SweepOutputs,
}

pub fn merge(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let mut outputs = OutputSet::new();
    for p in &args.inputs {
        outputs.input("a trials file to merge", p);
        outputs.input("the manifest of a trials file to merge", &manifest_path(p));
    }
    args.outputs.declare(&mut outputs, false)?;
    let merged = merge_parts(&args.inputs, Some(command_line()))?;
    let cells = cells(&merged.rows);
    args.outputs.stage(&mut outputs, &merged.rows, &cells, &merged.manifest)?;
    outputs.commit()?;
    print_summary(&cells, merged.manifest.k.len(), merged.manifest.eta.len() > 1);
    Ok(ExitCode::SUCCESS)
}
