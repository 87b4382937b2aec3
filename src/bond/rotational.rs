//! Rotational bonded-particle model: axial, shear, bending and torsion springs with damping.
//!
//! A bond joins spheres i and j. At creation it records the rest length L₀, the bond direction in
//! each sphere's body frame (d_i, d_j) and the rest relative orientation q_rel = q_i⁻¹·q_j. With
//! r = x_j − x_i, L = |r|, n = r/L and the carried directions a_i = q_i·d_i, a_j = q_j·d_j,
//! ā = (a_i + a_j)/|a_i + a_j|, the bond stores the energy
//!
//! U = ½k_r(L − L₀)² + ½k_s|s|² + ½k_b|φ_b|² + ½k_t|φ_t|²,
//!
//! * s = r − (r·ā)ā, the transverse offset of j from the line the two spheres carry (shear);
//! * φ the rotation vector of q_dev = q_j·q_rel⁻¹·q_i⁻¹ (how far j has turned from rigidly
//!   following i), split into torsion φ_t = (φ·ā)ā and bending φ_b = φ − φ_t.
//!
//! Forces are −∂U/∂x exactly for the axial and shear parts (the shear torques included), and the
//! leading-order gradient for bending and torsion (exact for small relative rotations), so total
//! linear and angular momentum are conserved to round-off. In the small-deformation limit this is a
//! discrete Timoshenko beam: shear force V = k_s(Δ − L·θ̄), bending moment M = k_b·Δθ, which is what
//! the cantilever test checks against its closed form. Stiffnesses follow the paper:
//! k_r = EA/s, k_s = GA/s, k_b = EI/s, k_t = GJ/s for a circular wire section of diameter d.
//!
//! Damping (all zero-work on rigid motion): axial −γ_n(v_rel·n)n; shear −γ_s·P⊥(v_rel − ω̄×r)
//! with ω̄ the mean spin, balanced by torques −½r×F on both spheres; bending and torsion
//! −γ_b·Δω⊥ and −γ_t·(Δω·ā)ā with Δω = ω_j − ω_i.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Spring constants of one bond.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BondStiffness {
    /// Axial k_r = EA/s, N/m.
    pub axial: f64,
    /// Shear k_s = GA/s, N/m.
    pub shear: f64,
    /// Bending k_b = EI/s, N·m/rad.
    pub bending: f64,
    /// Torsion k_t = GJ/s, N·m/rad.
    pub torsion: f64,
}

/// The reduced value a·b/(a + b) of a two-sphere mode (masses, or rotational inertias).
pub fn reduced(a: f64, b: f64) -> f64 {
    a * b / (a + b)
}

impl BondStiffness {
    /// The paper's stiffnesses for a wire of diameter `d` (m) between spheres `s` (m) apart.
    pub fn for_wire(youngs_modulus: f64, shear_modulus: f64, d: f64, s: f64) -> Self {
        let area = std::f64::consts::PI * d * d / 4.0;
        let second_moment = std::f64::consts::PI * d.powi(4) / 64.0;
        let polar = 2.0 * second_moment;
        Self {
            axial: youngs_modulus * area / s,
            shear: shear_modulus * area / s,
            bending: youngs_modulus * second_moment / s,
            torsion: shear_modulus * polar / s,
        }
    }

    /// Viscous coefficients at `ratio` of critical damping of the two-sphere modes, for reduced
    /// mass `m_star` (kg) and reduced moment of inertia `i_star` (kg·m²).
    pub fn damping(&self, ratio: f64, m_star: f64, i_star: f64) -> BondStiffness {
        let c = |k: f64, m: f64| 2.0 * ratio * (k * m).sqrt();
        BondStiffness {
            axial: c(self.axial, m_star),
            shear: c(self.shear, m_star),
            bending: c(self.bending, i_star),
            torsion: c(self.torsion, i_star),
        }
    }
}

/// One bond: its spheres, rest state, springs and dashpots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bond {
    /// First sphere (global index).
    pub i: u32,
    /// Second sphere (global index).
    pub j: u32,
    /// Rest length L₀, m.
    pub rest_length: f64,
    /// Rest bond direction (i → j) in i's body frame.
    pub rest_dir_i: Vector3<f64>,
    /// Rest bond direction (i → j) in j's body frame.
    pub rest_dir_j: Vector3<f64>,
    /// Rest relative orientation q_i⁻¹·q_j.
    pub rest_relative: UnitQuaternion<f64>,
    /// Spring constants.
    pub stiffness: BondStiffness,
    /// Dashpot coefficients (same fields, in kg/s and N·m·s/rad).
    pub damping: BondStiffness,
}

