//! A backend that runs a batch in chunks and asks between them whether to stop, so that a
//! caller can interrupt a long run (Ctrl-C in the Python bindings) without a hook in every
//! kernel. An agent's result depends on its own start alone, so the chunks' results are the
//! whole batch's. A backend whose one chunk can take long (the GPU's stream, on a slow or
//! software adapter) also asks, between its dispatches, through [`check`].

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

use super::{Backend, Batch};
use crate::error::{Error, Result};
use crate::grid::Grid;
use navfield_math::field::{Field, FieldSample, Scene};
use navfield_math::flow::{AgentResult, TracedPath};

/// Wraps a backend so that `run` and `run_stream` hand it their batches in chunks of at most
/// `chunk` agents (fewer where they are slow: see `run_stream`) and ask `stop` before each;
/// `trace`, `sample` and `raster` ask once, before they start. A stop fails the call with
/// `Error::Interrupted`; results already handed to `done` stay delivered. Name, identity and
/// results are the inner backend's.
pub struct Interruptible<'a> {
    inner: &'a dyn Backend,
    /// Agents per chunk, at most.
    chunk: usize,
    /// True when the run must stop.
    stop: &'a dyn Fn() -> bool,
    /// What a chunk of a backend that runs them one at a time should take.
    chunk_time: Duration,
}

impl<'a> Interruptible<'a> {
    /// `inner` in chunks of `chunk` agents (at least 1), stopping when `stop` returns true.
    pub fn new(inner: &'a dyn Backend, chunk: usize, stop: &'a dyn Fn() -> bool) -> Self {
        Interruptible { inner, chunk: chunk.max(1), stop, chunk_time: CHUNK_TIME }
    }

    /// The same, with chunks sized to take about `chunk_time` (`CHUNK_TIME` by default):
    /// shorter for a caller that must see a stop sooner (the explorer, where a newer request
    /// ends an older one), at the cost of a little overhead per chunk.
    pub fn with_chunk_time(mut self, chunk_time: Duration) -> Self {
        self.chunk_time = chunk_time;
        self
    }

    fn check(&self) -> Result<()> {
        if (self.stop)() { Err(Error::Interrupted) } else { Ok(()) }
    }

