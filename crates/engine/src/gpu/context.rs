//! Device setup, apart from the work: adapter choice by `WGPU_BACKEND` and
//! `WGPU_ADAPTER_NAME`, the device with the adapter's own limits, and error capture so that
//! a GPU failure becomes an `Error`, never a panic.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::error::{Error, Result};

/// The environment variable that sets how long one wait for the GPU may take, in
/// milliseconds (docs/guide/src/backends.md).
pub const TIMEOUT_VAR: &str = "NAVFIELD_GPU_TIMEOUT_MS";

/// One wait covers one dispatch (sized to well under 100 ms) or one read-back: a wait this
/// long means a hung or far too slow device, not a long job.
const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);

/// The environment variable that sets how long one dispatch should take, in milliseconds.
pub const DISPATCH_VAR: &str = "NAVFIELD_GPU_DISPATCH_MS";

/// Far below a display watchdog's limit (a second or two; 100 ms where a desktop must stay
/// responsive), long enough that the per-dispatch wait for the live count costs little. A
/// GPU that drives no display may take longer dispatches (`DISPATCH_VAR`).
const DEFAULT_DISPATCH: Duration = Duration::from_millis(20);
/// A software adapter (llvmpipe) drives no display, and in 20 ms it takes so few steps per
/// agent that each dispatch's fixed work per agent (loading and storing its state, the
/// compaction) costs as much again (BENCHMARKS.md, "Specialization, f64, timestamps").
const SOFTWARE_DISPATCH: Duration = Duration::from_millis(200);
/// Agents per tile on a software adapter. A CPU running the kernel does about as much work
/// per agent per dispatch (loading and storing its state, the compaction) as for five steps,
/// and a 200 ms dispatch of a basin map's 4 194 304 agents holds only two or three steps:
/// so many fewer agents per tile keep some forty steps per dispatch (BENCHMARKS.md, "Two
/// tiles in flight").
const SOFTWARE_TILE: usize = 1 << 18;
/// llvmpipe (Mesa's gallivm) ends every loop of a shader invocation, silently, once all its
/// loops together have taken this many iterations (`LP_MAX_TGSI_LOOP_ITERATIONS`, "shared
/// between every loop"): an obstacle loop cut short mid-step gives a wrong step.
const LLVMPIPE_LOOP_LIMIT: u32 = 65_535;

/// One adapter's device and queue, the settings the backend sizes its work by, and the error
/// capture that turns the device's failures into `Error::Gpu` at the next `check` or wait.
/// Dropping it after a timed-out wait leaks the queue rather than hang the process.
pub struct GpuContext {
    /// The device, opened with the adapter's own limits.
    pub device: wgpu::Device,
    /// Its queue: every submission and buffer write goes through it.
    pub queue: wgpu::Queue,
    /// The adapter's name, API and type, which name the backend and its identity.
    pub info: wgpu::AdapterInfo,
    /// The adapter's limits, which the device was opened with: they size bindings and
    /// dispatches.
    pub limits: wgpu::Limits,
    /// How long one wait for submitted work may take before it fails with `Error::Gpu`.
    pub timeout: Duration,
    /// How long one dispatch should take: the backend adapts its steps per dispatch to it.
    pub dispatch_target: Duration,
    /// The most agents one tile should hold, where fewer than a storage binding's run faster
    /// (a software adapter); `None` fills the binding.
    pub tile_limit: Option<usize>,
    /// The loop iterations an invocation may take in all, on an adapter that limits them
    /// (llvmpipe); the backend keeps each dispatch's steps within it.
    pub loop_limit: Option<u32>,
    /// Nanoseconds per timestamp tick, where the adapter has timestamp queries (requested
    /// whenever it does: `bench` times the kernel with them).
    pub timestamp_period: Option<f32>,
    errors: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    /// Set when a wait timed out: the GPU may never finish that work.
    hung: AtomicBool,
}

impl Drop for GpuContext {
    fn drop(&mut self) {
        // The last handle to a queue waits, with no limit, for the GPU to go idle: after a
        // wait that timed out that may be forever, so one handle is kept alive instead and
        // the process can report the error and exit.
        if self.hung.load(Ordering::Relaxed) {
            std::mem::forget(self.queue.clone());
        }
    }
}

/// A duration in milliseconds from the environment variable `var`, or `default` when it is
/// unset.
fn millis_from_env(var: &str, default: Duration) -> Result<Duration> {
    match std::env::var(var) {
        Err(_) => Ok(default),
        Ok(v) => match v.trim().parse::<u64>() {
            Ok(ms) if ms > 0 => Ok(Duration::from_millis(ms)),
            _ => Err(Error::Input(format!("{var}={v}: expected a positive number of milliseconds"))),
        },
    }
}

/// The wait limit and the dispatch target from the environment (`dispatch` when it is
/// unset), the target kept to a tenth of the limit: one closer to it would turn a slow
/// dispatch into a timeout.
fn durations_from_env(dispatch: Duration) -> Result<(Duration, Duration)> {
    let timeout = millis_from_env(TIMEOUT_VAR, DEFAULT_TIMEOUT)?;
    let dispatch = millis_from_env(DISPATCH_VAR, dispatch)?;
    Ok((timeout, dispatch.min(timeout / 10)))
}

