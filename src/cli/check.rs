//! `navfield check`: validate a world and report the paper's condition per obstacle.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::World;
use navfield::geometry::{semi_axes, symmetric_eigenvalues};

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

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("({})", parts.join(", "))
}

pub fn run(args: CheckArgs) -> anyhow::Result<ExitCode> {
    let w = World::load(&args.world)?;
    let lam = symmetric_eigenvalues(&w.q);
    println!("world      {} ({})", w.name(), args.world.display());
    println!("dimension  {}", w.dim);
    println!("workspace  centre {}, radius {}", fmt_vec(w.center0.as_slice()), w.radius0);
    println!(
        "potential  target {}, Q eigenvalues {:.4} .. {:.4} (ratio {:.4})",
        fmt_vec(w.target.as_slice()),
        lam[0],
        lam[lam.len() - 1],
        lam[lam.len() - 1] / lam[0]
    );
    println!("obstacles  {}", w.obstacles.len());
    if w.obstacles.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    println!();
    println!("condition (lambda_max/lambda_min)(mu_max/mu_min) < 1 + d_i/(r_i mu_max), per obstacle:");
    println!(
        "{:>5}  {:<24} {:<24} {:>9} {:>9} {:>9} {:>11} {:>11}  holds",
        "index", "centre", "semi-axes", "mu_min", "mu_max", "d_i", "lhs", "rhs"
    );
    let mut holding = 0;
    for (i, o) in w.obstacles.iter().enumerate() {
        let c = w.condition(i);
        holding += usize::from(c.holds);
        println!(
            "{:>5}  {:<24} {:<24} {:>9.4} {:>9.4} {:>9.4} {:>11.4} {:>11.4}  {}",
            i,
            fmt_vec(o.center.as_slice()),
            fmt_vec(&semi_axes(&o.ellipsoid())),
            c.mu_min,
            c.mu_max,
            c.distance,
            c.lhs,
            c.rhs,
            if c.holds { "yes" } else { "no" }
        );
    }
    println!();
    println!(
        "the condition holds for {holding} of {} obstacles{}",
        w.obstacles.len(),
        if holding == w.obstacles.len() {
            ""
        } else {
            "; where it fails, the navigation field may have a spurious minimum behind the obstacle"
        }
    );
    Ok(ExitCode::SUCCESS)
}
