//! The errors users see. Each says what is wrong, where (file, line, item, field) and, where
//! there is one, what to do about it. `exit_code` maps them onto the command line's contract:
//! 2 for bad input or usage, 1 for failures at run time.

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a file, an item or a field that cannot be used as given.
    #[error("{location}: {message}")]
    Input { location: String, message: String },

    /// An input file (a rig, a glTF, an OBJ) is missing or cannot be read: bad input.
    #[error("{path}: cannot read it ({source}); check the path and its permissions")]
    Read {
        path: String,
        source: std::io::Error,
    },

    /// A file could not be written (or, past the inputs, read) while running.
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },

    /// No usable GPU adapter, or the adapter cannot do what is asked.
    #[error("GPU: {0}")]
    Gpu(String),

    /// A buffer would exceed a device limit.
    #[error("GPU limit: {what} needs {needed} bytes but this adapter's {limit} is {available}; {advice}")]
    Limit {
        what: String,
        needed: u64,
        limit: &'static str,
        available: u64,
        advice: String,
    },

    /// Anything else that went wrong while running.
    #[error("{0}")]
    Runtime(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn input(location: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Input {
            location: location.into(),
            message: message.into(),
        }
    }

    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// An input file that cannot be read (missing, unreadable): exits 2, naming the path.
    pub fn read(path: &Path, source: std::io::Error) -> Error {
        Error::Read {
            path: path.display().to_string(),
            source,
        }
    }

    /// The process exit status for this error (SPEC §7).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input { .. } | Error::Read { .. } => 2,
            _ => 1,
        }
    }
}
