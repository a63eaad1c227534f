//! `navfield sweep` and `navfield merge`: the paper's Monte Carlo study, shardable and
//! resumable.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::numbers::{fmt, fmt_sig};
use navfield::output::{OutputSet, is_special};
use navfield::render::formats::Format;
use navfield::render::print::Print;
use navfield::sweep::critical::{
    CRITICAL_CHUNK, CriticalCell, CriticalRow, THRESHOLDS, critical_cells, critical_summary_csv,
    run_critical_units,
};
use navfield::sweep::files::{write_summary, write_trials};
use navfield::sweep::journal::{Journal, RunUnits, resumable_rows, run_sweep};
use navfield::sweep::manifest::{SweepManifest, journal_path, manifest_path};
use navfield::sweep::merge::{merge_parts, part_manifests};
use navfield::sweep::plan::{
    DEFAULT_CRITICAL_K, DEFAULT_ETA, DEFAULT_FIELDS, DEFAULT_K, DEFAULT_M, SweepField, SweepPlan,
    obstacle_counts, parse_fields, parse_shard, parse_values,
};
use navfield::sweep::plot::{Against, YRange, plot_success};
use navfield::sweep::summary::{Cell, cells, smallest_k, summary_csv};
use navfield::sweep::trials::{Row, TrialRow, run_units};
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
  navfield sweep --critical-k --m 2..7 --trials 100 --fields navigation,corrected --out kstar.csv --summary kstar-summary.csv

Lists are a,b,c; ranges lo..hi (step 1) or lo..hi:step, inclusive. A trial's world depends
only on (seed, m, trial index), so shards merged give the unsharded output byte for byte.
Every file gets a manifest beside it (OUT.json, SUMMARY.json): navfield's version, the
command, the seed, every parameter, the backend, the shard, the row count and the file's
SHA-256. Rows are written to OUT.partial as they finish; --resume picks up from there after an
interruption, and refuses (exit 2, saying what differs) a partial file made with other
parameters, seed, backend or shard. merge refuses an incomplete or inconsistent set of
shards, and a file that does not match its manifest.

Rows (OUT), one per (trial, field, k): m,k,field,trial,outcome,steps,obstacle,start_x,start_y,
target_x,target_y,lambda,end,end_x,end_y (and eta last when --eta has several values). For a
trapped trial (outcome stalled or step-limit), end names the equilibrium of the field its end
point is attributed to (Newton's method from the end point, then that equilibrium's capture
radius): stable node or stable focus (a spurious minimum), saddle (or unstable node, unstable
focus, degenerate: not stable), target (next to the target, not within tol), or none (near no
equilibrium: a cycle of the discrete map, or slow motion); end_x,end_y is its position (empty
for none). For every other outcome end, end_x and end_y are empty. Summary (--summary):
m,k[,eta],field,trials,converged,success_ratio,ci_low,ci_high, each failure outcome's share,
then the trapped trials counted by end: trapped_node, trapped_focus, trapped_saddle (any
equilibrium that is not stable), trapped_none and trapped_target.

