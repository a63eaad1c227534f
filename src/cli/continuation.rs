//! `navfield continue`: the equilibria followed over a range of k, births and deaths, the
//! critical k.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::continuation::{Method, continue_with, parse_k_range};
use navfield::numbers::{fmt, fmt_sig};
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::render::continuation::plot_continuation;
use navfield::render::formats::Format;
use navfield::render::print::Print;
use navfield::text::printable;
use navfield::{Error, Field};

use super::args::{BackendArgs, FieldArg, FlowArgs, OnOff, command_line};
use super::view::{progress_in, square_res};

/// Follow every equilibrium over a range of k: one id per branch over the whole range,
/// births and deaths located by bisection in k, and the critical k above which the target is
/// the only stable equilibrium.
#[derive(Args, Debug)]
#[command(
    name = "continue",
    after_help = "Examples:
  navfield continue worlds/eight.toml --field corrected --outer-barrier on --k 1..30:1 --out cont.csv
  navfield continue worlds/flat.toml --field navigation --k 2..40:2 --res 96 --out cont.csv --json cont.json

In 2-D without --res, the equilibria of every k are traced at once: h = a + (f0/k) r with a
and r free of k, so the equilibria of all k lie on the curves where a and r are antiparallel,
each point at one k. The curves are traced from the search's seeds; births and deaths are the
turns of k along them (saddle-nodes), found to about 1e-9 relative, and so are windows that
lie between two scanned values, which a search at each k cannot see. Every equilibrium that
full searches at the first and last k find must lie on a traced branch, and each branch's
point at each scanned k is polished by Newton's method; where a check fails, or with
--scan-every-k, in 3-D and with --res, a full search as in 'navfield equilibria' runs at each
k instead, the equilibria of the previous k are continued by Newton's method between them,
and births and deaths are bisected to 1e-3 relative. A branch keeps its id (0 the target,
then in order of appearance) over the range. k* is the smallest k above which the only stable
equilibrium is the target within the range (or 'none up to k_max').

With --res N, a basin map of N x N pixels at each k (the paper's flow parameters, or the world's
[run] table) gives every stable equilibrium's basin fraction, each trapped pixel attributed to
the equilibrium its end point lies at as basin does (see basin --help); for the corrected field
without the outer barrier, the fraction of starts lost through the workspace boundary at k* is
reported too, since those failures are no equilibria. The maps also give the tipping
probabilities between consecutive values of k: of the starts in basin i at the lower k, the
share in basin j at the higher. A basin is a stable branch's (its id), or, for pixels in no
attractor's basin, their outcome's (obstacle, boundary, stalled: at a saddle or at no
equilibrium, step-limit).

