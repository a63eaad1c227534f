//! Long calls: the work runs with the GIL released, so other Python threads go on; between
//! chunks of agents it checks for Ctrl-C (and for an exception from the progress callback),
//! and stops with that exception; a panic becomes a `RuntimeError`, never a crash.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use navfield::engine::interrupt::Interruptible;
use navfield::{Backend, BackendChoice, CpuBackend, Precision, select_backend};
use pyo3::prelude::*;

use crate::convert::py_err;

/// The most agents per chunk between two checks for Ctrl-C on the CPU, whose chunks are
/// timed to a fraction of a second each (`Interruptible::run_stream`).
const CHUNK: usize = 1 << 15;

/// The chunk for `backend`: `CHUNK`, or a sixteenth of the agents a GPU takes per call
/// (262 144 of `Backend::batch_len`'s 4 194 304), enough to fill an H100's resident threads
/// (135-270 thousand) where 32 768 would leave most of it idle. (On llvmpipe, which `auto`
/// never picks, a chunk then takes minutes.)
fn chunk_for(backend: &dyn Backend) -> usize {
    CHUNK.max(backend.batch_len() / 16)
}

/// Where a long call runs.
#[derive(Clone, Copy)]
pub enum On {
    /// The backend chosen by `backend=` and `precision=`.
    Backend((BackendChoice, Option<Precision>)),
    /// The f64 CPU path (field values, equilibria).
    Cpu,
}

/// `progress=`: `None`/`False` for none, `True` for a tqdm bar, or a callable
/// `progress(done, total)`.
/// Returns the callable and whether it is a bar of ours, to close at the end.
fn callback(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Option<(Py<PyAny>, bool)>> {
    let Some(p) = progress else { return Ok(None) };
    if p.is_none() || p.is_instance_of::<pyo3::types::PyBool>() && !p.extract::<bool>()? {
        return Ok(None);
    }
    if p.is_instance_of::<pyo3::types::PyBool>() {
        let bar = py.import("navfield._progress")?.getattr("Bar")?.call1((what,))?;
        return Ok(Some((bar.unbind(), true)));
    }
    if !p.is_callable() {
        return Err(crate::convert::value_error(
            "progress must be None, True or a callable progress(done, total)",
        ));
    }
    Ok(Some((p.clone().unbind(), false)))
}

/// Runs `work(backend, progress)` with the GIL released. `progress(done, total)` reaches
/// the caller's callback; the backend checks for Ctrl-C between chunks of agents.
pub fn run<T: Send>(
    py: Python<'_>,
    on: On,
    progress: Option<&Bound<'_, PyAny>>,
    what: &str,
    work: impl FnOnce(&dyn Backend, &dyn Fn(usize, usize)) -> navfield::Result<T> + Send,
) -> PyResult<T> {
    let cb = callback(py, progress, what)?;
    let cb_ref = cb.as_ref().map(|(c, _)| c);
    let (result, pending) = py.detach(|| {
        let pending: Mutex<Option<PyErr>> = Mutex::new(None);
        let keep = |e: PyErr| {
            let mut p = pending.lock().unwrap_or_else(|p| p.into_inner());
            p.get_or_insert(e);
        };
        let report = |done: usize, total: usize| {
            if let Some(cb) = cb_ref {
                Python::attach(|py| {
                    if let Err(e) = cb.call1(py, (done, total)) {
                        keep(e);
                    }
                });
            }
        };
        let stop = || {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    keep(e);
                }
            });
            pending.lock().unwrap_or_else(|p| p.into_inner()).is_some()
        };
        let result = catch_unwind(AssertUnwindSafe(|| {
            let backend: Box<dyn Backend> = match on {
                On::Backend((choice, precision)) => select_backend(choice, precision)?.0,
                On::Cpu => Box::new(CpuBackend::default()),
            };
            let interruptible = Interruptible::new(backend.as_ref(), chunk_for(backend.as_ref()), &stop);
            // Scoped, so that analyses that use no backend (an equilibrium search, the steps
            // of a continuation) ask for Ctrl-C between their blocks too.
            interruptible.scoped(|| work(&interruptible, &report))
        }));
        (result, pending.into_inner().unwrap_or_else(|p| p.into_inner()))
    });
    if let Some((bar, true)) = &cb {
        bar.call_method0(py, "close")?;
    }
    if let Some(e) = pending {
        return Err(e);
    }
    // Ctrl-C during the last chunk, or during work that asks no `stop` between its last
    // question and its end: raised here, before the results become Python values, rather than from
    // whichever Python code first runs while they are converted.
    py.check_signals()?;
    match result {
        Ok(r) => r.map_err(py_err),
        Err(panic) => Err(py_err(navfield::engine::Error::from_panic(&*panic))),
    }
}