--critical-k: instead of running the flow, for each trial's world (the same worlds) and each
field, k* = the smallest k above which the only stable equilibrium in free space is the target,
as 'navfield continue' finds it over the range of k (--k, default 1..100:1): from the traced
equilibrium curves, which also see spurious minima that live only between two scanned values,
else by a search at every scanned k, bisected to 1e-3 relative between them. It counts equilibria only: starts the corrected field without
its outer barrier loses through the workspace boundary are no equilibria. No flow runs, so the
flow flags, --backend and --plot are refused, and the manifest names no backend. Rows (OUT):
m,field,trial,status,k_star,spurious_stable,target_x,target_y,lambda,method,rises,windows with
status found, at-or-below (k_star is then the first k) or none (a spurious stable equilibrium
remains at k_max; k_star empty); spurious_stable counts the spurious stable equilibria
(branches) in the range, method is curves or scan (a fallback to the search at every k, which
sees only windows that hold a scanned k), windows lists the intervals of k where one exists
as lo:hi;lo:hi (cut at the first and last k), and rises counts the k where their number
rises (0: monotone in k).
Summary: m,field,trials,found,at_or_below,none,k_star_q1,k_star_median,k_star_q3,
share_below_20,share_below_40,share_below_60 (a none world counts as k* = inf, an at-or-below
world at the first k; a share that those leave undecided is empty), non_monotone (worlds with
a rise), windows, windows_inside (opened and closed inside the range), window_q1,
window_median, window_q3 (their lengths), windows_below_1 (of those, shorter than 1),
windows_between_ks (holding no scanned k), scanned (worlds whose method is scan). Shards,
--resume and merge work as for the flow sweep.")]
pub struct SweepArgs {
    /// Obstacle counts
    #[arg(long, default_value = DEFAULT_M)]
    pub m: String,
    /// Values of k [default: 20,40,60; with --critical-k, the scanned values 1..100:1]
    #[arg(long)]
    pub k: Option<String>,
    /// Trials per m
    #[arg(long, default_value_t = 100)]
    pub trials: u32,
    /// Fields: navigation, corrected, corrected+outer (the corrected field with the outer barrier, our extension)
    #[arg(long, default_value = DEFAULT_FIELDS)]
    pub fields: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Step sizes (a list or range, like --k)
    #[arg(long, default_value = DEFAULT_ETA)]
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
    /// For each world and field, the critical k over the values of --k instead of a flow
    #[arg(long, conflicts_with_all = ["eta", "eps", "max_steps", "tol", "no_stall", "plot", "backend"])]
    pub critical_k: bool,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

/// The values of k a critical-k sweep scans by default: the paper's range, at a step that
/// keeps 1000 worlds per m affordable on a cluster.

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
    /// The plot's printed size [default: 7in, a page: a panel per field]
    #[command(flatten)]
    pub print: super::args::PrintArgs,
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
            self.print.print(Print::PAGE)?;
            outputs.declare("--plot", p)?;
        }
        Ok(())
    }

    /// Stages the trials file; returns its manifest (with rows and hash where it has one).
    fn stage_rows<R: Row>(
        &self,
        outputs: &mut OutputSet,
        rows: &[R],
        manifest: &SweepManifest,
    ) -> Result<SweepManifest> {
        if is_special(&self.out) {
            let with_eta = manifest.eta.len() > 1;
            outputs.write(&self.out, |w| {
                writeln!(w, "{}", R::header(with_eta))?;
                rows.iter().try_for_each(|r| writeln!(w, "{}", r.line(with_eta)))
            })?;
            Ok(manifest.clone())
        } else {
            write_trials(outputs, &self.out, rows, manifest)
        }
    }

    /// Stages the summary CSV `text` (`lines` data lines), when one was asked for.
    fn stage_summary(
        &self,
        outputs: &mut OutputSet,
        text: &str,
        lines: usize,
        written: &SweepManifest,
    ) -> Result<()> {
        match &self.summary {
            Some(path) if is_special(path) => outputs.write(path, |w| w.write_all(text.as_bytes())),
            Some(path) => write_summary(outputs, path, text, lines, written),
            None => Ok(()),
        }
    }

    /// Stages every output of a finished flow sweep or merge.
    fn stage(
        &self,
        outputs: &mut OutputSet,
        rows: &[TrialRow],
        cells: &[Cell],
        manifest: &SweepManifest,
    ) -> Result<()> {
        let written = self.stage_rows(outputs, rows, manifest)?;
        self.stage_summary(outputs, &summary_csv(cells, manifest.eta.len() > 1), cells.len(), &written)?;
        if let Some(path) = &self.plot {
            let against = if matches!(self.plot_against, AgainstArg::K) { Against::K } else { Against::M };
            let mut record = written.clone();
            record.output = "sweep plot".into();
            let y = if matches!(self.plot_y, PlotY::Full) { YRange::Full } else { YRange::Fit };
            plot_success(
                outputs,
                path,
                cells,
                (against, y),
                &self.print.print(Print::PAGE)?,
                &record.to_json(),
            )?;
        }
        Ok(())
    }

    /// Stages every output of a finished critical-k sweep or merge.
    fn stage_critical(
        &self,
        outputs: &mut OutputSet,
        rows: &[CriticalRow],
        cells: &[CriticalCell],
        manifest: &SweepManifest,
    ) -> Result<()> {
        let written = self.stage_rows(outputs, rows, manifest)?;
        self.stage_summary(outputs, &critical_summary_csv(cells), cells.len(), &written)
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
            fmt(c.k),
            eta_col(fmt(c.eta)),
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
            let k = k.map_or("none in the range".to_string(), fmt);
            let eta = if with_eta { format!(" eta = {}", fmt(eta)) } else { String::new() };
            println!("  {:<16} m = {m:<3}{eta}: {k}", field.name());
        }
    }
}

