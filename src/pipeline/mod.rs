//! The checkpointed batch pipeline: a grid (θ × N × seed) expanded into pluviate → vibrate → pull
//! jobs whose every state is an HDF5 file; runs resume from the latest valid file.
//!
//! A stage is done when its output file exists, is complete, has this schema version and carries
//! the hash of the configuration that determines it (signac-style identity). Data walks one way:
//! pipeline file → [`spec::PipelineSpec`] → [`job::Chain`]s → [`runner`] → files.

mod cycled;
pub mod execute;
pub mod files;
pub mod job;
pub mod lock;
pub mod measured;
pub mod only;
pub mod progress;
pub mod runner;
pub mod slurm;
pub mod spec;
pub mod unconfined;
pub mod unconfined_spec;

pub use only::run_only_measured;
pub use runner::{EXIT_NOT_READY, RunError, job_ids, run, run_measured, run_only, status};
pub use spec::{PipelineError, PipelineSpec};
