//! Elastic bonds between consecutive spheres of a staple (bonded-particle model).

pub mod rotational;

pub use rotational::{Bond, BondForce, BondKinematics, BondStiffness};
