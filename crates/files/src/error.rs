//! The files layer's error type: the engine's kinds (which the analyses share), and what only
//! files fail with. Every variant but an internal, GPU or interrupt error of the engine is
//! the user's input at fault, and the binary exits with status 2 for those.

use navfield_math::{InputError, WorldError};

/// What reading, computing and writing can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A failure of a computation: bad input, no GPU, a GPU failure, an interrupt.
    #[error(transparent)]
    Run(#[from] navfield_engine::Error),
    /// A world file that cannot be read, parsed or validated.
    #[error("{file}: {error}")]
    World {
        /// The file as the user named it.
        file: String,
        /// What is wrong with it.
        error: WorldError,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

impl Error {
    /// A bad value from the user, with its message.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Run(navfield_engine::Error::Input(message.into()))
    }

    /// Something that should not happen whatever the input.
    pub fn internal(message: impl Into<String>) -> Self {
        Error::Run(navfield_engine::Error::Internal(message.into()))
    }

    /// Reading or writing `path` failed with `err`.
    pub fn io(path: impl AsRef<std::path::Path>, err: impl std::fmt::Display) -> Self {
        Error::Io { path: path.as_ref().display().to_string(), message: err.to_string() }
    }

    /// True when the user's input is at fault (exit status 2), false for internal failures.
    pub fn is_input(&self) -> bool {
        match self {
            Error::Run(e) => e.is_input(),
            Error::World { .. } | Error::Io { .. } => true,
        }
    }
}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::input(e.0)
    }
}

/// The files layer's results.
pub type Result<T, E = Error> = std::result::Result<T, E>;
