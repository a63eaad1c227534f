//! `navfield sweep` and `navfield merge`: the paper's Monte Carlo study, shardable and
//! resumable.

use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use navfield::output::{check_writable, write_atomic};
use navfield::sweep::plan::{SweepField, SweepPlan, parse_shard, parse_values};
use navfield::sweep::plot::{Against, plot_success};
use navfield::sweep::summary::{Cell, cells, smallest_k, summary_csv};
use navfield::sweep::trials::{TrialRow, header, run_units};
use navfield::{Error, FlowParams, Result};

use super::args::BackendArgs;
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
Rows are written to OUT.partial as they finish; --resume picks up from there after an
interruption.")]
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
    /// Skip the trials already in OUT.partial (or OUT) after an interruption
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
    /// One row per (trial, field, k)
    #[arg(long)]
    pub out: PathBuf,
    /// Per-cell statistics as CSV (also printed)
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// The success plot as PNG, and SVG beside it
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// What the plot's x axis shows
    #[arg(long, value_enum, default_value = "m")]
    pub plot_against: AgainstArg,
}

impl SweepOutputs {
    /// Refuses, before any work, a file that could not be written.
    fn check_writable(&self) -> Result<()> {
        for p in [Some(&self.out), self.summary.as_ref(), self.plot.as_ref()].into_iter().flatten() {
            check_writable(p)?;
        }
        Ok(())
    }
}

/// Rows read from a trials file; a torn last line (an interrupted write) is dropped.
fn read_rows(path: &Path, with_eta: bool, eta: f64, expect_header: &str) -> Result<Vec<TrialRow>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut lines = std::io::BufReader::new(f).lines();
    let first = lines.next().transpose().map_err(|e| Error::io(path, e))?;
    match first {
        None => return Ok(Vec::new()),
        Some(h) if h == expect_header => {}
        Some(h) => {
            return Err(Error::Input(format!(
                "{}: header '{h}' is not this sweep's '{expect_header}'",
                path.display()
            )));
        }
    }
    let all: Vec<String> = lines.collect::<std::io::Result<_>>().map_err(|e| Error::io(path, e))?;
    let mut rows = Vec::with_capacity(all.len());
    for (i, line) in all.iter().enumerate() {
        match TrialRow::parse(line, with_eta, eta) {
            Some(r) => rows.push(r),
            None if i + 1 == all.len() => {}
            None => {
                return Err(Error::Input(format!("{}: line {} is not a trial row", path.display(), i + 2)));
            }
        }
    }
    Ok(rows)
}

fn write_rows(path: &Path, rows: &[TrialRow], with_eta: bool) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "{}", header(with_eta))?;
        for r in rows {
            writeln!(w, "{}", r.line(with_eta))?;
        }
        Ok(())
    })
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

