//! `navfield random`: one world from the paper's random generator.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::sweep::paper_world;

use navfield::output::OutputSet;
use navfield::provenance::VERSION;

use super::args::command_line;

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
    let mut outputs = OutputSet::new();
    if let Some(out) = &args.out {
        outputs.declare("--out", out)?;
    }
    let pw = paper_world(args.seed, args.m, args.trial)?;
    // What made the world, as a TOML comment: reading the file back ignores it.
    let text = format!(
        "# navfield {VERSION}: the paper's random world for seed {}, m = {}, trial {} ({})\n{}",
        args.seed,
        args.m,
        args.trial,
        command_line().join(" "),
        pw.world.to_toml()
    );
    match &args.out {
        Some(out) => {
            outputs.write(out, |w| w.write_all(text.as_bytes()))?;
            outputs.commit()?;
        }
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
