//! SI constants and the paper's material scaling.
//!
//! The paper (section III) scales the elastic modulus, the staple mass and gravity together so that
//! the dimensionless stiffness \\(E l^2 / (m g)\\) equals \\(10^8\\) (steel would give ~\\(10^{11}\\)).
//! Here density and gravity keep their real values and the Young's modulus is derived from the ratio.

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Density of steel, kg/m³ (wire of office staples).
pub const STEEL_DENSITY: f64 = 7850.0;

/// The paper's dimensionless stiffness E·l²/(m·g).
pub const PAPER_STIFFNESS_RATIO: f64 = 1.0e8;

/// Poisson ratio of steel (paper: 0.3).
pub const STEEL_POISSON_RATIO: f64 = 0.3;

/// Sliding friction coefficient between staples, walls and rods (paper: μ = 0.3).
pub const PAPER_FRICTION: f64 = 0.3;

/// Young's modulus in Pa such that E·l²/(m·g) equals `ratio`.
///
/// `staple_mass_kg` is the mass of one staple, `crown_length_m` the crown length l and
/// `gravity_m_s2` the magnitude of g.
pub fn scaled_youngs_modulus(
    ratio: f64,
    staple_mass_kg: f64,
    gravity_m_s2: f64,
    crown_length_m: f64,
) -> f64 {
    ratio * staple_mass_kg * gravity_m_s2 / (crown_length_m * crown_length_m)
}

/// Shear modulus G = E / (2 (1 + ν)) of an isotropic material, Pa.
pub fn shear_modulus(youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    youngs_modulus / (2.0 * (1.0 + poisson_ratio))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_ratio_round_trips() {
        let m = 3.0e-5;
        let l = 12.27e-3;
        let e = scaled_youngs_modulus(1e8, m, STANDARD_GRAVITY, l);
        let back = e * l * l / (m * STANDARD_GRAVITY);
        assert!((back / 1e8 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn shear_modulus_of_steel_like_material() {
        assert!((shear_modulus(2.6, 0.3) - 1.0).abs() < 1e-12);
    }
}
