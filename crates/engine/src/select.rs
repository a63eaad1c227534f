//! `--backend auto|cpu|gpu` and `--precision f32|f64`: which backend a command runs on.

use std::str::FromStr;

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
