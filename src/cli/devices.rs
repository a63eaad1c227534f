//! `navfield devices`: the GPU adapters and the limits navfield works within.

use std::process::ExitCode;

use clap::Args;

/// List the GPU adapters wgpu finds (name, backend, device type), the limits navfield
/// uses, and whether each offers f64 flows and timestamp queries. Adapter choice follows
/// WGPU_BACKEND and WGPU_ADAPTER_NAME.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  navfield devices\n  WGPU_BACKEND=vulkan navfield devices")]
pub struct DevicesArgs {}

#[cfg(feature = "gpu")]
pub fn run(_args: DevicesArgs) -> anyhow::Result<ExitCode> {
    let adapters = navfield::engine::gpu::adapters();
    if adapters.is_empty() {
        println!("no GPU adapters found; navfield runs on the CPU");
        return Ok(ExitCode::SUCCESS);
    }
    for (i, (info, limits, features)) in adapters.iter().enumerate() {
        println!(
            "adapter {i}: {} ({:?}, {:?}), driver {} {}",
            info.name, info.backend, info.device_type, info.driver, info.driver_info
        );
        println!("  max_storage_buffer_binding_size     {}", limits.max_storage_buffer_binding_size);
        println!("  max_buffer_size                     {}", limits.max_buffer_size);
        println!("  max_compute_workgroups_per_dimension {}", limits.max_compute_workgroups_per_dimension);
        println!("  max_compute_invocations_per_workgroup {}", limits.max_compute_invocations_per_workgroup);
        println!("  max_storage_buffers_per_shader_stage {}", limits.max_storage_buffers_per_shader_stage);
        let yes = |f: wgpu::Features| if features.contains(f) { "yes" } else { "no" };
        // --precision f64 needs both: f64 arithmetic, and 64-bit integers to read exponents.
        println!(
            "  {:<36} {}",
            "f64 flows (--precision f64)",
            yes(wgpu::Features::SHADER_F64 | wgpu::Features::SHADER_INT64)
        );
        println!("  {:<36} {}", "timestamp queries (bench)", yes(wgpu::Features::TIMESTAMP_QUERY));
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "gpu"))]
pub fn run(_args: DevicesArgs) -> anyhow::Result<ExitCode> {
    println!("navfield was built without the gpu feature; it runs on the CPU");
    Ok(ExitCode::SUCCESS)
}
