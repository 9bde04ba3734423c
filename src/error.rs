//! The library's error type.

/// Errors returned by curvest's library functions.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A mesh or cloud is structurally invalid (index out of range, counts that disagree).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// An option or parameter is out of its valid range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user sees it.
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// An estimator was asked for something it does not support (for example a point cloud for
    /// a mesh-only method).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A mesh or point cloud file could not be read (the message names the file, the line or
    /// element, and the problem).
    /// Boxed: a read error carries the path and location and would make every `Result` of the
    /// library large.
    #[error(transparent)]
    Read(#[from] Box<crate::io::ReadError>),
    /// An output file could not be written.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

impl From<crate::io::ReadError> for Error {
    fn from(e: crate::io::ReadError) -> Self {
        Error::Read(Box::new(e))
    }
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
