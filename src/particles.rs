//! The spheres (structure of arrays) and the staples they make: the data every force kernel
//! reads, apart from the world that also holds bonds, boundaries and contact history.

use crate::bond::BondKinematics;
use crate::geometry::StapleShape;
use nalgebra::{UnitQuaternion, Vector3};

/// Per-sphere state and constants, one vector per quantity.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Centre positions, m.
    pub position: Vec<Vector3<f64>>,
    /// Velocities, m/s.
    pub velocity: Vec<Vector3<f64>>,
    /// Orientations (body → world), needed for the bond frames.
    pub orientation: Vec<UnitQuaternion<f64>>,
    /// Angular velocities (world frame), rad/s.
    pub angular_velocity: Vec<Vector3<f64>>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses, kg.
    pub mass: Vec<f64>,
    /// Moments of inertia (isotropic spheres), kg·m².
    pub inertia: Vec<f64>,
    /// Index of the staple each sphere belongs to.
    pub staple: Vec<u32>,
    /// Frozen spheres keep their position and orientation (clamps in tests).
    pub frozen: Vec<bool>,
    /// Constant external force per sphere (loads in tests), N.
    pub external_force: Vec<Vector3<f64>>,
    /// Constant external torque per sphere, N·m.
    pub external_torque: Vec<Vector3<f64>>,
}

impl Particles {
    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Translational plus spin kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * self.mass[i] * self.velocity[i].norm_squared()
                    + 0.5 * self.inertia[i] * self.angular_velocity[i].norm_squared()
            })
            .sum()
    }

    /// Kinematics of a bond's two spheres.
    // Always inlined so the bond kernel reads these from registers: called out of line, they
    // went to the stack as 8-byte stores and came back as 16-byte loads, which the processor
    // cannot forward from the stores (that reload held 12 % of the bond deformation's profile).
    #[inline(always)]
    pub fn bond_kinematics(&self, i: usize, j: usize) -> BondKinematics {
        BondKinematics {
            x_i: self.position[i],
            x_j: self.position[j],
            q_i: self.orientation[i],
            q_j: self.orientation[j],
            v_i: self.velocity[i],
            v_j: self.velocity[j],
            w_i: self.angular_velocity[i],
            w_j: self.angular_velocity[j],
        }
    }
}

/// Staple bookkeeping: which spheres make each staple and which shape it was built from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Staples {
    /// `first_sphere[k]..first_sphere[k+1]` are staple k's spheres (length = staples + 1).
    pub first_sphere: Vec<u32>,
    /// Index into `shapes` per staple (`u32::MAX` for a lone sphere).
    pub shape: Vec<u32>,
    /// Distinct shapes in use.
    pub shapes: Vec<StapleShape>,
}

impl Staples {
    /// Number of staples (lone spheres count as one-sphere staples).
    pub fn len(&self) -> usize {
        self.first_sphere.len().saturating_sub(1)
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sphere index range of staple `k`.
    pub fn spheres(&self, k: usize) -> std::ops::Range<usize> {
        self.first_sphere[k] as usize..self.first_sphere[k + 1] as usize
    }
}