    /// Runs `f` with `stop` as this thread's [`check`], so that the inner backend can ask
    /// within a chunk too, and so can work that uses no backend (an analysis that asks
    /// between its steps, as `continue_in_k` does between values of k).
    pub fn scoped<T>(&self, f: impl FnOnce() -> T) -> T {
        let stop: *const (dyn Fn() -> bool + '_) = self.stop;
        // SAFETY: only the lifetime is erased. The pointer is stored in this thread's slot
        // for the duration of `f` alone: `Restore` puts the previous value back when this
        // frame ends, unwinding included, so `check` never calls it after `self.stop`'s
        // borrow ends, and no other thread sees the slot.
        let stop: *const (dyn Fn() -> bool + 'static) = unsafe { std::mem::transmute(stop) };
        let _restore = Restore(STOP.replace(Some(stop)));
        f()
    }
}

/// What one chunk of a backend that runs them one at a time should take by default: a stop
/// waits for the chunk running when it is asked.
const CHUNK_TIME: Duration = Duration::from_millis(200);
/// The fewest agents of such a chunk, however slow they are: enough for every core.
const MIN_CHUNK: usize = 256;
/// The first chunk, before any has been timed.
const FIRST_CHUNK: usize = 4 * MIN_CHUNK;

/// The agents that take about `chunk_time`, from a chunk of `len` that took `took`: at
/// least `MIN_CHUNK`, and at most four times `len`, so that one fast chunk does not make
/// the next one huge.
fn rescaled(len: usize, took: Duration, chunk_time: Duration) -> usize {
    let wanted = len as f64 * chunk_time.as_secs_f64() / took.as_secs_f64().max(1e-6);
    (wanted as usize).clamp(MIN_CHUNK, 4 * len.max(MIN_CHUNK))
}

thread_local! {
    /// The `stop` of the innermost `Interruptible` call running on this thread, if any.
    static STOP: Cell<Option<*const (dyn Fn() -> bool + 'static)>> = const { Cell::new(None) };
}

/// Puts the slot's previous value back.
struct Restore(Option<*const (dyn Fn() -> bool + 'static)>);

impl Drop for Restore {
    fn drop(&mut self) {
        STOP.set(self.0);
    }
}

/// `Err(Interrupted)` when the `Interruptible` call running on this thread asks to stop;
/// `Ok` when it does not, or when none runs here. Backends call it between long steps of
/// one chunk (the GPU between dispatches); it costs what the caller's `stop` costs (the
/// Python bindings' takes the GIL to check for signals), so not in inner loops.
pub fn check() -> Result<()> {
    match STOP.get() {
        // SAFETY: set by `Interruptible::scoped` on this thread, which clears it before its
        // `stop` goes out of scope.
        Some(stop) if unsafe { (*stop)() } => Err(Error::Interrupted),
        _ => Ok(()),
    }
}

impl Backend for Interruptible<'_> {
    fn name(&self) -> String {
        self.inner.name()
    }

    fn h_jacobian(
        &self,
        scene: &Scene,
        field: &Field,
        points: &[[f64; 3]],
    ) -> Result<Vec<crate::simd::HJacobian>> {
        self.inner.h_jacobian(scene, field, points)
    }

    fn identity(&self) -> String {
        self.inner.identity()
    }

    /// The batch's chunks, streamed (a copy of its agents is what `run_stream` takes).
    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>> {
        let mut once = Some(batch.part(0..batch.agents().len()));
        let mut out = None;
        self.run_stream(&mut || Ok(once.take()), &mut |results| {
            out = Some(results);
            Ok(())
        })?;
        out.ok_or_else(|| Error::Internal("a batch's results never came".into()))
    }

    /// The inner backend's stream of every batch's chunks (an empty batch is one empty
    /// chunk), each batch's results gathered for `done`. Where the inner backend runs one
    /// chunk at a time (it asks for the next only once the last one's results are back, as
    /// the CPU does), chunks are sized to take about `CHUNK_TIME`, so that a stop is seen
    /// that soon whatever an agent costs; a backend that asks for more while chunks are in
    /// flight (the GPU's stream, which asks `check` itself between dispatches) gets them at
    /// the full `chunk`.
    fn run_stream(
        &self,
        next: &mut dyn FnMut() -> Result<Option<Batch>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        // Agents per batch still to come back, in order, for the results' side.
        let pending: RefCell<VecDeque<usize>> = RefCell::new(VecDeque::new());
        // Chunks handed to the inner backend, and those whose results came back.
        let (handed, returned) = (Cell::new(0usize), Cell::new(0usize));
        let mut size = self.chunk.min(FIRST_CHUNK);
        let mut last: Option<(Instant, usize)> = None;
        let mut current: Option<(Batch, usize)> = None;
        let mut next_chunk = || -> Result<Option<Batch>> {
            loop {
                if let Some((batch, at)) = current.as_mut() {
                    let n = batch.agents().len();
                    if *at < n.max(1) {
                        self.check()?;
                        size = match last {
                            // The last chunk ran alone: its time says what a chunk costs.
                            Some((started, len)) if returned.get() == handed.get() => {
                                rescaled(len, started.elapsed(), self.chunk_time).min(self.chunk)
                            }
                            Some(_) => self.chunk,
                            None => size,
                        };
                        let end = n.min(*at + size);
                        let part = batch.part(*at..end);
                        last = Some((Instant::now(), end - *at));
                        handed.set(handed.get() + 1);
                        *at = end.max(*at + 1);
                        return Ok(Some(part));
                    }
                }
                let Some(batch) = next()? else { return Ok(None) };
                pending.borrow_mut().push_back(batch.agents().len());
                current = Some((batch, 0));
            }
        };
        let mut gathered = Vec::new();
        let mut chunk_done = |results: Vec<AgentResult>| -> Result<()> {
            returned.set(returned.get() + 1);
            gathered.extend(results);
            if pending.borrow().front() != Some(&gathered.len()) {
                return Ok(());
            }
            pending.borrow_mut().pop_front();
            done(std::mem::take(&mut gathered))
        };
        self.scoped(|| self.inner.run_stream(&mut next_chunk, &mut chunk_done))
    }

    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        self.check()?;
        self.scoped(|| self.inner.trace(batch, every))
    }

    fn sample(&self, scene: &Scene, field: &Field, points: &[[f64; 3]]) -> Result<Vec<FieldSample>> {
        self.check()?;
        self.inner.sample(scene, field, points)
    }

    fn raster(&self, scene: &Scene, field: &Field, grid: &Grid) -> Result<Vec<FieldSample>> {
        self.check()?;
        self.inner.raster(scene, field, grid)
    }

    fn batch_len(&self) -> usize {
        self.inner.batch_len()
    }

    fn phases(&self) -> Vec<(&'static str, std::time::Duration)> {
        self.inner.phases()
    }
}
