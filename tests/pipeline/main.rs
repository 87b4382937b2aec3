//! Pipeline guarantees: resume after SIGKILL, branching, schema, bad input.

mod bad_input;
mod branching;
mod common;
mod interrupt;
mod resume;
mod schema;
mod unstable;
