//! Sphere–sphere and sphere–boundary contact: Hertz normal force, viscoelastic damping and a
//! history-dependent tangential spring capped by Coulomb friction.
//!
//! One law serves both sphere pairs and boundaries (planes, rods): a boundary is a body of
//! infinite mass and radius, so only the effective values differ ([`material::PairEffective`]).

pub mod damping;
pub mod hertz;
pub mod material;
pub mod tangential;

use nalgebra::Vector3;

pub use material::{ContactMaterial, PairEffective};

/// Everything the law needs about one contact at one instant.
#[derive(Debug, Clone, Copy)]
pub struct ContactKinematics {
    /// Overlap δ = r₁ + r₂ − distance, m (positive in contact).
    pub overlap: f64,
    /// Unit normal pointing from body 2 towards body 1.
    pub normal: Vector3<f64>,
    /// Velocity of body 1's surface relative to body 2's at the contact point, m/s.
    pub relative_velocity: Vector3<f64>,
}

/// Result of one evaluation of the contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Total force on body 1 (body 2 receives its opposite), N.
    pub force: Vector3<f64>,
    /// Tangential part of `force`, N (it is what exerts torques).
    pub tangential: Vector3<f64>,
    /// Normal force magnitude along the normal, elastic plus damping, N.
    pub normal_magnitude: f64,
    /// True when the tangential force sits on the Coulomb cone.
    pub sliding: bool,
}

/// The full contact law with its precomputed coefficients.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
    /// Coulomb friction coefficient μ (static = dynamic).
    pub friction: f64,
    /// Dimensionless normal damping α: η_n = α·sqrt(m*·k_n), with k_n = (4/3)·E*·a.
    pub damping_alpha: f64,
    /// Tangential damping as a multiple of the normal one: η_t = x·η_n.
    pub tangential_damping_ratio: f64,
    /// Constant tangential stiffness, N/m (LAMMPS `linear_history`); `None`: Mindlin 8·G*·a.
    pub tangential_stiffness: Option<f64>,
}

impl ContactLaw {
    /// Builds the law for a material; the damping coefficient is solved from its restitution.
    pub fn new(material: &ContactMaterial) -> Self {
        Self {
            friction: material.friction,
            damping_alpha: damping::alpha_for_restitution(material.restitution),
            tangential_damping_ratio: material.tangential_damping_ratio,
            tangential_stiffness: material.tangential_stiffness,
        }
    }

    /// Evaluates the force on body 1 and advances the tangential history `shear` by `dt`.
    ///
    /// The history is first rotated into the current tangent plane (keeping its length, so a
    /// contact that rolls around a sphere keeps its stored spring), then incremented by the
    /// tangential relative velocity times `dt`. A sliding contact has its spring shortened to
    /// the length the Coulomb cap allows.
    pub fn evaluate(
        &self,
        eff: &PairEffective,
        kin: &ContactKinematics,
        shear: &mut Vector3<f64>,
        dt: f64,
    ) -> ContactForce {
        let n = kin.normal;
        let delta = kin.overlap;
        let contact_radius = (eff.radius * delta).sqrt();
        let k_n = hertz::secant_stiffness(eff.youngs_modulus, contact_radius);
        let elastic = k_n * delta;
        let v_n = kin.relative_velocity.dot(&n);
        let eta_n = damping::normal_coefficient(self.damping_alpha, eff.mass, k_n);
        let normal_magnitude = elastic - eta_n * v_n;
        let mut force = normal_magnitude * n;

        let v_t = kin.relative_velocity - v_n * n;
        tangential::rotate_into_plane(shear, &n);
        *shear += v_t * dt;
        let k_t = self.tangential_k(eff, contact_radius);
        let eta_t = self.tangential_damping_ratio * eta_n;
        let (tangential, sliding) = tangential::capped_force(
            shear,
            v_t,
            k_t,
            eta_t,
            self.friction * normal_magnitude.abs(),
        );
        force += tangential;
        ContactForce {
            force,
            tangential,
            normal_magnitude,
            sliding,
        }
    }

    /// Tangential spring stiffness at contact radius `a`, N/m.
    #[inline]
    pub fn tangential_k(&self, eff: &PairEffective, a: f64) -> f64 {
        match self.tangential_stiffness {
            Some(k) => k,
            None => tangential::mindlin_stiffness(eff.shear_modulus, a),
        }
    }

    /// Elastic energy stored in the contact (normal Hertz plus tangential spring), J.
    pub fn elastic_energy(&self, eff: &PairEffective, overlap: f64, shear: &Vector3<f64>) -> f64 {
        let a = (eff.radius * overlap).sqrt();
        hertz::energy(eff.youngs_modulus, eff.radius, overlap)
            + 0.5 * self.tangential_k(eff, a) * shear.norm_squared()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law_and_pair(restitution: f64) -> (ContactLaw, PairEffective) {
        let m = ContactMaterial {
            restitution,
            ..ContactMaterial::paper_default(1.9e8)
        };
        let eff = PairEffective::sphere_sphere(&m, 2.25e-4, 5e-7, &m, 2.25e-4, 5e-7);
        (ContactLaw::new(&m), eff)
    }

    #[test]
    fn static_overlap_gives_hertz_force() {
        let (law, eff) = law_and_pair(0.5);
        let delta = 1e-6;
        let kin = ContactKinematics {
            overlap: delta,
            normal: Vector3::z(),
            relative_velocity: Vector3::zeros(),
        };
        let f = law.evaluate(&eff, &kin, &mut Vector3::zeros(), 1e-7);
        let hertz = 4.0 / 3.0 * eff.youngs_modulus * eff.radius.sqrt() * delta.powf(1.5);
        assert!((f.force.z / hertz - 1.0).abs() < 1e-12);
        assert!(f.force.x == 0.0 && f.force.y == 0.0);
    }

    #[test]
    fn approaching_contact_is_pushed_harder_than_separating() {
        let (law, eff) = law_and_pair(0.5);
        let mk = |vz: f64| ContactKinematics {
            overlap: 1e-6,
            normal: Vector3::z(),
            relative_velocity: Vector3::new(0.0, 0.0, vz),
        };
        let push_in = law
            .evaluate(&eff, &mk(-0.1), &mut Vector3::zeros(), 1e-7)
            .force
            .z;
        let push_out = law
            .evaluate(&eff, &mk(0.1), &mut Vector3::zeros(), 1e-7)
            .force
            .z;
        assert!(push_in > push_out);
    }

    #[test]
    fn tangential_force_never_exceeds_coulomb_cap() {
        let (law, eff) = law_and_pair(0.5);
        let mut shear = Vector3::zeros();
        let kin = ContactKinematics {
            overlap: 1e-6,
            normal: Vector3::z(),
            relative_velocity: Vector3::new(0.3, 0.0, 0.0),
        };
        for _ in 0..2000 {
            let f = law.evaluate(&eff, &kin, &mut shear, 1e-7);
            assert!(f.tangential.norm() <= law.friction * f.normal_magnitude.abs() * (1.0 + 1e-12));
            assert!(f.tangential.x < 0.0, "friction opposes the sliding");
        }
    }
}
