//! [`Error`]: every way a call from Python can fail, and its Python exception.
//!
//! Bad arguments, worlds, test sets and task rules become `ValueError` with the
//! Rust message; a file that cannot be read becomes `OSError` (or its
//! subclasses `FileNotFoundError` and `PermissionError`) naming the file; an
//! exception raised by a Python policy passes through unchanged.

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError, PyValueError};
use pyo3::PyErr;

/// An error of the Python bindings.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An argument that cannot be used, with what is wrong with it.
    #[error("{0}")]
    Arg(String),
    /// A world specification that cannot be met.
    #[error(transparent)]
    Spec(#[from] worldgen::SpecError),
    /// A world that is not a valid world (a bad PNG, say).
    #[error(transparent)]
    World(#[from] worldgen::WorldError),
    /// Task rules that cannot be used on a world.
    #[error(transparent)]
    Task(#[from] worldgen::task::TaskError),
    /// An agent-side setting (history, visit trace, seen map) that cannot be used.
    #[error(transparent)]
    Agent(#[from] agent::Error),
    /// A test set that cannot be built.
    #[error(transparent)]
    TestSet(#[from] worldgen::testset::TestSetError),
    /// A file that cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file, as given.
        path: String,
        /// Why it cannot be read.
        source: std::io::Error,
    },
    /// An exception raised by Python code called from Rust (a policy).
    #[error("{0}")]
    Python(PyErr),
}

impl Error {
    /// An [`Error::Arg`] from anything printable.
    pub fn arg(msg: impl Into<String>) -> Error {
        Error::Arg(msg.into())
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Error {
        Error::Python(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Python(e) => e,
            Error::Io { ref source, .. } => {
                let msg = e.to_string();
                match source.kind() {
                    std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
                    std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
                    _ => PyOSError::new_err(msg),
                }
            }
            other => PyValueError::new_err(other.to_string()),
        }
    }
}

/// The result of a fallible call.
pub type Result<T> = std::result::Result<T, Error>;

/// Reads a file, naming it in the error.
pub fn read_file(path: &str) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_string(),
        source,
    })
}
