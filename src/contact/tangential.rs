//! Linear history-dependent tangential spring with Coulomb cap.
//!
//! The spring stiffness follows Mindlin's no-slip solution, k_t = 8·G*·a (it grows with the
//! contact radius a like the Hertz stiffness does); the stored displacement ξ lives in the
//! tangent plane and is carried by the contact across steps and neighbour rebuilds.

use nalgebra::Vector3;

/// Mindlin tangential stiffness k_t = 8·G*·a, N/m.
pub fn mindlin_stiffness(g_star: f64, a: f64) -> f64 {
    8.0 * g_star * a
}

/// Projects the stored displacement into the plane normal to `n`, keeping its length.
pub fn rotate_into_plane(shear: &mut Vector3<f64>, n: &Vector3<f64>) {
    let len2 = shear.norm_squared();
    if len2 == 0.0 {
        return;
    }
    let projected = *shear - shear.dot(n) * n;
    let p2 = projected.norm_squared();
    *shear = if p2 > 0.0 {
        projected * (len2 / p2).sqrt()
    } else {
        Vector3::zeros()
    };
}

/// Tangential force −k_t·ξ − η_t·v_t capped at `cap` (= μ·|F_n|), and whether it slid.
///
/// When the trial force exceeds the cap it is scaled onto the cone and ξ is reset to the
/// displacement that the capped force implies, so the spring does not keep growing while sliding.
pub fn capped_force(
    shear: &mut Vector3<f64>,
    v_t: Vector3<f64>,
    k_t: f64,
    eta_t: f64,
    cap: f64,
) -> (Vector3<f64>, bool) {
    let trial = -k_t * *shear - eta_t * v_t;
    let mag = trial.norm();
    if mag <= cap {
        return (trial, false);
    }
    let capped = if mag > 0.0 {
        trial * (cap / mag)
    } else {
        Vector3::zeros()
    };
    *shear = if k_t > 0.0 {
        -(capped + eta_t * v_t) / k_t
    } else {
        Vector3::zeros()
    };
    (capped, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_keeps_length_and_removes_normal_part() {
        let mut s = Vector3::new(1.0, 0.0, 1.0);
        rotate_into_plane(&mut s, &Vector3::z());
        assert!((s.norm() - 2f64.sqrt()).abs() < 1e-15);
        assert!(s.z.abs() < 1e-15);
    }

    #[test]
    fn sticking_spring_is_linear() {
        let mut s = Vector3::new(1e-7, 0.0, 0.0);
        let (f, slid) = capped_force(&mut s, Vector3::zeros(), 100.0, 0.0, 1.0);
        assert!(!slid);
        assert!((f - Vector3::new(-1e-5, 0.0, 0.0)).norm() < 1e-20);
    }

    #[test]
    fn sliding_resets_spring_to_cap() {
        let mut s = Vector3::new(1.0, 0.0, 0.0);
        let (f, slid) = capped_force(&mut s, Vector3::zeros(), 100.0, 0.0, 2.0);
        assert!(slid);
        assert!((f.norm() - 2.0).abs() < 1e-12);
        assert!((s.x - 0.02).abs() < 1e-15);
    }
}
