//! Subcommands. Each parses its flags, loads and checks every input before any work, and
//! writes outputs atomically only when the work succeeded.

mod args;
mod basin;
mod bench;
mod check;
mod demo;
mod devices;
mod field;
mod peak;
mod random;
mod simulate;
mod sweep;
mod view;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "navfield",
    version,
    about = "Navigation vector fields for many point agents: the Rimon-Koditschek navigation field and the curvature-corrected field among ellipsoidal obstacles",
    after_help = "Examples:\n  navfield demo\n  navfield check worlds/eight.toml\n  navfield simulate worlds/eight.toml --field corrected --k 15 --start -15,5\n  navfield random --m 4 --seed 1 --out world.toml\n  navfield sweep --trials 100 --out trials.csv --plot sweep.png\n  navfield devices\n  navfield bench --res 512"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Check(check::CheckArgs),
    Simulate(simulate::SimulateArgs),
    Basin(basin::BasinArgs),
    Field(field::FieldArgs),
    Demo(demo::DemoArgs),
    Random(random::RandomArgs),
    Sweep(sweep::SweepArgs),
    Merge(sweep::MergeArgs),
    Devices(devices::DevicesArgs),
    Bench(bench::BenchArgs),
}

/// Parses the command line; a usage error becomes one line, like every other error.
fn parse() -> anyhow::Result<Result<Cli, ExitCode>> {
    use clap::error::ErrorKind;
    match Cli::try_parse() {
        Ok(cli) => Ok(Ok(cli)),
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                e.print()?;
                Ok(Err(ExitCode::SUCCESS))
            }
            ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                e.print()?;
                Ok(Err(ExitCode::from(2)))
            }
            _ => {
                let text = e.to_string();
                let first = text.lines().next().unwrap_or("invalid arguments");
                let first = first.strip_prefix("error: ").unwrap_or(first);
                Err(navfield::Error::Input(format!("{first} (see --help)")).into())
            }
        },
    }
}

pub fn run() -> anyhow::Result<ExitCode> {
    let cli = match parse()? {
        Ok(cli) => cli,
        Err(code) => return Ok(code),
    };
    match cli.command {
        Command::Check(a) => check::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Basin(a) => basin::run(a),
        Command::Field(a) => field::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Random(a) => random::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => sweep::merge(a),
        Command::Devices(a) => devices::run(a),
        Command::Bench(a) => bench::run(a),
    }
}
