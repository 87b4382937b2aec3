//! The protocol's stages. Each takes a world (or builds one) plus its parameters and returns the
//! advanced world and its recorded series; no stage knows about files or grids.

pub mod pluviation;
pub mod pull;
pub mod settle;
pub mod vibration;

pub use pluviation::{ExplicitStaple, Pluviation, PluviationError, PluviationRecord};
pub use pull::{Pull, PullRecord};
pub use settle::Settling;
pub use vibration::{Vibration, VibrationRecord};
