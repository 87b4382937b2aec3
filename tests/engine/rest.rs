//! Verification 6: a free staple in its built shape feels no bond force.

use crate::common::*;
use nalgebra::{UnitQuaternion, Vector3};
use tangle::{Placement, Stepper, World};

#[test]
fn staple_at_rest_in_built_shape_feels_no_bond_force() {
    for theta in [20.0, 90.0, 135.0] {
        let m = model(|p| p.gravity = 0.0);
        let mut w = World::new(m, 1e-7, 0.1e-3);
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.7, -1.1, 2.3));
        w.add_staple(
            &staple(theta),
            &Placement::at_rest(Vector3::new(0.01, 0.02, -0.03), q),
        );
        let mut s = Stepper::new(&w);
        s.compute_forces(&mut w);
        let f_max = w.force.iter().map(|f| f.norm()).fold(0.0, f64::max);
        let t_max = w.torque.iter().map(|t| t.norm()).fold(0.0, f64::max);
        // Scale: one bond's axial force at a strain of 1e-12 is k_r·s·1e-12 ≈ 3e-11 N.
        assert!(f_max < 3e-11, "theta {theta}: max force {f_max:e} N");
        assert!(t_max < 3e-15, "theta {theta}: max torque {t_max:e} N·m");
        // And it stays put.
        s.run(&mut w, 1000);
        assert!(max_speed(&w) < 1e-9);
    }
}
