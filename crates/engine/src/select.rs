//! `--backend auto|cpu|gpu` and `--precision f32|f64`: which backend a command runs on.

use std::path::Path;
use std::str::FromStr;
use std::sync::Once;

use super::Backend;
use super::cpu::CpuBackend;
use crate::error::{Error, Result};
use crate::shaders::Precision;

/// The backend a command asked for (`--backend`, else `NAVFIELD_BACKEND`, else `auto`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// A GPU adapter when there is one, else the CPU (said once on stderr).
    Auto,
    /// The CPU backend, always f64.
    Cpu,
    /// The GPU backend, or `Error::NoGpu` where no adapter can be had (a software adapter
    /// such as llvmpipe is accepted).
    Gpu,
}

impl FromStr for BackendChoice {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "cpu" => Ok(BackendChoice::Cpu),
            "gpu" => Ok(BackendChoice::Gpu),
            _ => Err(format!("unknown backend '{s}' (expected auto, cpu or gpu)")),
        }
    }
}

impl BackendChoice {
    /// The flag's value, else `NAVFIELD_BACKEND`, else auto.
    pub fn resolve(flag: Option<BackendChoice>) -> Result<BackendChoice> {
        match flag {
            Some(c) => Ok(c),
            None => match std::env::var("NAVFIELD_BACKEND") {
                Ok(v) if !v.is_empty() => {
                    v.parse().map_err(|e: String| Error::Input(format!("NAVFIELD_BACKEND: {e}")))
                }
                _ => Ok(BackendChoice::Auto),
            },
        }
    }
}

/// The backend for `choice` with the GPU's flows in `precision` (f32 when `None`; the CPU
/// path is f64 whatever is asked, and refuses an explicit f32), and with `Auto` and no
/// adapter a note saying why it runs on the CPU (for the caller to show once, after it has
/// checked its input).
pub fn select_backend(
    choice: BackendChoice,
    precision: Option<Precision>,
) -> Result<(Box<dyn Backend>, Option<String>)> {
    let gpu_precision = precision.unwrap_or_default();
    match choice {
        BackendChoice::Cpu if precision == Some(Precision::F32) => {
            Err(Error::Input("--precision f32 applies to the GPU; the CPU path computes in f64".into()))
        }
        BackendChoice::Cpu => Ok((Box::new(CpuBackend::default()), None)),
        BackendChoice::Gpu => Ok((gpu_backend(false, gpu_precision)?, None)),
        BackendChoice::Auto => match gpu_backend(true, gpu_precision) {
            Ok(b) => Ok((b, None)),
            // A bad setting (e.g. NAVFIELD_GPU_TIMEOUT_MS) is the user's to fix, not a reason
            // to fall back quietly.
            Err(Error::Input(e)) => Err(Error::Input(e)),
            Err(e) => Ok((Box::new(CpuBackend::default()), Some(format!("running on the CPU (f64): {e}")))),
        },
    }
}

/// `hardware_only`: refuse a software adapter such as llvmpipe (slower than the CPU path)
/// unless `WGPU_ADAPTER_NAME` asked for it by name.
#[cfg(feature = "gpu")]
fn gpu_backend(hardware_only: bool, precision: Precision) -> Result<Box<dyn Backend>> {
    let gpu = super::gpu::GpuBackend::with_precision(precision)?;
    let info = &gpu.context().info;
    let named = std::env::var("WGPU_ADAPTER_NAME").is_ok_and(|v| !v.is_empty());
    if hardware_only && info.device_type == wgpu::DeviceType::Cpu && !named {
        return Err(Error::NoGpu(format!(
            "only a software adapter ({}) was found; --backend gpu uses it",
            info.name
        )));
    }
    Ok(Box::new(gpu))
}

#[cfg(not(feature = "gpu"))]
fn gpu_backend(_hardware_only: bool, _precision: Precision) -> Result<Box<dyn Backend>> {
    Err(Error::NoGpu("navfield was built without the gpu feature".into()))
}

/// Keeps Mesa's "error: XDG_RUNTIME_DIR is invalid or not set in the environment." off
/// stderr, where it reads exactly like navfield's own `error:` lines. Mesa's device-select
/// Vulkan layer, loaded into every Vulkan instance, asks Wayland for the desktop's GPU, and
/// libwayland prints that line wherever there is no desktop session (servers, CI,
/// containers: no absolute XDG_RUNTIME_DIR). The layer only reorders the adapters for a
/// desktop, and navfield picks its adapter itself (`WGPU_ADAPTER_NAME`), so there the layer
/// is turned off by its own switch, `NODEVICE_SELECT=1`; not if the user set that switch or
/// `MESA_VK_DEVICE_SELECT`. That changes nothing else in the process: pointing
/// XDG_RUNTIME_DIR at a private directory instead would also change it for every other
/// library and every child process.
///
/// Setting a variable is unsafe while another thread may read the environment (C's
/// `getenv` takes no lock), so front ends call this first, before they start threads (the
/// Python module at import, as the command line sets the same at the top of `main`); the
/// GPU backend calls it again before it creates a wgpu instance, for other callers of the
/// library, where a `Once` makes it a no-op after the first call.
pub fn quiet_vulkan_layers() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let session = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| Path::new(&d).is_absolute());
        let chosen =
            ["NODEVICE_SELECT", "MESA_VK_DEVICE_SELECT"].iter().any(|v| std::env::var_os(v).is_some());
        if !session && !chosen {
            // SAFETY: first called by the front ends before they start threads (see above);
            // a later first call (a library caller that made threads) races only with C
            // code reading the environment in those threads, and Rust's own readers are
            // locked against it.
            unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
        }
    });
}