CSV (--out): k,id,type,unstable,target,x,y[,z],basin_fraction, one row per equilibrium per k,
with the manifest OUT.json. Tipping CSV (--tipping, with --res):
k_from,k_to,from,to,pixels,probability, one row per pair of basins that share starts (each
from's probabilities sum to 1), with its manifest. JSON (--json): the provenance, ks, branches
(id, target, born, died, unstable, first_k, last_k, types), critical_k (k_star, status),
spurious_windows ([lo, hi] intervals of k with a spurious stable equilibrium), spurious_rises
(the k where their count rises), method, boundary_fractions, boundary_fraction_at_critical_k,
and tipping (the CSV's rows; branch ids as numbers, outcomes as names)."
)]
pub struct ContinueArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    /// The field [default: the world's [run] field]
    #[arg(long, value_enum)]
    pub field: Option<FieldArg>,
    /// Include the workspace barrier beta0 [default: on for navigation, off for corrected]
    #[arg(long, value_enum)]
    pub outer_barrier: Option<OnOff>,
    /// The range of k, A..B:STEP
    #[arg(long, value_parser = parse_ks)]
    pub k: Ks,
    /// Basin maps of N x N pixels at each k, for basin fractions
    #[arg(long, value_parser = square_res(1..=navfield::continuation::MAX_RES))]
    pub res: Option<u32>,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// The plot's printed size [default: 7in, a page: the two panels side by side]
    #[command(flatten)]
    pub print: super::args::PrintArgs,
    /// The CSV table of equilibria per k
    #[arg(long)]
    pub out: PathBuf,
    /// Write branches, births, deaths and k* as JSON
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the tipping probabilities between consecutive values of k as CSV (needs --res)
    #[arg(long)]
    pub tipping: Option<PathBuf>,
    /// Plot (.png, .svg or .pdf): the equilibria's distance to the target against k coloured
    /// by type (the bifurcation diagram), and with --res the basin fractions as stacked areas
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Search at every scanned k instead of tracing the equilibrium curves (the slower path
    /// the traced curves are checked against)
    #[arg(long)]
    pub scan_every_k: bool,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

/// The scanned values of k: one flag value, so clap must not take it for a list of flags.
#[derive(Clone, Debug)]
pub struct Ks(Vec<f64>);

fn parse_ks(s: &str) -> Result<Ks, String> {
    parse_k_range(s).map(Ks)
}

pub fn run(args: ContinueArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let flags = FlowArgs {
        field: args.field,
        outer_barrier: args.outer_barrier,
        k: args.k.0.first().copied(),
        eta: None,
        eps: None,
        max_steps: None,
        tol: None,
        no_stall: false,
    };
    let (field, flow): (Field, _) = flags.resolve(&world.run_defaults())?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    outputs.declare_with_manifest("--out", &args.out)?;
    if let Some(path) = &args.json {
        outputs.declare("--json", path)?;
    }
    if let Some(path) = &args.tipping {
        if args.res.is_none() {
            return Err(Error::input("--tipping needs the basin maps of --res N").into());
        }
        outputs.declare_with_manifest("--tipping", path)?;
    }
    let print = args.print.print(Print::PAGE)?;
    if let Some(path) = &args.plot {
        Format::of("--plot", path)?;
        outputs.declare("--plot", path)?;
    }
    if let Some(res) = args.res {
        navfield::continuation::check_res(res)?;
    }
    let selected = args.backend.select()?;
    let backend = selected.backend.as_ref();
    if args.res.is_some() {
        selected.announce();
    }
    let bar = progress_in(args.quiet, args.k.0.len(), "continue", "values of k");
    let basin = args.res.map(|r| (r, flow, backend));
    let c =
        continue_with(&world, &field, &args.k.0, basin, args.scan_every_k, &|i| bar.set_position(i as u64))?;
    bar.finish_and_clear();
    let source = args.world.display().to_string();
    let record = run_record(
        "continuation",
        Some(&command_line()),
        (&world, &source),
        &field,
        args.res.map(|_| &flow),
        backend,
    )
    .with("res", args.res)
    .extend(c.to_json());
    outputs.write_with_manifest(
        &args.out,
        record.clone().with("output", "continuation table").value(),
        |w| c.write_csv(w),
    )?;
    if let Some(path) = &args.json {
        outputs.write_json(path, &record.value())?;
    }
    if let Some(path) = &args.tipping {
        let record = record.clone().with("output", "tipping table").value();
        outputs.write_with_manifest(path, record, |w| c.write_tipping_csv(w).unwrap_or(Ok(())))?;
    }
    if let Some(path) = &args.plot {
        let mut target = [0.0; 3];
        target[..world.dim].copy_from_slice(world.target.as_slice());
        let title = format!(
            "{}: {} field, outer barrier {}",
            printable(world.name()),
            field.kind.name(),
            if field.outer_barrier { "on" } else { "off" }
        );
        let record = record.clone().with("output", "continuation plot");
        plot_continuation(&mut outputs, path, &c, target, &title, &print, &record.value())?;
    }
    outputs.commit()?;
    println!(
        "{}: {} field, outer barrier {}, {} values of k from {} to {}: {} branches ({:.2} s)",
        printable(world.name()),
        field.kind.name(),
        if field.outer_barrier { "on" } else { "off" },
        c.ks.len(),
        fmt(c.ks[0]),
        fmt(c.ks[c.ks.len() - 1]),
        c.branches.len(),
        c.wall_seconds
    );
    match &c.method {
        Method::Curves => println!("  branches read off the traced equilibrium curves"),
        Method::Scan(why) => println!("  a full search at every k ({why})"),
    }
    for b in &c.branches {
        let kinds: std::collections::BTreeSet<&str> = b.points.iter().map(|p| p.kind.name()).collect();
        let span = |v: Option<f64>, what: &str| {
            v.map(|k| format!(", {what} at k = {}", fmt_sig(k, 6))).unwrap_or_default()
        };
        println!(
            "  branch {:>3}{}: {}{}{}",
            b.id,
            if b.target { " (target)" } else { "" },
            if kinds.is_empty() {
                "only between two scanned values of k".to_string()
            } else {
                kinds.into_iter().collect::<Vec<_>>().join(" / ")
            },
            span(b.born, "born"),
            span(b.died, "dies")
        );
    }
    println!("  critical k: {}", c.critical_k.describe());
    let windows = c.spurious_windows();
    if !windows.is_empty() {
        let spans: Vec<String> =
            windows.iter().map(|[lo, hi]| format!("{}..{}", fmt_sig(*lo, 6), fmt_sig(*hi, 6))).collect();
        let rises = c.spurious_rises().len();
        println!(
            "  a spurious stable equilibrium for k in {}{}",
            spans.join(", "),
            match rises {
                0 => String::new(),
                1 => " (their count rises once: not monotone in k)".to_string(),
                n => format!(" (their count rises {n} times: not monotone in k)"),
            }
        );
    }
    if let Some(f) = c.boundary_at_critical {
        println!("  at k*, {:.2}% of free starts leave through the workspace boundary", 100.0 * f);
    }
    Ok(ExitCode::SUCCESS)
}
