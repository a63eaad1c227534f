//! navfield's explorer: the HTTP server behind `navfield serve`, and the page it serves.
//!
//! The page (plain ES modules in `page/`, embedded in the binary) draws one world and asks the
//! server for its basin map, field picture, equilibria, trajectories and continuation in k
//! through a JSON API (`/api/...`, the guide's explorer page, "The API"). The server is a front end:
//! each endpoint runs the analyses the command line runs, on the backend `--backend` chose,
//! and answers with the command's own outputs. It reads no file but the starting world and
//! writes none: exports are downloads.

#![warn(missing_docs)]

mod answers;
mod assets;
mod edit;
mod guard;
mod jobs;
mod request;
mod routes;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;

use navfield_engine::BackendChoice;
use navfield_files::{Error, Result};

/// What `navfield serve` was asked for.
pub struct Options {
    /// The starting world's TOML text (checked before the server starts).
    pub world_toml: String,
    /// Where it came from, as the page shows it.
    pub source: String,
    /// The address to listen on (loopback unless asked otherwise).
    pub bind: IpAddr,
    /// The port; 0 picks a free one.
    pub port: u16,
    /// The backend every job runs on.
    pub backend: BackendChoice,
    /// Open the page in the desktop's browser once the server listens.
    pub open: bool,
}

/// Serves until the process is stopped (Ctrl-C): prints `navfield explorer: http://ADDR:PORT/` once it
/// listens. An error in one request is that request's answer, never the server's end.
pub fn serve(options: Options) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| Error::internal(format!("starting the server's runtime: {e}")))?;
    runtime.block_on(run(options))
}

async fn run(options: Options) -> Result<()> {
    let addr = SocketAddr::new(options.bind, options.port);
    let listener = tokio::net::TcpListener::bind(addr).await.map_err(|e| {
        Error::input(format!("--bind {} --port {}: cannot listen there: {e}", options.bind, options.port))
    })?;
    // The port first: a busy one is refused before a GPU is set up.
    let jobs = jobs::Jobs::start(options.backend)?;
    let local = listener.local_addr().map_err(|e| Error::internal(format!("the server's address: {e}")))?;
    let app = Arc::new(routes::App { jobs, start: (options.world_toml, options.source), port: local.port() });
    let url = format!("http://{local}/");
    // One line, flushed at once: scripts and tests read the port from it.
    {
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "navfield explorer: {url}");
        let _ = out.flush();
    }
    if options.open {
        open_browser(&url);
    }
    // Ctrl-C ends the process (the binary's signal handler: status 130); the server holds
    // no file to finish and no temporary to remove.
    axum::serve(listener, routes::router(app))
        .await
        .map_err(|e| Error::internal(format!("the server stopped: {e}")))
}

/// Opens `url` with the desktop's opener; where there is none, says so and goes on.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener)
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        eprintln!("note: --open: could not start {opener} ({e}); open {url} in a browser");
    }
}