/// State of the two spheres a bond joins.
#[derive(Debug, Clone, Copy)]
pub struct BondKinematics {
    /// Position of i, m.
    pub x_i: Vector3<f64>,
    /// Position of j, m.
    pub x_j: Vector3<f64>,
    /// Orientation of i.
    pub q_i: UnitQuaternion<f64>,
    /// Orientation of j.
    pub q_j: UnitQuaternion<f64>,
    /// Velocity of i, m/s.
    pub v_i: Vector3<f64>,
    /// Velocity of j, m/s.
    pub v_j: Vector3<f64>,
    /// Angular velocity of i, rad/s.
    pub w_i: Vector3<f64>,
    /// Angular velocity of j, rad/s.
    pub w_j: Vector3<f64>,
}

/// Forces and torques a bond exerts (i receives −`force_j`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BondForce {
    /// Force on j, N.
    pub force_j: Vector3<f64>,
    /// Torque on i, N·m.
    pub torque_i: Vector3<f64>,
    /// Torque on j, N·m.
    pub torque_j: Vector3<f64>,
    /// Axial strain (L − L₀)/L₀.
    pub strain: f64,
}

/// Below this tan(θ/2) the rotation vector comes from [`atan_over_x`]'s series (a bond's
/// relative rotation is far smaller, so the step never calls atan2, 10 % of a flexible step).
pub(super) const SERIES_TAN_HALF_ANGLE: f64 = 0.05;

/// atan(x)/x for |x| ≤ [`SERIES_TAN_HALF_ANGLE`], from its Taylor series in x² = `x2`: the
/// first omitted term, x¹²/13, is below 2e-17, under half an ulp of the result.
fn atan_over_x(x2: f64) -> f64 {
    // Estrin's scheme: three independent pairs joined by x⁴ and x⁸, a dependency chain of four
    // operations where Horner's rule has twelve.
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let low = 1.0 - x2 * (1.0 / 3.0);
    let mid = 1.0 / 5.0 - x2 * (1.0 / 7.0);
    let high = 1.0 / 9.0 - x2 * (1.0 / 11.0);
    low + x4 * mid + x8 * high
}

/// Rotation vector (axis·angle, angle in [0, π]) of a unit quaternion.
pub(super) fn rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    // Choose the hemisphere with w ≥ 0 so the angle is the short way round.
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    // θ = 2·atan(s/w) with s = |v|, so θ/s = 2·atan(x)/(x·w), x = s/w.
    let s2 = v.norm_squared();
    let limit = SERIES_TAN_HALF_ANGLE * w;
    if s2 < limit * limit {
        let inv_w = 1.0 / w;
        return v * (2.0 * atan_over_x(s2 * (inv_w * inv_w)) * inv_w);
    }
    let s = s2.sqrt();
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

impl Bond {
    /// A bond whose rest state is the current state of the two spheres.
    pub fn at_rest(
        i: u32,
        j: u32,
        kin: &BondKinematics,
        stiffness: BondStiffness,
        damping: BondStiffness,
    ) -> Self {
        let r = kin.x_j - kin.x_i;
        let n = r.normalize();
        Self {
            i,
            j,
            rest_length: r.norm(),
            rest_dir_i: kin.q_i.inverse_transform_vector(&n),
            rest_dir_j: kin.q_j.inverse_transform_vector(&n),
            rest_relative: kin.q_i.inverse() * kin.q_j,
            stiffness,
            damping,
        }
    }

    /// The deformation measures (r, L, ā, |a_i + a_j|, a_i, a_j, s, φ).
    #[allow(clippy::type_complexity)]
    #[inline(always)]
    fn deformation(
        &self,
        kin: &BondKinematics,
    ) -> (
        Vector3<f64>,
        f64,
        Vector3<f64>,
        f64,
        Vector3<f64>,
        Vector3<f64>,
        Vector3<f64>,
        Vector3<f64>,
    ) {
        let r = kin.x_j - kin.x_i;
        let len = r.norm();
        let a_i = kin.q_i.transform_vector(&self.rest_dir_i);
        let a_j = kin.q_j.transform_vector(&self.rest_dir_j);
        let sum = a_i + a_j;
        let sum_len = sum.norm();
        // One division and three products, not three divisions.
        let a_bar = sum * (1.0 / sum_len);
        let s = r - r.dot(&a_bar) * a_bar;
        let dev = kin.q_j * self.rest_relative.inverse() * kin.q_i.inverse();
        let phi = rotation_vector(&dev);
        (r, len, a_bar, sum_len, a_i, a_j, s, phi)
    }

