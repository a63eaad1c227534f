//! Device setup, apart from the work: adapter choice by `WGPU_BACKEND` and
//! `WGPU_ADAPTER_NAME`, the device with the adapter's own limits, and error capture so that
//! a GPU failure becomes an `Error`, never a panic.

use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};

pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    errors: Arc<Mutex<Vec<String>>>,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter with its limits, for `navfield devices`.
pub fn adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits)> {
    let instance = instance();
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| (a.get_info(), a.limits()))
        .collect()
}

fn choose_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter> {
    match std::env::var("WGPU_ADAPTER_NAME") {
        Ok(wanted) if !wanted.is_empty() => {
            let wanted = wanted.to_lowercase();
            pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
                .into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&wanted))
                .ok_or_else(|| Error::NoGpu(format!("no GPU adapter matches WGPU_ADAPTER_NAME={wanted}")))
        }
        _ => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference:
                wgpu::PowerPreference::from_env().unwrap_or(wgpu::PowerPreference::HighPerformance),
            ..Default::default()
        }))
        .map_err(|e| Error::NoGpu(format!("no GPU adapter found ({e})"))),
    }
}

impl GpuContext {
    pub fn new() -> Result<GpuContext> {
        let instance = instance();
        let adapter = choose_adapter(&instance)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("navfield"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::NoGpu(format!("cannot open the GPU {}: {e}", info.name)))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        Ok(GpuContext { device, queue, info, limits, errors })
    }

    /// Fails with the first error the device reported since the last check.
    pub fn check(&self) -> Result<()> {
        let mut errors = self.errors.lock().map_err(|_| Error::Gpu("error log poisoned".into()))?;
        match errors.drain(..).next() {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    /// Waits for all submitted work.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| Error::Gpu(format!("waiting for the GPU: {e}")))?;
        self.check()
    }

    /// The most elements of `elem` bytes one storage binding may hold.
    pub fn max_binding_elems(&self, elem: usize) -> usize {
        let binding = self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size);
        (binding / elem as u64) as usize
    }

    /// Workgroup counts `(x, y)` and the row width in invocations for `n` invocations,
    /// within the per-dimension limit.
    pub fn dispatch_size(&self, n: usize) -> (u32, u32, u32) {
        let wg = crate::consts::WORKGROUP_SIZE as usize;
        let groups = n.div_ceil(wg).max(1);
        let max = self.limits.max_compute_workgroups_per_dimension as usize;
        let x = groups.min(max);
        let y = groups.div_ceil(x);
        (x as u32, y as u32, (x * wg) as u32)
    }

    pub fn storage_buffer(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        // Zero-length bindings are invalid; an empty array still gets one element's room.
        let mut padded;
        let contents = if bytes.is_empty() {
            padded = vec![0u8; 64];
            padded.as_mut_slice() as &[u8]
        } else {
            bytes
        };
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        })
    }

    /// Reads back `size` bytes of `buffer` from offset 0.
    pub fn read_back(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu("the read-back never finished".into()))?
            .map_err(|e| Error::Gpu(format!("reading back: {e}")))?;
        let data = slice.get_mapped_range().map_err(|e| Error::Gpu(format!("reading back: {e}")))?.to_vec();
        staging.unmap();
        Ok(data)
    }
}
