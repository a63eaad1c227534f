//! The math layer's one error beside [`WorldError`](crate::world::WorldError): a value the
//! caller gave that the math cannot use, with the message to show them. Higher layers convert
//! it into their own error types.

/// A bad value from the caller (a flag, a keyword, a run table's entry), with its message.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// The math layer's results.
pub type Result<T, E = InputError> = std::result::Result<T, E>;