    /// Forces and torques on both spheres.
    #[inline(always)]
    pub fn force(&self, kin: &BondKinematics) -> BondForce {
        let (r, len, a_bar, sum_len, a_i, a_j, s, phi) = self.deformation(kin);
        let k = &self.stiffness;
        let c = &self.damping;
        let n = r * (1.0 / len);

        // Axial spring and dashpot.
        let v_rel = kin.v_j - kin.v_i;
        let mut force_j = -(k.axial * (len - self.rest_length) + c.axial * v_rel.dot(&n)) * n;

        // Shear spring: exact gradient, including the torques from the carried directions.
        force_j -= k.shear * s;
        let lever = k.shear * r.dot(&a_bar) / sum_len;
        let mut torque_i = lever * a_i.cross(&s);
        let mut torque_j = lever * a_j.cross(&s);

        // Shear dashpot on the deformation rate (rigid rotation removed), balanced by torques.
        let w_mean = 0.5 * (kin.w_i + kin.w_j);
        let rate = v_rel - w_mean.cross(&r);
        let rate_perp = rate - rate.dot(&n) * n;
        let f_shear_damp = -c.shear * rate_perp;
        force_j += f_shear_damp;
        let balance = -0.5 * r.cross(&f_shear_damp);
        torque_i += balance;
        torque_j += balance;

        // Bending and torsion springs and dashpots on the relative rotation.
        let phi_t = phi.dot(&a_bar) * a_bar;
        let phi_b = phi - phi_t;
        let dw = kin.w_j - kin.w_i;
        let dw_t = dw.dot(&a_bar) * a_bar;
        let dw_b = dw - dw_t;
        let t_rot = -(k.torsion * phi_t + k.bending * phi_b + c.torsion * dw_t + c.bending * dw_b);
        torque_j += t_rot;
        torque_i -= t_rot;

        BondForce {
            force_j,
            torque_i,
            torque_j,
            strain: (len - self.rest_length) / self.rest_length,
        }
    }

    /// Axial strain (L − L₀)/L₀ with the spheres at `position` (indexed by sphere).
    pub fn axial_strain(&self, position: &[Vector3<f64>]) -> f64 {
        let len = (position[self.j as usize] - position[self.i as usize]).norm();
        (len - self.rest_length) / self.rest_length
    }

    /// Elastic energy stored in the bond, J.
    pub fn energy(&self, kin: &BondKinematics) -> f64 {
        let (_, len, a_bar, _, _, _, s, phi) = self.deformation(kin);
        let k = &self.stiffness;
        let phi_t = phi.dot(&a_bar);
        let phi_b2 = (phi.norm_squared() - phi_t * phi_t).max(0.0);
        0.5 * (k.axial * (len - self.rest_length).powi(2)
            + k.shear * s.norm_squared()
            + k.bending * phi_b2
            + k.torsion * phi_t * phi_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_small_angle_series_agrees_with_atan2() {
        // Angles from 1e-9 rad to past the series' limit, about assorted axes.
        let mut worst = 0.0f64;
        for k in 0..4000 {
            let angle = 1e-9 * 10f64.powf(k as f64 * 8.2 / 4000.0);
            let axis = Vector3::new((k as f64).sin(), (1.7 * k as f64).cos(), 0.3).normalize();
            let q = UnitQuaternion::from_scaled_axis(axis * angle);
            let (w, v) = (q.w, q.imag());
            let s = v.norm();
            let exact = v * (2.0 * s.atan2(w) / s);
            let series = rotation_vector(&q);
            worst = worst.max((series - exact).norm() / exact.norm());
            // And the other hemisphere gives the same rotation vector.
            let flipped = UnitQuaternion::new_unchecked(-q.into_inner());
            assert_eq!(rotation_vector(&flipped), series);
        }
        println!("largest relative difference from atan2: {worst:.2e}");
        // A few ulps: each way rounds several operations (the atan2 way a division too).
        assert!(worst < 1e-15, "{worst:e}");
    }

    fn pair() -> (Bond, BondKinematics) {
        let kin = BondKinematics {
            x_i: Vector3::new(0.1, -0.2, 0.3),
            x_j: Vector3::new(0.1 + 0.45e-3, -0.2, 0.3),
            q_i: UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.1, 0.2)),
            q_j: UnitQuaternion::from_scaled_axis(Vector3::new(-0.2, 0.4, 0.1)),
            v_i: Vector3::zeros(),
            v_j: Vector3::zeros(),
            w_i: Vector3::zeros(),
            w_j: Vector3::zeros(),
        };
        let k = BondStiffness::for_wire(1.9e8, 1.9e8 / 2.6, 0.45e-3, 0.45e-3);
        (Bond::at_rest(0, 1, &kin, k, k.damping(0.0, 1.0, 1.0)), kin)
    }

