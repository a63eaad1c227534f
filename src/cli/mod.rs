//! Subcommands. Each parses its flags, loads and checks every input before any work, and
//! writes outputs atomically only when the work succeeded.

mod args;
mod basin;
mod bench;
mod check;
mod continuation;
mod demo;
mod devices;
mod equilibria;
mod eval;
mod field;
mod merge_basin;
mod peak;
mod random;
#[cfg(feature = "serve")]
mod serve;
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
    Eval(eval::EvalArgs),
    Equilibria(equilibria::EquilibriaArgs),
    Continue(continuation::ContinueArgs),
    Demo(demo::DemoArgs),
    Random(random::RandomArgs),
    Sweep(sweep::SweepArgs),
    Merge(sweep::MergeArgs),
    MergeBasin(merge_basin::MergeBasinArgs),
    Devices(devices::DevicesArgs),
    Bench(bench::BenchArgs),
    #[cfg(feature = "serve")]
    Serve(serve::ServeArgs),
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
            // Bare `navfield` asks what the program does, which is no mistake: the help goes
            // to stdout (where `navfield | less` finds it) with status 0, as for --help.
            ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                print!("{}", e.render());
                Ok(Err(ExitCode::SUCCESS))
            }
            _ => Err(navfield::Error::input(one_line(&e.render().to_string())).into()),
        },
    }
}

/// clap's whole message on one line: what is wrong, the arguments it names, the allowed
/// values and its suggestion; the usage block gives way to "see --help".
fn one_line(message: &str) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut in_list = false;
    let mut lines = message.lines().peekable();
    while let Some(raw) = lines.next() {
        let line = raw.trim();
        if line.starts_with("Usage:") {
            // The usage block runs to the next blank line.
            while lines.peek().is_some_and(|l| !l.trim().is_empty()) {
                lines.next();
            }
            continue;
        }
        if line.is_empty() || line.starts_with("For more information") {
            continue;
        }
        let indented = raw.starts_with(' ');
        match parts.last_mut() {
            Some(last) if indented && !line.starts_with("tip:") => {
                // Indented lines continue the message above: a list after "...:" or a note
                // such as clap's "[possible values: ...]".
                if in_list {
                    last.push(',');
                }
                in_list = in_list || last.ends_with(':');
                last.push(' ');
                last.push_str(line);
            }
            _ => {
                in_list = false;
                parts.push(line.strip_prefix("error: ").unwrap_or(line).to_string());
            }
        }
    }
    if parts.is_empty() {
        parts.push("invalid arguments".into());
    }
    format!("{} (see --help)", parts.join("; "))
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
        Command::Eval(a) => eval::run(a),
        Command::Equilibria(a) => equilibria::run(a),
        Command::Continue(a) => continuation::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Random(a) => random::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => sweep::merge(a),
        Command::MergeBasin(a) => merge_basin::run(a),
        Command::Devices(a) => devices::run(a),
        Command::Bench(a) => bench::run(a),
        #[cfg(feature = "serve")]
        Command::Serve(a) => serve::run(a),
    }
}
