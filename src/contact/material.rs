//! Contact material and the mixing rules that turn two bodies into one effective pair.

use serde::{Deserialize, Serialize};

/// Elastic and frictional properties of a contacting surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactMaterial {
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson ratio ν.
    pub poisson_ratio: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Normal coefficient of restitution e in (0, 1]; sets the viscoelastic damping exactly.
    pub restitution: f64,
    /// Tangential damping as a multiple of the normal damping coefficient.
    pub tangential_damping_ratio: f64,
    /// Constant tangential spring stiffness k_t, N/m; `None` uses Mindlin's 8·G*·a.
    pub tangential_stiffness: Option<f64>,
}

impl ContactMaterial {
    /// The paper's contact: μ = 0.3, ν = 0.3, the given (scaled) E; e = 0.5 is tangle's choice
    /// (the paper does not state its damping) and x_t = 1.
    pub fn paper_default(youngs_modulus: f64) -> Self {
        Self {
            youngs_modulus,
            poisson_ratio: crate::units::STEEL_POISSON_RATIO,
            friction: crate::units::PAPER_FRICTION,
            restitution: 0.5,
            tangential_damping_ratio: 1.0,
            tangential_stiffness: None,
        }
    }
}

/// Effective (mixed) values of one contacting pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairEffective {
    /// E* = 1 / ((1−ν₁²)/E₁ + (1−ν₂²)/E₂), Pa.
    pub youngs_modulus: f64,
    /// G* = 1 / (2(2−ν₁)(1+ν₁)/E₁ + 2(2−ν₂)(1+ν₂)/E₂), Pa (Mindlin).
    pub shear_modulus: f64,
    /// R* = r₁r₂/(r₁+r₂), m.
    pub radius: f64,
    /// m* = m₁m₂/(m₁+m₂), kg.
    pub mass: f64,
}

fn compliance(m: &ContactMaterial) -> (f64, f64) {
    let nu = m.poisson_ratio;
    (
        (1.0 - nu * nu) / m.youngs_modulus,
        2.0 * (2.0 - nu) * (1.0 + nu) / m.youngs_modulus,
    )
}

impl PairEffective {
    /// Two spheres of radii r (m) and masses m (kg).
    pub fn sphere_sphere(
        m1: &ContactMaterial,
        r1: f64,
        mass1: f64,
        m2: &ContactMaterial,
        r2: f64,
        mass2: f64,
    ) -> Self {
        let (c1, s1) = compliance(m1);
        let (c2, s2) = compliance(m2);
        Self {
            youngs_modulus: 1.0 / (c1 + c2),
            shear_modulus: 1.0 / (s1 + s2),
            radius: r1 * r2 / (r1 + r2),
            mass: mass1 * mass2 / (mass1 + mass2),
        }
    }

    /// A sphere against a boundary of infinite mass and radius made of `wall`'s material.
    pub fn sphere_wall(
        sphere: &ContactMaterial,
        r: f64,
        mass: f64,
        wall: &ContactMaterial,
    ) -> Self {
        let (c1, s1) = compliance(sphere);
        let (c2, s2) = compliance(wall);
        Self {
            youngs_modulus: 1.0 / (c1 + c2),
            shear_modulus: 1.0 / (s1 + s2),
            radius: r,
            mass,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_spheres_mix_to_halves() {
        let m = ContactMaterial::paper_default(2.0e8);
        let p = PairEffective::sphere_sphere(&m, 1e-3, 2e-6, &m, 1e-3, 2e-6);
        assert!((p.radius - 0.5e-3).abs() < 1e-18);
        assert!((p.mass - 1e-6).abs() < 1e-18);
        assert!((p.youngs_modulus - 2.0e8 / (2.0 * (1.0 - 0.09))).abs() < 1e-6);
        let g = 2.0e8 / 2.6;
        assert!((p.shear_modulus - g / (2.0 * 1.7)).abs() < 1e-6);
    }
}
