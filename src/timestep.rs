//! Critical time step of velocity Verlet from the stiffest bond mode and the stiffest contact.
//!
//! Verlet is stable while ω_max·dt < 2. For bonds, ω_max² is the largest eigenvalue of M⁻¹K of a
//! free staple (translations and rotations, mass- and inertia-weighted), found by power iteration
//! on finite differences of the bond forces: exact for the model, not a rule of thumb. For
//! contacts the Hertz stiffness grows with overlap, so it is taken at the largest overlap of a
//! head-on impact at a reference speed (default 1 m/s, above the free-fall speed of the box's
//! height and the vibration's peak speed A·2πf), for sphere–sphere and sphere–wall pairs.

use crate::bond::{Bond, BondKinematics};
use crate::contact::{PairEffective, hertz};
use crate::geometry::StapleShape;
use crate::model::Model;
use crate::rigid::StapleModel;
use nalgebra::{UnitQuaternion, Vector3};

pub use crate::model::DEFAULT_SAFETY;

/// Reference impact speed for the contact limit, m/s.
pub const DEFAULT_REFERENCE_SPEED: f64 = 1.0;

/// The critical step of staples of `shapes` on `staple_model`, s: rigid staples have no bond
/// modes, so only the contact limit binds them; flexible ones take the smaller of the two.
pub fn critical_dt(model: &Model, shapes: &[StapleShape], staple_model: StapleModel) -> f64 {
    let l = limits(model, shapes, DEFAULT_REFERENCE_SPEED);
    match staple_model {
        StapleModel::Rigid => l.contact,
        StapleModel::Flexible => l.critical(),
    }
}

/// The time step of staples of `shapes` on `staple_model`: the model's fraction for it
/// (default [`DEFAULT_SAFETY`]) × [`critical_dt`], s. Every stage, the staple-model switch and
/// the SLURM estimate take their step from here.
///
/// Flexible staples with `bond_substeps` n > 1 get the multi-rate step ([`multi_rate_dt`]):
/// the step the contacts act on, whose n sub-steps the bonds take.
pub fn dt_for(model: &Model, shapes: &[StapleShape], staple_model: StapleModel) -> f64 {
    let own = model.params.time_step_fraction_for(staple_model)
        * critical_dt(model, shapes, staple_model);
    let n = model.params.bond_substeps;
    if staple_model == StapleModel::Rigid || n <= 1 {
        return own;
    }
    let contact_cap = model.params.time_step_fraction_for(StapleModel::Rigid)
        * critical_dt(model, shapes, StapleModel::Rigid);
    multi_rate_dt(own, n, contact_cap)
}

/// The contact step of flexible staples whose bonds take `substeps` steps inside it: that many
/// times their own step `flexible_dt`, but no longer than `contact_cap` (the rigid staples'
/// step, which resolves the same sphere–sphere contacts), s. Past the cap, more sub-steps
/// shorten the bonds' step instead.
pub fn multi_rate_dt(flexible_dt: f64, substeps: u32, contact_cap: f64) -> f64 {
    (substeps as f64 * flexible_dt).min(contact_cap.max(flexible_dt))
}

/// The time-step limits of a model, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeStepLimits {
    /// Limit from the stiffest bond mode (infinite without bonds).
    pub bond: f64,
    /// Limit from the stiffest contact at the reference impact speed.
    pub contact: f64,
}

impl TimeStepLimits {
    /// The binding limit: the smaller of the two.
    pub fn critical(&self) -> f64 {
        self.bond.min(self.contact)
    }
}

