//! Staple geometry: the backbone polyline and the spheres placed on it.

pub mod staple;
pub mod touching;

pub use staple::{StapleGeometry, StapleShape};
