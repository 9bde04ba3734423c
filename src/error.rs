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
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
