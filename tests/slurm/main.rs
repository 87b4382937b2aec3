//! SLURM export: golden files of the generated scripts (any machine), and the same pipeline run
//! through a real one-node SLURM against a local run (only where `make test` started a cluster).

#[path = "../pipeline/common.rs"]
#[allow(dead_code)]
mod common;

mod cluster;
mod golden;