pub fn run(args: SweepArgs) -> anyhow::Result<ExitCode> {
    let ms = obstacle_counts(&parse_values("m", &args.m)?)?;
    let fields = parse_fields(args.fields.split(','))?;
    let k = args.k.as_deref().unwrap_or(if args.critical_k { DEFAULT_CRITICAL_K } else { DEFAULT_K });
    let plan = SweepPlan {
        seed: args.seed,
        ms,
        trials: args.trials,
        fields,
        ks: parse_values("k", k)?,
        etas: parse_values("eta", &args.eta)?,
        flow: FlowParams {
            eps: args.eps,
            max_steps: args.max_steps,
            stall: !args.no_stall,
            ..FlowParams::default()
        },
        tol: args.tol,
        critical_k: args.critical_k,
    };
    plan.check()?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let out = &args.outputs.out;
    if args.resume && is_special(out) {
        return Err(Error::input(format!(
            "--resume needs --out to be a regular file, not {}",
            out.display()
        ))
        .into());
    }
    let mut outputs = OutputSet::new();
    args.outputs.declare(&mut outputs, true)?;
    if plan.critical_k {
        let manifest = SweepManifest::new("sweep trials", &plan, shard, None, Some(command_line()));
        let (rows, journal) =
            journaled(&args, &plan, shard, &manifest, CRITICAL_CHUNK, &|| {}, &|units, skip| {
                run_critical_units(&plan, units, skip).map_err(Into::into)
            })?;
        let cells = critical_cells(&rows, &plan.ks)?;
        args.outputs.stage_critical(&mut outputs, &rows, &cells, &manifest)?;
        finish(outputs, journal)?;
        print_critical(&cells, &plan.ks);
        return Ok(ExitCode::SUCCESS);
    }
    let selected = args.backend.select()?;
    let backend = selected.backend.as_ref();
    let manifest = SweepManifest::new("sweep trials", &plan, shard, Some(backend), Some(command_line()));
    let announce = || selected.announce();
    let per_chunk = plan.units_per_run(backend);
    let (rows, journal) = journaled(&args, &plan, shard, &manifest, per_chunk, &announce, &|units, skip| {
        run_units(&plan, units, skip, backend).map_err(Into::into)
    })?;
    let cells = cells(&rows);
    args.outputs.stage(&mut outputs, &rows, &cells, &manifest)?;
    finish(outputs, journal)?;
    print_summary(&cells, plan.ks.len(), plan.etas.len() > 1);
    Ok(ExitCode::SUCCESS)
}

/// Runs the sweep through its journal: the rows kept by --resume, then the rest in chunks of
/// `per_chunk` units, with a progress bar. `announce` runs once the input is checked, just
/// before the work starts. Returns every row and the journal, to remove once the outputs are
/// in place.
fn journaled<R: Row>(
    args: &SweepArgs,
    plan: &SweepPlan,
    shard: Option<(u32, u32)>,
    manifest: &SweepManifest,
    per_chunk: usize,
    announce: &dyn Fn(),
    run: &RunUnits<R>,
) -> Result<(Vec<R>, Journal)> {
    let out = &args.outputs.out;
    let kept: Vec<R> = if args.resume { resumable_rows(out, manifest)? } else { Vec::new() };
    plan.check_worlds(shard)?;
    announce();
    let mut journal = Journal::start(out, manifest, &kept)?;
    let units = plan.shard_units(shard);
    let bar = progress(args.quiet, units.len(), "sweep");
    match run_sweep(&units, per_chunk, run, &mut journal, kept, &|done, _| bar.set_position(done as u64)) {
        Ok(rows) => {
            bar.finish_and_clear();
            Ok((rows, journal))
        }
        Err(e) => {
            journal.keep_if_useful();
            Err(e)
        }
    }
}

