//! Mass properties of a rigid staple from its spheres: total mass, centre of mass, and the inertia
//! tensor (sphere offsets plus each sphere's own spin, 2/5·m·r²) in its principal frame.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// A rigid body's constants and frame, as built from a set of spheres.
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass (world frame), m.
    pub centre: Vector3<f64>,
    /// Principal moments of inertia about the centre of mass, kg·m² (ascending).
    pub principal_inertia: Vector3<f64>,
    /// Orientation of the principal frame (principal → world), right-handed.
    pub orientation: UnitQuaternion<f64>,
    /// Sphere centres in the principal frame, m.
    pub offsets: Vec<Vector3<f64>>,
}

/// Mass properties of spheres at `positions` (m) with masses `mass` (kg) and own moments of
/// inertia `spin_inertia` (kg·m², isotropic).
pub fn mass_properties(
    positions: &[Vector3<f64>],
    mass: &[f64],
    spin_inertia: &[f64],
) -> MassProperties {
    let total: f64 = mass.iter().sum();
    let centre = positions
        .iter()
        .zip(mass)
        .map(|(x, m)| x * *m)
        .sum::<Vector3<f64>>()
        / total;
    let mut tensor = Matrix3::zeros();
    for ((x, m), i_s) in positions.iter().zip(mass).zip(spin_inertia) {
        let r = x - centre;
        tensor += Matrix3::identity() * (m * r.norm_squared() + i_s) - (r * r.transpose()) * *m;
    }
    let (principal_inertia, axes) = principal_axes(&tensor);
    let frame = Rotation3::from_matrix_unchecked(axes);
    let orientation = UnitQuaternion::from_rotation_matrix(&frame);
    let to_body = orientation.inverse();
    let offsets = positions
        .iter()
        .map(|x| to_body.transform_vector(&(x - centre)))
        .collect();
    MassProperties {
        mass: total,
        centre,
        principal_inertia,
        orientation,
        offsets,
    }
}

/// Eigenvalues (ascending) and a right-handed matrix of unit eigenvectors (columns) of a
/// symmetric 3 × 3 tensor. Degenerate moments (a lone sphere, a straight chain's two equal
/// ones) get the world axes where the decomposition leaves them free.
fn principal_axes(tensor: &Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let eig = tensor.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let values = Vector3::from_fn(|k, _| eig.eigenvalues[order[k]]);
    let scale = values.amax().max(f64::MIN_POSITIVE);
    if (values[2] - values[0]) <= 1e-12 * scale {
        return (values, Matrix3::identity());
    }
    let mut axes = Matrix3::from_fn(|r, c| eig.eigenvectors[(r, order[c])]);
    // A fixed sign per axis (largest component positive) makes the frame a function of the
    // tensor alone, and the third axis completes a right-handed frame.
    for c in 0..2 {
        let col = axes.column(c).into_owned();
        if col[col.iamax()] < 0.0 {
            axes.set_column(c, &(-col));
        }
    }
    let third = axes.column(0).cross(&axes.column(1)).normalize();
    axes.set_column(2, &third);
    (values, axes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dumbbell_moments_match_closed_form() {
        // Two spheres of mass m at ±a on a line tilted in the xy plane: I = 2ma² + 2I_s about
        // the two perpendicular axes, 2I_s about the line.
        let (m, a, i_s) = (2.0, 0.5, 0.1);
        let dir = Vector3::new(1.0, 1.0, 0.0).normalize();
        let x = [
            dir * a + Vector3::new(1.0, 2.0, 3.0),
            -dir * a + Vector3::new(1.0, 2.0, 3.0),
        ];
        let p = mass_properties(&x, &[m, m], &[i_s, i_s]);
        assert!((p.centre - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-15);
        let want = Vector3::new(
            2.0 * i_s,
            2.0 * m * a * a + 2.0 * i_s,
            2.0 * m * a * a + 2.0 * i_s,
        );
        assert!(
            (p.principal_inertia - want).norm() < 1e-12,
            "{:?}",
            p.principal_inertia
        );
        // The smallest moment's axis is the line.
        let axis = p.orientation.transform_vector(&Vector3::x());
        assert!(axis.dot(&dir).abs() > 1.0 - 1e-12);
        // Offsets rebuild the positions.
        for (xi, s) in x.iter().zip(&p.offsets) {
            assert!((p.centre + p.orientation.transform_vector(s) - xi).norm() < 1e-14);
        }
    }

    #[test]
    fn asymmetric_body_frame_is_right_handed_and_diagonalises() {
        let x = [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(-0.7, 0.4, 0.2),
            Vector3::new(0.1, 0.9, -0.5),
            Vector3::new(0.5, 0.1, 0.8),
        ];
        let m = [1.0, 2.0, 0.5, 1.5];
        let p = mass_properties(&x, &m, &[0.01; 4]);
        let r = p.orientation.to_rotation_matrix();
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        // Inertia in the principal frame is diagonal with the stated moments.
        let mut t = Matrix3::zeros();
        for (s, mi) in p.offsets.iter().zip(&m) {
            t += Matrix3::identity() * (mi * s.norm_squared() + 0.01) - s * s.transpose() * *mi;
        }
        for a in 0..3 {
            for b in 0..3 {
                let want = if a == b { p.principal_inertia[a] } else { 0.0 };
                assert!((t[(a, b)] - want).abs() < 1e-12, "{a}{b}: {}", t[(a, b)]);
            }
        }
    }
}
