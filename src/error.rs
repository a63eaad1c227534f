//! The library's error type. Every variant but `Internal` is the user's input at fault, and
//! the binary exits with status 2 for those.

use thiserror::Error;

use crate::world::WorldError;

#[derive(Debug, Error)]
pub enum Error {
    /// A world file that cannot be read, parsed or validated.
    #[error("{file}: {error}")]
    World { file: String, error: WorldError },
    /// A bad command-line value or input file other than a world.
    #[error("{0}")]
    Input(String),
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// `--backend gpu` where no GPU adapter can be had.
    #[error("{0}")]
    NoGpu(String),
    /// The GPU failed while working.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The caller asked a running computation to stop (`engine::interrupt`).
    #[error("interrupted")]
    Interrupted,
    /// Something that should not happen whatever the input.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    pub fn io(path: impl AsRef<std::path::Path>, err: impl std::fmt::Display) -> Self {
        Error::Io { path: path.as_ref().display().to_string(), message: err.to_string() }
    }

    /// True when the user's input is at fault (exit status 2), false for internal failures.
    pub fn is_input(&self) -> bool {
        !matches!(self, Error::Internal(_) | Error::Gpu(_) | Error::Interrupted)
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