    fn perturbed(kin: &BondKinematics) -> BondKinematics {
        let mut p = *kin;
        p.x_j += Vector3::new(0.7, -0.4, 0.5) * 1e-6;
        p.q_i = UnitQuaternion::from_scaled_axis(Vector3::new(1e-3, 2e-3, -1.5e-3)) * p.q_i;
        p.q_j = UnitQuaternion::from_scaled_axis(Vector3::new(-2e-3, 0.5e-3, 1e-3)) * p.q_j;
        p
    }

    #[test]
    fn rest_state_feels_nothing() {
        let (b, kin) = pair();
        let f = b.force(&kin);
        assert!(f.force_j.norm() < 1e-12 && f.torque_i.norm() < 1e-15 && f.torque_j.norm() < 1e-15);
        assert!(b.energy(&kin).abs() < 1e-25);
    }

    #[test]
    fn momentum_and_angular_momentum_balance() {
        let (b, kin) = pair();
        let p = perturbed(&kin);
        let f = b.force(&p);
        // Σ torques + Σ x × F about the origin must vanish.
        let total = f.torque_i + f.torque_j + p.x_j.cross(&f.force_j) - p.x_i.cross(&f.force_j);
        let scale = f.force_j.norm() * 0.45e-3 + f.torque_i.norm();
        assert!(total.norm() < 1e-9 * scale, "{total:?} vs {scale}");
    }

    #[test]
    fn force_is_minus_energy_gradient_in_position() {
        let (b, kin) = pair();
        let p = perturbed(&kin);
        let f = b.force(&p).force_j;
        let h = 1e-10;
        for ax in 0..3 {
            let mut plus = p;
            let mut minus = p;
            plus.x_j[ax] += h;
            minus.x_j[ax] -= h;
            let fd = -(b.energy(&plus) - b.energy(&minus)) / (2.0 * h);
            assert!(
                (fd - f[ax]).abs() < 1e-6 * f.norm(),
                "axis {ax}: {fd} vs {}",
                f[ax]
            );
        }
    }

    #[test]
    fn torque_is_minus_energy_gradient_in_rotation_to_leading_order() {
        let (b, kin) = pair();
        let p = perturbed(&kin);
        let t = b.force(&p).torque_j;
        let h = 1e-8;
        for ax in 0..3 {
            let mut dv = Vector3::zeros();
            dv[ax] = h;
            let mut plus = p;
            let mut minus = p;
            plus.q_j = UnitQuaternion::from_scaled_axis(dv) * p.q_j;
            minus.q_j = UnitQuaternion::from_scaled_axis(-dv) * p.q_j;
            let fd = -(b.energy(&plus) - b.energy(&minus)) / (2.0 * h);
            // Bending/torsion use the small-rotation gradient: relative error O(|φ|) ~ 1e-3.
            assert!(
                (fd - t[ax]).abs() < 5e-3 * t.norm(),
                "axis {ax}: {fd} vs {}",
                t[ax]
            );
        }
    }

    #[test]
    fn swapping_the_spheres_changes_nothing() {
        let (b, kin) = pair();
        let p = perturbed(&kin);
        let swapped_kin = BondKinematics {
            x_i: kin.x_j,
            x_j: kin.x_i,
            q_i: kin.q_j,
            q_j: kin.q_i,
            ..kin
        };
        let b2 = Bond::at_rest(1, 0, &swapped_kin, b.stiffness, b.damping);
        let ps = BondKinematics {
            x_i: p.x_j,
            x_j: p.x_i,
            q_i: p.q_j,
            q_j: p.q_i,
            v_i: p.v_j,
            v_j: p.v_i,
            w_i: p.w_j,
            w_j: p.w_i,
        };
        let f1 = b.force(&p);
        let f2 = b2.force(&ps);
        let tol = 1e-9 * f1.force_j.norm();
        assert!((f1.force_j + f2.force_j).norm() < tol);
        assert!((f1.torque_i - f2.torque_j).norm() < 1e-9 * f1.torque_i.norm());
        assert!((f1.torque_j - f2.torque_i).norm() < 1e-9 * f1.torque_j.norm());
    }

    #[test]
    fn rigid_motion_is_undamped() {
        let (mut b, kin) = pair();
        b.damping = b.stiffness.damping(0.3, 2.7e-7, 5.5e-15);
        let w = Vector3::new(3.0, -1.0, 2.0);
        let v0 = Vector3::new(0.1, 0.2, -0.1);
        let mut p = kin;
        p.w_i = w;
        p.w_j = w;
        p.v_i = v0 + w.cross(&kin.x_i);
        p.v_j = v0 + w.cross(&kin.x_j);
        let f = b.force(&p);
        assert!(f.force_j.norm() < 1e-12 && f.torque_j.norm() < 1e-15);
    }
}
