//! Elastic bonds between consecutive spheres of a staple (bonded-particle model).

pub mod lanes;
pub mod rotational;

pub use lanes::{SphereStates, bond_forces, bond_forces_here};
pub use rotational::{Bond, BondForce, BondKinematics, BondStiffness, reduced};