fn instance() -> wgpu::Instance {
    crate::select::quiet_vulkan_layers();
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter with its limits and features, for `navfield devices`.
pub fn adapters() -> Vec<(wgpu::AdapterInfo, wgpu::Limits, wgpu::Features)> {
    let instance = instance();
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .map(|a| (a.get_info(), a.limits(), a.features()))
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

/// What a feature gives navfield, for the error when an adapter lacks one it needs.
fn feature_use(f: wgpu::Features) -> &'static str {
    if f.contains(wgpu::Features::SHADER_F64) {
        "f64 arithmetic, for --precision f64"
    } else {
        "a feature navfield needs"
    }
}

impl GpuContext {
    /// A device on the chosen adapter with `features` (which it must offer), timestamp
    /// queries where it has them, and its own limits.
    pub fn new(features: wgpu::Features) -> Result<GpuContext> {
        // A bad setting is reported before any adapter is looked for.
        durations_from_env(DEFAULT_DISPATCH)?;
        let instance = instance();
        let adapter = choose_adapter(&instance)?;
        let info = adapter.get_info();
        let software = info.device_type == wgpu::DeviceType::Cpu;
        let llvmpipe = [&info.name, &info.driver].iter().any(|s| s.contains("llvmpipe"));
        let (timeout, dispatch_target) =
            durations_from_env(if software { SOFTWARE_DISPATCH } else { DEFAULT_DISPATCH })?;
        let limits = adapter.limits();
        let missing = features - adapter.features();
        if !missing.is_empty() {
            return Err(Error::NoGpu(format!(
                "the GPU adapter {} lacks {missing:?} ({})",
                info.name,
                feature_use(missing)
            )));
        }
        let stamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("navfield"),
            required_features: if stamps { features | wgpu::Features::TIMESTAMP_QUERY } else { features },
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
        let lost = Arc::new(Mutex::new(None));
        let sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut v) = sink.lock() {
                let detail = if message.is_empty() { String::new() } else { format!(": {message}") };
                *v = Some(format!("the GPU device was lost ({reason:?}){detail}"));
            }
        });
        let timestamp_period = stamps.then(|| queue.get_timestamp_period());
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
            timeout,
            dispatch_target,
            tile_limit: software.then_some(SOFTWARE_TILE),
            loop_limit: llvmpipe.then_some(LLVMPIPE_LOOP_LIMIT),
            timestamp_period,
            errors,
            lost,
            hung: AtomicBool::new(false),
        })
    }

    /// Fails if the device was lost.
    fn lost(&self) -> Result<()> {
        match self.lost.lock().map_err(|_| Error::Gpu("device state poisoned".into()))?.clone() {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    /// wgpu's poll, with its failures as `Error::Gpu`. It panics where the driver reports
    /// the device lost: that panic is caught here, and the device-lost callback, which
    /// wgpu runs before it, has the reason.
    fn poll(&self, poll_type: wgpu::PollType) -> Result<()> {
        self.lost()?;
        let polled = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.device.poll(poll_type)));
        match polled {
            Ok(Ok(_)) => self.lost(),
            Ok(Err(wgpu::PollError::Timeout)) => {
                self.hung.store(true, Ordering::Relaxed);
                Err(Error::Gpu(format!(
                    "the GPU did not finish within {} ms ({TIMEOUT_VAR} sets the limit)",
                    self.timeout.as_millis()
                )))
            }
            Ok(Err(e)) => Err(Error::Gpu(format!("waiting for the GPU: {e}"))),
            Err(_) => {
                self.lost()?;
                Err(Error::Gpu("the GPU failed while navfield waited for it".into()))
            }
        }
    }

    /// Fails if the device was lost, or with the first error it reported since the last
    /// check.
    pub fn check(&self) -> Result<()> {
        // A poll runs the device-lost callback of a device that was lost since.
        self.poll(wgpu::PollType::Poll)?;
        let mut errors = self.errors.lock().map_err(|_| Error::Gpu("error log poisoned".into()))?;
        match errors.drain(..).next() {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    /// Waits for all submitted work, at most `timeout`.
    pub fn wait(&self) -> Result<()> {
        self.poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(self.timeout) })?;
        self.check()
    }

    /// Destroys the device, as a lost one: for tests of the failure path.
    #[doc(hidden)]
    pub fn destroy_device(&self) {
        self.device.destroy();
    }

    /// The most elements of `elem` bytes one storage binding may hold.
    pub fn max_binding_elems(&self, elem: usize) -> usize {
        let binding = self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size);
        (binding / elem as u64) as usize
    }

    /// The elements of `elem` bytes a uniform array of the advance kernel holds: one uniform
    /// binding's worth, at most 64 KiB (what NVIDIA's constant banks hold; a larger one only
    /// makes every binding of it larger).
    pub fn uniform_elems(&self, elem: usize) -> usize {
        let binding = self.limits.max_uniform_buffer_binding_size.min(64 << 10);
        (binding / elem as u64) as usize
    }

    /// Workgroup counts `(x, y)` and the row width in invocations for `n` invocations,
    /// within the per-dimension limit.
    pub fn dispatch_size(&self, n: usize) -> (u32, u32, u32) {
        let wg = crate::shaders::WORKGROUP_SIZE as usize;
        let groups = n.div_ceil(wg).max(1);
        let max = self.limits.max_compute_workgroups_per_dimension as usize;
        let x = groups.min(max);
        let y = groups.div_ceil(x);
        (x as u32, y as u32, (x * wg) as u32)
    }

    /// A storage buffer holding `bytes` (at least 64 bytes long), which can also be copied to
    /// and read back (`buffer_with`).
    pub fn storage_buffer(&self, label: &str, bytes: &[u8]) -> wgpu::Buffer {
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        self.buffer_with(label, bytes, usage)
    }

    /// A zeroed storage buffer of `size` bytes, for a shader to write.
    pub fn storage_empty(&self, label: &str, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A buffer holding `bytes`, written through the queue rather than mapped at creation:
    /// wgpu panics when it cannot map a new buffer (on a lost device), while a failed write
    /// is reported as a device error, which `check` turns into `Error::Gpu`.
    pub fn buffer_with(&self, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        // Zero-length bindings are invalid: an empty array still gets 64 bytes of room.
        let size = (bytes.len() as u64).max(64).next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if !bytes.is_empty() {
            let mut padded = bytes.to_vec();
            padded.resize(bytes.len().next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT as usize), 0);
            self.queue.write_buffer(&buffer, 0, &padded);
        }
        buffer
    }

    /// Reads back `size` bytes of `buffer` from offset 0.
    pub fn read_back(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        self.submit_and_read(self.device.create_command_encoder(&Default::default()), buffer, size)
    }

    /// Submits the work in `enc` and reads back `size` bytes of `buffer` after it, in one
    /// submission: some drivers (llvmpipe) block a submit until the previous one is done,
    /// which a second submit would do outside the time-limited wait.
    pub fn submit_and_read(
        &self,
        enc: wgpu::CommandEncoder,
        buffer: &wgpu::Buffer,
        size: u64,
    ) -> Result<Vec<u8>> {
        let mut read = self.collect(self.submit_reading(enc, &[(buffer, size)]))?;
        read.pop().ok_or_else(|| Error::Gpu("the read-back never finished".into()))
    }

    /// Submits the work in `enc` with copies of the first `size` bytes of each buffer of
    /// `reads` after it, and returns at once: the host may work while the GPU does, then
    /// `collect` the bytes.
    pub fn submit_reading(&self, mut enc: wgpu::CommandEncoder, reads: &[(&wgpu::Buffer, u64)]) -> Reading {
        let staging: Vec<wgpu::Buffer> = reads
            .iter()
            .map(|&(buffer, size)| {
                let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("staging"),
                    size,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                enc.copy_buffer_to_buffer(buffer, 0, &staging, 0, size);
                staging
            })
            .collect();
        self.queue.submit([enc.finish()]);
        let mapped = staging
            .iter()
            .map(|b| {
                let (tx, rx) = std::sync::mpsc::channel();
                b.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                    let _ = tx.send(r);
                });
                rx
            })
            .collect();
        Reading { staging, mapped }
    }

    /// Waits for a submission, at most `timeout`, and returns its read-backs in order, or
    /// `Error::Interrupted` when the caller asks to stop ([`crate::interrupt::check`]).
    pub fn collect(&self, reading: Reading) -> Result<Vec<Vec<u8>>> {
        self.wait()?;
        let mut out = Vec::with_capacity(reading.staging.len());
        for (staging, mapped) in reading.staging.iter().zip(&reading.mapped) {
            // A completed wait has run the callback: never block on it.
            mapped
                .try_recv()
                .map_err(|_| Error::Gpu("the read-back never finished".into()))?
                .map_err(|e| Error::Gpu(format!("reading back: {e}")))?;
            let slice = staging.slice(..);
            out.push(
                slice.get_mapped_range().map_err(|e| Error::Gpu(format!("reading back: {e}")))?.to_vec(),
            );
            staging.unmap();
        }
        // Every dispatch ends in a wait here, so a caller's stop (Ctrl-C in Python, through an
        // `Interruptible` around the backend) is asked between dispatches: a tile of a
        // 4M-pixel map runs for minutes on a software adapter. Nothing is in flight now, so
        // the caller can simply drop the tiles' buffers.
        crate::interrupt::check()?;
        Ok(out)
    }
}

/// A submission's read-backs (`GpuContext::submit_reading`), mapped when the GPU is done.
pub struct Reading {
    staging: Vec<wgpu::Buffer>,
    mapped: Vec<std::sync::mpsc::Receiver<std::result::Result<(), wgpu::BufferAsyncError>>>,
}
