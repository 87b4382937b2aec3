//! HDF5 checkpoints: the full [`World`](crate::World) plus stage series, written atomically.
//!
//! Layout and units: `data-schema/README.md` (human) and `data-schema/schema.json` (machine,
//! checked by the tests). A file is written under a temporary name, closed, synced and renamed,
//! and its root attribute `complete` is set last, so a kill at any instant leaves either the
//! previous good file or none; a file that does not open, lacks `complete` or has another
//! `schema_version` is rejected with [`CheckpointError`] and never used.

pub mod read;
pub mod state;

pub use read::{read_meta, read_state};
pub use state::{
    Series, StateFile, StateMeta, previous_checkpoint, write_checkpoint, write_diagnostic,
    write_state,
};

/// Version of the layout; bumped on any incompatible change.
pub const SCHEMA_VERSION: u32 = 1;

/// A checkpoint that could not be written or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// HDF5 refused an operation (a truncated or corrupt file lands here on reading).
    #[error("{path}: HDF5: {message}")]
    Hdf5 {
        /// The file.
        path: String,
        /// HDF5's message.
        message: String,
    },
    /// The file is readable but not a complete tangle state of this schema.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Filesystem error around the atomic rename.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}
