//! Engine verification against closed-form solutions and the LAMMPS reference.

mod adaptive;
mod beam;
mod common;
mod conservation;
mod determinism;
mod friction;
mod impact;
mod lammps;
mod multi_rate;
mod rest;
mod rigid;
mod segments;
mod skipping;
mod watch;
