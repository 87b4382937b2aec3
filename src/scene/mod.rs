//! Scene building blocks: the container and random non-overlapping staple placement.

pub mod container;
pub mod file;
pub mod hooked_pair;
pub mod placement;
pub mod run;

pub use container::Container;
pub use placement::{PlacementError, random_placements};
