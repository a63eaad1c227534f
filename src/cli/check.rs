//! `navfield check`: validate a world and report the paper's condition per obstacle.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::geometry::{semi_axes, symmetric_eigenvalues};
use navfield::numbers::fmt;
use navfield::text::{printable, printable_path};
use navfield::world::RunSpec;
use navfield::{Error, World};

/// Validate a world file and print its summary and, per obstacle, the paper's sufficient
/// condition for the navigation function.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  navfield check worlds/eight.toml\n\nExit status: 0 when the world is valid, 2 when it is not."
)]
pub struct CheckArgs {
    /// The world file (TOML)
    pub world: PathBuf,
}

/// Four decimals, or four significant digits in exponent form where decimals would print
/// hundreds of digits or none (a valid world's numbers span 1e-308 to 1e308).
fn fmt_num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e7).contains(&x.abs()) { format!("{x:.4}") } else { format!("{x:.3e}") }
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| fmt_num(x)).collect();
    format!("({})", parts.join(", "))
}

/// The `[run]` table as `key = value` pairs in the file's order, or what stands in for it.
fn fmt_run(run: Option<&RunSpec>) -> String {
    let Some(run) = run else { return "none (every run parameter comes from the flags)".into() };
    let mut parts = Vec::new();
    let mut push = |key: &str, value: Option<String>| {
        if let Some(v) = value {
            parts.push(format!("{key} = {v}"));
        }
    };
    push("field", run.field.map(|f| f.name().to_string()));
    push("outer_barrier", run.outer_barrier.map(|v| v.to_string()));
    push("k", run.k.map(fmt));
    push("eta", run.eta.map(fmt));
    push("eps", run.eps.map(fmt));
    push("max_steps", run.max_steps.map(|v| v.to_string()));
    push("tol", run.tol.map(fmt));
    push("stall", run.stall.map(|v| v.to_string()));
    push("start", run.start.as_deref().map(fmt_vec));
    if parts.is_empty() { "empty".into() } else { parts.join(", ") }
}

pub fn run(args: CheckArgs) -> anyhow::Result<ExitCode> {
    let w = navfield::input::load_world(&args.world)?;
    let stdout = std::io::stdout();
    // A closed pipe (`navfield check w.toml | head`) is an error to report, not a panic.
    report(&mut stdout.lock(), &args, &w).map_err(|e| Error::io("standard output", e))?;
    Ok(ExitCode::SUCCESS)
}

fn report(out: &mut dyn Write, args: &CheckArgs, w: &World) -> std::io::Result<()> {
    let lam = symmetric_eigenvalues(&w.q);
    writeln!(out, "world      {} ({})", printable(w.name()), printable_path(&args.world))?;
    writeln!(out, "dimension  {}", w.dim)?;
    writeln!(out, "workspace  centre {}, radius {}", fmt_vec(w.center0.as_slice()), fmt(w.radius0))?;
    writeln!(
        out,
        "potential  target {}, Q eigenvalues {} .. {} (ratio {})",
        fmt_vec(w.target.as_slice()),
        fmt_num(lam[0]),
        fmt_num(lam[lam.len() - 1]),
        fmt_num(lam[lam.len() - 1] / lam[0])
    )?;
    writeln!(out, "run        {}", fmt_run(w.spec().run.as_ref()))?;
    writeln!(out, "obstacles  {}", w.obstacles.len())?;
    if w.obstacles.is_empty() {
        return Ok(());
    }
    writeln!(out)?;
    writeln!(out, "condition (lambda_max/lambda_min)(mu_max/mu_min) < 1 + d_i/(r_i mu_max), per obstacle:")?;
    writeln!(
        out,
        "{:>5}  {:<24} {:<24} {:>9} {:>9} {:>9} {:>11} {:>11}  holds",
        "index", "centre", "semi-axes", "mu_min", "mu_max", "d_i", "lhs", "rhs"
    )?;
    let mut holding = 0;
    for (i, o) in w.obstacles.iter().enumerate() {
        let c = w.condition(i);
        holding += usize::from(c.holds);
        writeln!(
            out,
            "{:>5}  {:<24} {:<24} {:>9} {:>9} {:>9} {:>11} {:>11}  {}",
            i,
            fmt_vec(o.center.as_slice()),
            fmt_vec(&semi_axes(&o.ellipsoid())),
            fmt_num(c.mu_min),
            fmt_num(c.mu_max),
            fmt_num(c.distance),
            fmt_num(c.lhs),
            fmt_num(c.rhs),
            if c.holds { "yes" } else { "no" }
        )?;
    }
    writeln!(out)?;
    writeln!(
        out,
        "the condition holds for {holding} of {} obstacles{}",
        w.obstacles.len(),
        if holding == w.obstacles.len() {
            ""
        } else {
            "; where it fails, the navigation field may have a spurious minimum behind the obstacle"
        }
    )
}
