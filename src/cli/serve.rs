//! `navfield serve`: the explorer, a local web app on this machine's backend.

use std::net::IpAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::args::BackendArg;

/// Serve the explorer: a page in the browser that draws one world's basins, field,
/// equilibria and trajectories, and redraws them as obstacles are dragged and k changes.
#[derive(Args, Debug)]
#[command(after_help = "Examples:
  navfield serve                          # the embedded default world (eight)
  navfield serve worlds/flat.toml --open  # and open the page in the browser
  navfield serve worlds/eight.toml --port 8080 --backend cpu

It prints one line, navfield explorer: http://127.0.0.1:PORT/, and serves until Ctrl-C. The page
is in the binary; every computation runs here, on --backend. The server listens on the loopback
address unless --bind says otherwise, answers only requests addressed to an IP address or
localhost at its port and, from a browser, only its own page's (not another site's). It reads
no file but WORLD and writes none: the page's exports are downloads. The JSON API the page uses
(/api/basin, /api/field, /api/equilibria, /api/trajectory, /api/continue, /api/check) is
documented in README, \"The explorer's API\", for scripts.")]
pub struct ServeArgs {
    /// The world to start with (TOML) [default: the embedded eight-obstacle world]
    pub world: Option<PathBuf>,
    /// The port; 0 picks a free one
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// The address to listen on; one other than the loopback address lets other machines in
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Where every computation runs [default: NAVFIELD_BACKEND, else auto]
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// Open the page in the desktop's browser
    #[arg(long)]
    pub open: bool,
}

pub fn run(args: ServeArgs) -> anyhow::Result<ExitCode> {
    let (world_toml, source) = match &args.world {
        Some(path) => {
            // Checked now, so that a bad world is the command's error, not the page's.
            navfield::input::load_world(path)?;
            (navfield::input::read_text(path)?, path.display().to_string())
        }
        None => (
            navfield::world::embedded::EIGHT_TOML.to_string(),
            "embedded: eight (worlds/eight.toml)".to_string(),
        ),
    };
    let backend = navfield::BackendChoice::resolve(args.backend.map(BackendArg::choice))?;
    navfield_server::serve(navfield_server::Options {
        world_toml,
        source,
        bind: args.bind,
        port: args.port,
        backend,
        open: args.open,
    })?;
    Ok(ExitCode::SUCCESS)
}