fn report(rows: &[TrialRow], with_eta: bool, ks: usize, outputs: &SweepOutputs) -> Result<()> {
    let SweepOutputs { summary, plot, plot_against: against, .. } = outputs;
    let cells = cells(rows);
    print_summary(&cells, ks, with_eta);
    if let Some(path) = summary {
        write_atomic(path, |w| w.write_all(summary_csv(&cells, with_eta).as_bytes()))?;
    }
    if let Some(path) = plot {
        plot_success(path, &cells, if matches!(against, AgainstArg::K) { Against::K } else { Against::M })?;
    }
    Ok(())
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
    args.outputs.check_writable()?;
    let with_eta = plan.etas.len() > 1;
    let head = header(with_eta);
    let out = &args.outputs.out;
    let partial = PathBuf::from(format!("{}.partial", out.display()));

    let mut done: Vec<TrialRow> = Vec::new();
    if args.resume {
        for p in [out, &partial] {
            if p.exists() {
                done.extend(read_rows(p, with_eta, plan.etas[0], &head)?);
            }
        }
    }
    let units = plan.shard_units(shard);
    let variants = plan.variants();
    let in_plan = |r: &TrialRow| {
        units.binary_search(&navfield::sweep::plan::Unit { m: r.m, trial: r.trial }).is_ok()
            && variants.iter().any(|v| v.field == r.field && v.k == r.k && v.eta == r.eta)
    };
    if let Some(r) = done.iter().find(|r| !in_plan(r)) {
        return Err(Error::Input(format!(
            "{}: row '{}' is not part of this sweep",
            partial.display(),
            r.line(with_eta)
        ))
        .into());
    }
    done.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    done.dedup_by(|a, b| a.key().canonical_cmp(&b.key()).is_eq());

    let backend = args.backend.select()?;
    let mut file = std::fs::File::create(&partial).map_err(|e| Error::io(&partial, e))?;
    let mut w = std::io::BufWriter::new(&mut file);
    writeln!(w, "{head}").map_err(|e| Error::io(&partial, e))?;
    for r in &done {
        writeln!(w, "{}", r.line(with_eta)).map_err(|e| Error::io(&partial, e))?;
    }
    w.flush().map_err(|e| Error::io(&partial, e))?;
    // Chunks of about 20 000 agents: a GPU stays busy, an interruption loses little.
    let per_chunk = (20_000 / variants.len().max(1)).max(1);
    let bar = progress(args.quiet, units.len(), "sweep");
    let mut rows = done.clone();
    let is_done =
        |k: &navfield::sweep::trials::RowKey| done.binary_search_by(|r| r.key().canonical_cmp(k)).is_ok();
    for (n, chunk) in units.chunks(per_chunk).enumerate() {
        let new = match run_units(&plan, chunk, &is_done, backend.as_ref()) {
            Ok(new) => new,
            Err(e) => {
                // A journal with no rows helps no resume: leave nothing behind.
                if rows.is_empty() {
                    drop(w);
                    let _ = std::fs::remove_file(&partial);
                }
                return Err(e.into());
            }
        };
        for r in &new {
            writeln!(w, "{}", r.line(with_eta)).map_err(|e| Error::io(&partial, e))?;
        }
        w.flush().map_err(|e| Error::io(&partial, e))?;
        rows.extend(new);
        bar.set_position(((n + 1) * per_chunk).min(units.len()) as u64);
    }
    bar.finish_and_clear();
    drop(w);
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    write_rows(out, &rows, with_eta)?;
    std::fs::remove_file(&partial).map_err(|e| Error::io(&partial, e))?;
    report(&rows, with_eta, plan.ks.len(), &args.outputs)?;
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
    args.outputs.check_writable()?;
    let first = &args.inputs[0];
    let head = std::io::BufReader::new(std::fs::File::open(first).map_err(|e| Error::io(first, e))?)
        .lines()
        .next()
        .transpose()
        .map_err(|e| Error::io(first, e))?
        .ok_or_else(|| Error::Input(format!("{}: empty", first.display())))?;
    let with_eta = head == header(true);
    if !with_eta && head != header(false) {
        return Err(Error::Input(format!("{}: not a trials file (header '{head}')", first.display())).into());
    }
    let mut rows = Vec::new();
    for p in &args.inputs {
        let before = rows.len();
        let mut got = read_rows(p, with_eta, f64::NAN, &head)?;
        if got.is_empty() && before == 0 && args.inputs.len() == 1 {
            return Err(Error::Input(format!("{}: no rows", p.display())).into());
        }
        rows.append(&mut got);
    }
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    if let Some(w) = rows.windows(2).find(|w| w[0].key().canonical_cmp(&w[1].key()).is_eq()) {
        return Err(Error::Input(format!(
            "the row for m {} trial {} {} k {} appears twice",
            w[0].m,
            w[0].trial,
            w[0].field.name(),
            w[0].k
        ))
        .into());
    }
    write_rows(&args.outputs.out, &rows, with_eta)?;
    let ks = {
        let mut k: Vec<f64> = rows.iter().map(|r| r.k).collect();
        k.sort_by(f64::total_cmp);
        k.dedup();
        k.len()
    };
    report(&rows, with_eta, ks, &args.outputs)?;
    Ok(ExitCode::SUCCESS)
}
