//! The `navfield` command line. Errors print one `error: ...` line; bad input exits with
//! status 2, internal failures with 1.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    quiet_vulkan_layers();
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

/// Mesa's device-select Vulkan layer prints "error: XDG_RUNTIME_DIR is invalid" on stderr
/// when there is no desktop session, as on servers and CI; it selects nothing navfield needs
/// (wgpu picks the adapter), so it is disabled there.
fn quiet_vulkan_layers() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() && std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: called first thing in main, before any other thread exists.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}
