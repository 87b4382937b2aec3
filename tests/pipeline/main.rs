//! Pipeline guarantees: resume after SIGKILL, branching, schema, bad input.

mod bad_input;
mod branching;
mod common;
mod compare;
mod damaged;
mod grid_axis;
mod interrupt;
mod lock;
mod midway;
mod queue;
mod resume;
mod rigid;
mod schema;
mod unconfined;
mod unstable;
