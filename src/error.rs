//! The errors users see. Each says what is wrong, where (file, line, item, field) and, where
//! there is one, what to do about it. `exit_code` maps them onto the command line's contract:
//! 2 for bad input or usage, 1 for failures at run time.

use std::path::Path;

/// Every error sinew returns; `exit_code` gives 2 for `Input` and `Read`, 1 for the rest.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: a file, an item or a field that cannot be used as given.
    #[error("{location}: {message}")]
    Input {
        /// Where: `file:line:column`, or `file: item.path` (e.g. `rig.json: muscles[2]`).
        location: String,
        /// What is wrong there and, where there is one, what to do about it.
        message: String,
    },

    /// An input file (a rig, a glTF, an OBJ) is missing or cannot be read: bad input.
    #[error("{path}: cannot read it ({source}); check the path and its permissions")]
    Read {
        /// The file's path as sinew tried to open it (a referenced file: joined to its rig's
        /// directory).
        path: String,
        /// The operating system's error from opening or reading it.
        source: std::io::Error,
    },

    /// A file could not be written (or, past the inputs, read) while running.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory the operation was on.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },

    /// No usable GPU adapter, or the adapter cannot do what is asked.
    #[error("GPU: {0}")]
    Gpu(String),

    /// A buffer would exceed a device limit.
    #[error("GPU limit: {what} needs {needed} bytes but this adapter's {limit} is {available}; {advice}")]
    Limit {
        /// What was being created, e.g. `4000000 skin vertices` or a render target.
        what: String,
        /// How much it needs, in the limit's unit (bytes for buffer sizes).
        needed: u64,
        /// The `wgpu::Limits` field it exceeds, e.g. `max_buffer_size`, as the message names it.
        limit: &'static str,
        /// That limit's value on this adapter.
        available: u64,
        /// What the user can do instead, e.g. "render a coarser mesh".
        advice: String,
    },

    /// Anything else that went wrong while running.
    #[error("{0}")]
    Runtime(String),
}

/// The crate's result type: `Error` unless another error type is named.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A bad-input error (exit status 2) at `location` (file, line, item or field).
    pub fn input(location: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Input {
            location: location.into(),
            message: message.into(),
        }
    }

    /// A failure at run time (exit status 1) writing, or past the inputs reading, `path`.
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
