//! A backend that runs a batch in chunks and asks between them whether to stop, so that a
//! caller can interrupt a long run (Ctrl-C in the Python bindings) without a hook in every
//! kernel. An agent's result depends on its own start alone, so the chunks' results are the
//! whole batch's.

use super::{Backend, Batch};
use crate::basin::Grid;
use crate::error::{Error, Result};
use crate::field::{Field, FieldSample, Scene};
use crate::flow::{AgentResult, TracedPath};

pub struct Interruptible<'a> {
    inner: &'a dyn Backend,
    /// Agents per chunk.
    chunk: usize,
    /// True when the run must stop.
    stop: &'a dyn Fn() -> bool,
}

impl<'a> Interruptible<'a> {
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

    fn run(&self, batch: &Batch) -> Result<Vec<AgentResult>> {
        if batch.agents().len() <= self.chunk {
            self.check()?;
            return self.inner.run(batch);
        }
        let n = batch.agents().len();
        let mut out = Vec::with_capacity(n);
        for first in (0..n).step_by(self.chunk) {
            self.check()?;
            out.extend(self.inner.run(&batch.part(first..n.min(first + self.chunk)))?);
        }
        Ok(out)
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
