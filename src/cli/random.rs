//! `navfield random`: one world from the paper's random generator.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::sweep::paper_world;

use navfield::output::{check_writable, write_atomic};

/// Draw one world from the paper's random generator (section "Obstacles in R^2"), with its
/// start position in a [run] table. The same seed gives the same world on every machine.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  navfield random --m 4 --seed 1\n  navfield random --m 7 --seed 42 --trial 3 --out world.toml\n\nThe world for (seed, m, trial) is the one the Monte Carlo study draws for that trial."
)]
pub struct RandomArgs {
    /// Number of obstacles
    #[arg(long)]
    pub m: u32,
    /// Seed of the random stream
    #[arg(long)]
    pub seed: u64,
    /// Trial index within the (seed, m) family
    #[arg(long, default_value_t = 0)]
    pub trial: u32,
    /// Write the world here instead of standard output
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: RandomArgs) -> anyhow::Result<ExitCode> {
    if let Some(out) = &args.out {
        check_writable(out)?;
    }
    let pw = paper_world(args.seed, args.m, args.trial)?;
    let text = pw.world.to_toml();
    match &args.out {
        Some(out) => write_atomic(out, |w| w.write_all(text.as_bytes()))?,
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