/// Largest ω² (rad²/s²) of the linearised bond network of one free staple of `shape`.
pub fn staple_max_omega_squared(model: &Model, shape: &StapleShape) -> f64 {
    let g = &shape.geometry;
    let n = shape.sphere_count();
    if n < 2 {
        return 0.0;
    }
    let mass = g.wire_mass(model.params.density) / n as f64;
    let r = 0.5 * g.sphere_diameter;
    let inertia = model.sphere_inertia(mass, r);
    let rest: Vec<Vector3<f64>> = shape.sphere_positions.clone();
    let identity = UnitQuaternion::identity();
    let kin_at =
        |x: &[Vector3<f64>], q: &[UnitQuaternion<f64>], i: usize, j: usize| BondKinematics {
            x_i: x[i],
            x_j: x[j],
            q_i: q[i],
            q_j: q[j],
            v_i: Vector3::zeros(),
            v_j: Vector3::zeros(),
            w_i: Vector3::zeros(),
            w_j: Vector3::zeros(),
        };
    let q0 = vec![identity; n];
    let bonds: Vec<Bond> = (0..n - 1)
        .map(|k| {
            let k_b = model.bond_stiffness(g.sphere_diameter, shape.bond_rest_lengths[k]);
            let kin = kin_at(&rest, &q0, k, k + 1);
            Bond::at_rest(
                k as u32,
                k as u32 + 1,
                &kin,
                k_b,
                k_b.damping(0.0, 1.0, 1.0),
            )
        })
        .collect();
    // y holds mass-weighted generalised displacements: sqrt(m)·dx, sqrt(I)·dθ per sphere.
    let apply = |y: &[f64]| -> Vec<f64> {
        let h = 1e-9 * g.spacing * mass.sqrt();
        let mut out = vec![0.0; 6 * n];
        for sign in [1.0, -1.0] {
            let x: Vec<Vector3<f64>> = (0..n)
                .map(|k| {
                    rest[k]
                        + Vector3::new(y[6 * k], y[6 * k + 1], y[6 * k + 2])
                            * (sign * h / mass.sqrt())
                })
                .collect();
            let q: Vec<UnitQuaternion<f64>> = (0..n)
                .map(|k| {
                    let th = Vector3::new(y[6 * k + 3], y[6 * k + 4], y[6 * k + 5])
                        * (sign * h / inertia.sqrt());
                    UnitQuaternion::from_scaled_axis(th)
                })
                .collect();
            for b in &bonds {
                let (i, j) = (b.i as usize, b.j as usize);
                let f = b.force(&kin_at(&x, &q, i, j));
                for a in 0..3 {
                    // K·y = −∂F/∂u: accumulate −(F(+h) − F(−h))/(2h), mass-weighted.
                    let s = -sign / (2.0 * h);
                    out[6 * j + a] += s * f.force_j[a] / mass.sqrt();
                    out[6 * i + a] -= s * f.force_j[a] / mass.sqrt();
                    out[6 * i + 3 + a] += s * f.torque_i[a] / inertia.sqrt();
                    out[6 * j + 3 + a] += s * f.torque_j[a] / inertia.sqrt();
                }
            }
        }
        out
    };
    // Deterministic, non-special start vector.
    let mut y: Vec<f64> = (0..6 * n)
        .map(|k| ((k * 7919 + 13) % 101) as f64 / 101.0 - 0.5)
        .collect();
    let mut lambda = 0.0;
    for _ in 0..400 {
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        y.iter_mut().for_each(|v| *v /= norm);
        let ky = apply(&y);
        lambda = y.iter().zip(&ky).map(|(a, b)| a * b).sum::<f64>();
        y = ky;
    }
    lambda
}

/// Time-step limits for staples of the given shapes under `model`.
pub fn limits(model: &Model, shapes: &[StapleShape], reference_speed: f64) -> TimeStepLimits {
    let mut bond = f64::INFINITY;
    let mut contact = f64::INFINITY;
    for shape in shapes {
        let w2 = staple_max_omega_squared(model, shape);
        if w2 > 0.0 {
            bond = bond.min(2.0 / w2.sqrt());
        }
        let g = &shape.geometry;
        let mass = g.wire_mass(model.params.density) / shape.sphere_count() as f64;
        let r = 0.5 * g.sphere_diameter;
        let m = &model.material;
        for eff in [
            PairEffective::sphere_sphere(m, r, mass, m, r, mass),
            PairEffective::sphere_wall(m, r, mass, m),
        ] {
            let d = hertz::max_overlap(eff.youngs_modulus, eff.radius, eff.mass, reference_speed);
            let k = hertz::tangent_stiffness(eff.youngs_modulus, (eff.radius * d).sqrt());
            contact = contact.min(2.0 / (k / eff.mass).sqrt());
        }
    }
    TimeStepLimits { bond, contact }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::StapleGeometry;

    #[test]
    fn the_rigid_fraction_moves_the_rigid_step_alone_and_unset_changes_no_stored_configuration() {
        let shape = StapleGeometry::default().build().unwrap();
        let shapes = std::slice::from_ref(&shape);
        let base = Model::paper();
        let mut params = base.params;
        params.rigid_time_step_fraction = Some(1.0);
        let fast = Model::new(params, StapleGeometry::default()).unwrap();
        let (r0, r1) = (
            dt_for(&base, shapes, StapleModel::Rigid),
            dt_for(&fast, shapes, StapleModel::Rigid),
        );
        assert!(
            (r1 / r0 - 4.0).abs() < 1e-12,
            "1.0 against the default 0.25: {r1} / {r0}"
        );
        assert_eq!(
            dt_for(&base, shapes, StapleModel::Flexible),
            dt_for(&fast, shapes, StapleModel::Flexible)
        );
        let json = serde_json::to_string(&base.params).unwrap();
        assert!(!json.contains("rigid_time_step_fraction"), "{json}");
        params.rigid_time_step_fraction = Some(9.0);
        assert_eq!(
            params.validate().unwrap_err().field,
            "rigid_time_step_fraction"
        );
    }

    #[test]
    fn straight_chain_axial_limit_matches_closed_form() {
        // An N-sphere chain of axial springs has ω_max² → 4k/m; bending/shear modes are softer or
        // comparable, so ω² must be at least the axial value (slightly below 4k/m for finite N).
        let model = Model::paper();
        let g = StapleGeometry {
            theta_deg: 180.0,
            ..Default::default()
        };
        let shape = g.build().unwrap();
        let w2 = staple_max_omega_squared(&model, &shape);
        let mass = g.wire_mass(model.params.density) / shape.sphere_count() as f64;
        let k = model
            .bond_stiffness(g.sphere_diameter, shape.bond_rest_lengths[20])
            .axial;
        assert!(w2 >= 0.98 * 4.0 * k / mass, "{w2} vs {}", 4.0 * k / mass);
        assert!(w2 < 20.0 * k / mass);
    }
}