/// Commits the staged outputs, then removes the journal: until every output is in place, a
/// failed write can still resume.
fn finish(outputs: OutputSet, journal: Journal) -> Result<()> {
    outputs.commit()?;
    journal.remove()
}

fn print_critical(cells: &[CriticalCell], ks: &[f64]) {
    let k_max = ks.last().copied().unwrap_or(f64::NAN);
    let shares: Vec<String> = THRESHOLDS.iter().map(|t| format!("{:>7}", format!("k*<{t}"))).collect();
    println!(
        "{:<16} {:>3} {:>7} {:>5} {:>5} {:>5} {:>9} {:>9} {:>9} {} {:>7} {:>7} {:>7} {:>7}",
        "field",
        "m",
        "trials",
        "found",
        "<=k0",
        "none",
        "q1",
        "median",
        "q3",
        shares.join(" "),
        "nonmono",
        "windows",
        "len<1",
        "between"
    );
    for c in cells {
        // k* is bisected to 1e-3 relative: four significant digits.
        let q = |v: f64| if v.is_finite() { fmt_sig(v, 4) } else { format!(">{}", fmt(k_max)) };
        let shares: Vec<String> = c
            .below
            .iter()
            .map(|b| format!("{:>7}", b.map_or("?".to_string(), |b| format!("{:.1}%", 100.0 * b))))
            .collect();
        println!(
            "{:<16} {:>3} {:>7} {:>5} {:>5} {:>5} {:>9} {:>9} {:>9} {} {:>7} {:>7} {:>7} {:>7}",
            c.field.name(),
            c.m,
            c.trials,
            c.found,
            c.at_or_below,
            c.none,
            q(c.quartiles[0]),
            q(c.quartiles[1]),
            q(c.quartiles[2]),
            shares.join(" "),
            c.non_monotone,
            c.windows,
            c.inside_shorter_than(1.0),
            c.between_ks
        );
    }
    println!(
        "\nk* over k = {}..{} ({} values), located to 1e-3 relative or better; <=k0: no spurious stable equilibrium even at the first k; none: one remains at k_max.\nnonmono: worlds whose count of spurious stable equilibria rises somewhere with k; windows: the intervals of k with a spurious stable equilibrium, over all worlds; len<1: those inside the range shorter than 1; between: those that hold none of the scanned values of k.",
        fmt(ks.first().copied().unwrap_or(f64::NAN)),
        fmt(k_max),
        ks.len()
    );
    let (scanned, all) = cells.iter().fold((0, 0), |(s, n), c| (s + c.scanned, n + c.trials));
    if scanned > 0 {
        println!(
            "{scanned} of the {all} world-fields fell back to the search at every k, which sees only the windows that hold a scanned k."
        );
    }
    if cells.iter().any(|c| c.field == SweepField::Corrected) {
        println!(
            "k* counts equilibria only: the corrected field without its outer barrier also loses starts through the workspace boundary, which are no equilibria."
        );
    }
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
    let manifests = part_manifests(&args.inputs)?;
    if manifests[0].critical_k {
        if args.outputs.plot.is_some() {
            return Err(Error::input("--plot: a critical-k sweep has no success plot").into());
        }
        let merged = merge_parts::<CriticalRow>(&args.inputs, manifests, Some(command_line()))?;
        let cells = critical_cells(&merged.rows, &merged.manifest.k)?;
        args.outputs.stage_critical(&mut outputs, &merged.rows, &cells, &merged.manifest)?;
        outputs.commit()?;
        print_critical(&cells, &merged.manifest.k);
        return Ok(ExitCode::SUCCESS);
    }
    let merged = merge_parts::<TrialRow>(&args.inputs, manifests, Some(command_line()))?;
    let cells = cells(&merged.rows);
    args.outputs.stage(&mut outputs, &merged.rows, &cells, &merged.manifest)?;
    outputs.commit()?;
    print_summary(&cells, merged.manifest.k.len(), merged.manifest.eta.len() > 1);
    Ok(ExitCode::SUCCESS)
}
