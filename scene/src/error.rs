//! The project error type used at every boundary (file input, scene validation, output).

use std::path::PathBuf;

/// Errors that reach a user. Every variant names the file it concerns and says what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The scene file is not valid: the message names the field and, where known, its line.
    #[error("{path}: {location}{field}: {message}")]
    Scene {
        path: PathBuf,
        /// `line N: ` when the line is known, else empty.
        location: String,
        field: String,
        message: String,
    },
    /// A Gmsh mesh file could not be used.
    #[error("{path}: {message}")]
    Mesh { path: PathBuf, message: String },
    /// Anything else a solver reports (divergence, bad arrays from a coupling partner, ...).
    #[error("{0}")]
    Other(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
