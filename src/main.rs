//! The `navfield` command line. Errors print one `error: ...` line; bad input exits with
//! status 2, internal failures with 1.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Before any thread exists: it may set an environment variable.
    navfield::engine::quiet_vulkan_layers();
    unix_signals();
    match cli::run() {
        Ok(code) => code,
        Err(err) => {
            // One line, whatever the names it quotes hold (a world's name, a file name).
            eprintln!("error: {}", navfield::text::printable(&format!("{err:#}")));
            // A layer's error reaches here as itself: the engine's (which the analyses share)
            // or the files layer's, which wraps it.
            let internal = err.chain().any(|c| {
                c.downcast_ref::<navfield::Error>().is_some_and(|e| !e.is_input())
                    || c.downcast_ref::<navfield::engine::Error>().is_some_and(|e| !e.is_input())
            });
            ExitCode::from(if internal { 1 } else { 2 })
        }
    }
}

/// Unix manners. A closed pipe on stdout ends the program quietly, as it does `head` or
/// `grep` (Rust ignores SIGPIPE, and a failed print would panic). SIGINT, SIGTERM and SIGHUP
/// remove the temporary files of outputs not yet in place before the program exits with
/// 128 + the signal; a sweep's journal stays, for `--resume`.
#[cfg(unix)]
fn unix_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    // SAFETY: restoring the default disposition of SIGPIPE, before any other thread exists.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_DFL) };
    match signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) {
        Ok(mut signals) => {
            std::thread::spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    navfield::output::remove_temporaries();
                    std::process::exit(128 + signal);
                }
            });
        }
        Err(e) => eprintln!(
            "note: cannot watch for interruptions ({e}); an interrupted run may leave .navfield-* files"
        ),
    }
}

#[cfg(not(unix))]
fn unix_signals() {}
