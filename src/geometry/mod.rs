//! Staple geometry: the backbone polyline and the spheres placed on it.

pub mod staple;

pub use staple::{StapleGeometry, StapleShape};
