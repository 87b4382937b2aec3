//! The protocol's stages. Each takes a world (pluviation builds one) plus its parameters and
//! returns the advanced world and its record ([`record::Record`], declared once per stage); all
//! run through [`run::drive`] behind the one [`Stage`] trait. No stage knows about files or grids.

pub mod chain;
pub mod parted;
pub mod pluviation;
pub mod pull;
pub mod record;
pub mod run;
pub mod settle;
pub mod unconfined;
pub mod vibration;

pub use pluviation::{ExplicitStaple, Pluviation, PluviationError, PluviationRecord};
pub use pull::{Pull, PullRecord};
pub use record::{Record, Series};
pub use run::{Stage, StageContext, StageError, drive};
pub use settle::Settling;
pub use unconfined::{Unconfined, UnconfinedRecord};
pub use vibration::{Vibration, VibrationRecord};
