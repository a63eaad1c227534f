//! A backend that runs a batch in chunks and asks between them whether to stop, so that a
//! caller can interrupt a long run (Ctrl-C in the Python bindings) without a hook in every
//! kernel. An agent's result depends on its own start alone, so the chunks' results are the
//! whole batch's.

use std::cell::RefCell;
use std::collections::VecDeque;

use super::{Backend, Batch};
use crate::error::{Error, Result};
use crate::grid::Grid;
use navfield_math::field::{Field, FieldSample, Scene};
use navfield_math::flow::{AgentResult, TracedPath};

/// Wraps a backend so that `run` and `run_stream` hand it their batches in chunks of at most
/// `chunk` agents and ask `stop` before each; `trace`, `sample` and `raster` ask once, before
/// they start. A stop fails the call with `Error::Interrupted`; results already handed to
/// `done` stay delivered. Name, identity and results are the inner backend's.
pub struct Interruptible<'a> {
    inner: &'a dyn Backend,
    /// Agents per chunk.
    chunk: usize,
    /// True when the run must stop.
    stop: &'a dyn Fn() -> bool,
}

impl<'a> Interruptible<'a> {
    /// `inner` in chunks of `chunk` agents (at least 1), stopping when `stop` returns true.
    pub fn new(inner: &'a dyn Backend, chunk: usize, stop: &'a dyn Fn() -> bool) -> Self {
        Interruptible { inner, chunk: chunk.max(1), stop }
    }

    fn check(&self) -> Result<()> {
        if (self.stop)() { Err(Error::Interrupted) } else { Ok(()) }
    }
}

impl Backend for Interruptible<'_> {
    fn name(&self) -> String {
        self.inner.name()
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
    /// chunk), each batch's results gathered for `done`.
    fn run_stream(
        &self,
        next: &mut dyn FnMut() -> Result<Option<Batch>>,
        done: &mut dyn FnMut(Vec<AgentResult>) -> Result<()>,
    ) -> Result<()> {
        // Chunks per batch, in order, for the results' side.
        let chunks: RefCell<VecDeque<usize>> = RefCell::new(VecDeque::new());
        let mut current: Option<(Batch, usize)> = None;
        let mut next_chunk = || -> Result<Option<Batch>> {
            loop {
                if let Some((batch, at)) = current.as_mut() {
                    let n = batch.agents().len();
                    if *at < n.max(1) {
                        self.check()?;
                        let part = batch.part(*at..n.min(*at + self.chunk));
                        *at += self.chunk;
                        return Ok(Some(part));
                    }
                }
                let Some(batch) = next()? else { return Ok(None) };
                chunks.borrow_mut().push_back(batch.agents().len().max(1).div_ceil(self.chunk));
                current = Some((batch, 0));
            }
        };
        let (mut gathered, mut got) = (Vec::new(), 0);
        let mut chunk_done = |results: Vec<AgentResult>| -> Result<()> {
            gathered.extend(results);
            got += 1;
            if chunks.borrow().front() != Some(&got) {
                return Ok(());
            }
            chunks.borrow_mut().pop_front();
            got = 0;
            done(std::mem::take(&mut gathered))
        };
        self.inner.run_stream(&mut next_chunk, &mut chunk_done)
    }

    fn trace(&self, batch: &Batch, every: u32) -> Result<Vec<(TracedPath, AgentResult)>> {
        self.check()?;
        self.inner.trace(batch, every)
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
