//! Free rotation of a rigid body with an asymmetric inertia tensor, by symmetric splitting.
//!
//! The free rotor's Hamiltonian H = Σₐ πₐ²/(2Iₐ) (π the body-frame angular momentum) splits into
//! three parts, each of which is a rotation about one principal axis at a constant rate and is
//! solved exactly. Composing them symmetrically, a(h/2) b(h/2) c(h) b(h/2) a(h/2), gives a
//! second-order, symplectic, time-reversible step (Dullweber, Reich and Leimkuhler's splitting):
//! the world-frame angular momentum is conserved to round-off and the energy error stays bounded
//! instead of drifting. Euler's equations are never integrated directly.

use nalgebra::{UnitQuaternion, Vector3};

/// The order of the sub-rotations: the axis of the largest moment in the middle, where the
/// splitting's error constant is smallest for a staple (its two small moments are close).
const SEQUENCE: [(usize, f64); 5] = [(0, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)];

/// Orientation (principal → world) after a torque-free time `dt` (s), for world-frame angular
/// momentum `angular_momentum` (kg·m²/s, unchanged by the flow) and principal moments `inertia`.
pub fn free_rotation(
    orientation: UnitQuaternion<f64>,
    angular_momentum: &Vector3<f64>,
    inertia: &Vector3<f64>,
    dt: f64,
) -> UnitQuaternion<f64> {
    if *angular_momentum == Vector3::zeros() {
        return orientation;
    }
    let mut q = orientation;
    let mut body = q.inverse_transform_vector(angular_momentum);
    for (axis, share) in SEQUENCE {
        let angle = body[axis] / inertia[axis] * share * dt;
        let turn = UnitQuaternion::from_axis_angle(&Vector3::ith_axis(axis), angle);
        q *= turn;
        body = turn.inverse_transform_vector(&body);
    }
    UnitQuaternion::new_normalize(q.into_inner())
}

/// World-frame angular velocity ω = R·I⁻¹·Rᵀ·L, rad/s.
pub fn angular_velocity(
    orientation: &UnitQuaternion<f64>,
    angular_momentum: &Vector3<f64>,
    inertia: &Vector3<f64>,
) -> Vector3<f64> {
    inverse_inertia_times(orientation, inertia, angular_momentum)
}

/// R·I⁻¹·Rᵀ·v: the world-frame inverse inertia tensor of a body applied to `v` (to an angular
/// momentum it gives ω, to a torque the angular acceleration it causes).
pub fn inverse_inertia_times(
    orientation: &UnitQuaternion<f64>,
    inertia: &Vector3<f64>,
    v: &Vector3<f64>,
) -> Vector3<f64> {
    let body = orientation.inverse_transform_vector(v);
    orientation.transform_vector(&body.component_div(inertia))
}

/// Rotational kinetic energy ½·Lᵀ·ω, J.
pub fn rotational_energy(
    orientation: &UnitQuaternion<f64>,
    angular_momentum: &Vector3<f64>,
    inertia: &Vector3<f64>,
) -> f64 {
    0.5 * angular_momentum.dot(&angular_velocity(orientation, angular_momentum, inertia))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Euler's equations in the body frame, dπ/dt = π × I⁻¹π, with dq/dt = ½ q ⊗ (0, I⁻¹π),
    /// by classical RK4 at a tiny step: an independent reference for the splitting.
    fn reference(
        q0: UnitQuaternion<f64>,
        l: Vector3<f64>,
        inertia: Vector3<f64>,
        t: f64,
    ) -> UnitQuaternion<f64> {
        use nalgebra::Quaternion;
        let steps = 200_000;
        let h = t / steps as f64;
        let rhs = |q: &Quaternion<f64>, pi: &Vector3<f64>| {
            let w = pi.component_div(&inertia);
            let dq = q * Quaternion::from_parts(0.0, w) * 0.5;
            (dq, pi.cross(&w))
        };
        let mut q = *q0.quaternion();
        let mut pi = q0.inverse_transform_vector(&l);
        for _ in 0..steps {
            let (k1q, k1p) = rhs(&q, &pi);
            let (k2q, k2p) = rhs(&(q + k1q * (0.5 * h)), &(pi + k1p * (0.5 * h)));
            let (k3q, k3p) = rhs(&(q + k2q * (0.5 * h)), &(pi + k2p * (0.5 * h)));
            let (k4q, k4p) = rhs(&(q + k3q * h), &(pi + k3p * h));
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            pi += (k1p + k2p * 2.0 + k3p * 2.0 + k4p) * (h / 6.0);
        }
        UnitQuaternion::new_normalize(q)
    }

    fn run(
        q0: UnitQuaternion<f64>,
        l: &Vector3<f64>,
        inertia: &Vector3<f64>,
        t: f64,
        n: usize,
    ) -> (UnitQuaternion<f64>, f64) {
        let e0 = rotational_energy(&q0, l, inertia);
        let mut q = q0;
        let mut worst = 0.0f64;
        for _ in 0..n {
            q = free_rotation(q, l, inertia, t / n as f64);
            worst = worst.max((rotational_energy(&q, l, inertia) / e0 - 1.0).abs());
        }
        (q, worst)
    }

    #[test]
    fn asymmetric_top_keeps_energy_bounded_and_converges_at_second_order() {
        // Spin close to the intermediate axis: the unstable "tennis racket" motion, which flips
        // the body over and over, the hardest case for a rotation integrator.
        let inertia = Vector3::new(1.0, 2.0, 3.0);
        let q0 = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
        let l = q0.transform_vector(&Vector3::new(0.05, 2.0, 0.03));
        let t = 20.0; // several flips: the intermediate-axis period here is ~10 s
        let exact = reference(q0, l, inertia, t);
        let mut errors = Vec::new();
        for n in [2_000usize, 4_000, 8_000] {
            let (q, energy_drift) = run(q0, &l, &inertia, t, n);
            // Energy bounded at O(h²): h = 1e-2..2.5e-3 with |ω| ~ 1 rad/s.
            assert!(
                energy_drift < 1e-3,
                "n = {n}: energy error {energy_drift:e}"
            );
            errors.push(q.angle_to(&exact));
        }
        for w in errors.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (1.8..2.3).contains(&order),
                "order {order}, errors {errors:?}"
            );
        }
        assert!(errors[2] < 1e-3, "{errors:?}");
    }

    #[test]
    fn energy_error_does_not_drift_over_a_thousand_rotations() {
        let inertia = Vector3::new(0.2, 1.1, 1.3);
        let q0 = UnitQuaternion::from_euler_angles(1.0, 0.4, -0.3);
        let l = Vector3::new(0.7, -0.4, 1.9);
        let (q, first) = run(q0, &l, &inertia, 1_000.0, 100_000);
        let (_, second) = run(q, &l, &inertia, 1_000.0, 100_000);
        // A symplectic step keeps the energy error at its O(h²) bound; a drifting one (explicit
        // Euler or RK on Euler's equations) would grow it with time.
        assert!(first < 2e-3 && second < 2e-3, "{first:e} {second:e}");
        assert!(second < 1.5 * first, "grew from {first:e} to {second:e}");
    }
}
