//! The engine layer's error type, which the analyses share: every variant but `Gpu`,
//! `Interrupted` and `Internal` is the caller's input at fault.

use navfield_math::InputError;

/// What running a batch (or an analysis over batches) can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad value from the caller: a flag, a keyword, a batch that cannot run.
    #[error("{0}")]
    Input(String),
    /// `--backend gpu` where no GPU adapter can be had.
    #[error("{0}")]
    NoGpu(String),
    /// The GPU failed while working.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The caller asked a running computation to stop (`interrupt`).
    #[error("interrupted")]
    Interrupted,
    /// Something that should not happen whatever the input.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// A panic's payload as the internal error it is: its message where it carries one. The
    /// front ends that keep running after a panic (the explorer's server, the Python package)
    /// answer with it.
    pub fn from_panic(payload: &(dyn std::any::Any + Send)) -> Error {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Error::Internal(message)
    }

    /// True when the caller's input is at fault (exit status 2), false for internal failures.
    pub fn is_input(&self) -> bool {
        !matches!(self, Error::Internal(_) | Error::Gpu(_) | Error::Interrupted)
    }
}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e.0)
    }
}

/// The engine layer's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;
