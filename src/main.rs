//! The `navfield` command line. Errors print one `error: ...` line; bad input exits with
//! status 2, internal failures with 1.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            let internal =
                err.chain().any(|c| c.downcast_ref::<navfield::Error>().is_some_and(|e| !e.is_input()));
            ExitCode::from(if internal { 1 } else { 2 })
        }
    }
}
