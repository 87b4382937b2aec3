//! What a staple's loads would do to its wire: the internal moment at each cut of the chain
//! and the deflection it stands for, the measure [`super::Adaptive`] switches staples by.

use nalgebra::{Matrix3, Vector3};

/// The tip deflection (m) of a cantilever of length `arm` (m) and bending stiffness `ei`
/// (N·m²) that holds elastic energy `energy` (J): U = 3·EI·δ²/(2·arm³). It puts a staple's
/// stored bond energy on the scale of the load criterion.
pub fn stored_deflection(energy: f64, ei: f64, arm: f64) -> f64 {
    (2.0 * energy.max(0.0) * arm.powi(3) / (3.0 * ei)).sqrt()
}

/// The largest deflection (m) the loads `force`, `torque` (N, N·m) on a chain of spheres at
/// `position` (m) with masses and spin inertias `mass` (kg, kg·m²), in wire order, would cause
/// at any cut between consecutive spheres ([`cut_moments`], [`cut_deflection`]).
pub fn load_deflection(
    position: &[Vector3<f64>],
    masses: (&[f64], &[f64]),
    loads: (&[Vector3<f64>], &[Vector3<f64>]),
    stiffness: (f64, f64),
    arm: f64,
) -> f64 {
    let mut worst = 0.0f64;
    each_cut_moment(position, masses, loads, |j, m| {
        worst = worst.max(cut_deflection(&m, position, j, stiffness, arm));
    });
    worst
}

/// The internal moment (N·m) at each cut of a chain (`out[j]` for the cut between spheres j
/// and j + 1; the last slot is left as it was), from the loads as in [`each_cut_moment`].
pub fn cut_moments(
    position: &[Vector3<f64>],
    masses: (&[f64], &[f64]),
    loads: (&[Vector3<f64>], &[Vector3<f64>]),
    out: &mut [Vector3<f64>],
) {
    each_cut_moment(position, masses, loads, |j, m| out[j] = m);
}

/// The deflection (m) a moment `m` (N·m) at the cut after sphere `j` causes: split into
/// bending and torsion about the cut's axis, `(M_b/EI + M_t/GJ)·arm²/2`, the tip deflection of
/// a cantilever of length `arm` (m) clamped at the cut, for stiffnesses `ei`, `gj` (N·m²).
pub fn cut_deflection(
    m: &Vector3<f64>,
    position: &[Vector3<f64>],
    j: usize,
    (ei, gj): (f64, f64),
    arm: f64,
) -> f64 {
    let axis = (position[j + 1] - position[j]).normalize();
    let twist = m.dot(&axis);
    let bend = (m - twist * axis).norm();
    (bend / ei + twist.abs() / gj) * 0.5 * arm * arm
}

/// Calls `at(j, m)` with the internal moment `m` (N·m) that the spheres up to j pass across
/// the cut halfway to sphere j + 1, for every cut of the chain. Each sphere's load is taken
/// less its share of the chain's rigid acceleration (the centre's and the angular one about
/// it; centripetal terms neglected, as in a quasi-static bed), so a chain in free motion
/// carries no internal load.
fn each_cut_moment(
    position: &[Vector3<f64>],
    (mass, spin_inertia): (&[f64], &[f64]),
    (force, torque): (&[Vector3<f64>], &[Vector3<f64>]),
    mut at: impl FnMut(usize, Vector3<f64>),
) {
    let n = position.len();
    if n < 2 {
        return;
    }
    let total: f64 = mass.iter().sum();
    let centre = position
        .iter()
        .zip(mass)
        .map(|(x, m)| x * *m)
        .sum::<Vector3<f64>>()
        / total;
    let load: Vector3<f64> = force.iter().sum();
    let mut moment = Vector3::zeros();
    let mut tensor = Matrix3::zeros();
    for i in 0..n {
        let r = position[i] - centre;
        moment += r.cross(&force[i]) + torque[i];
        tensor += Matrix3::identity() * (mass[i] * r.norm_squared() + spin_inertia[i])
            - (r * r.transpose()) * mass[i];
    }
    let acceleration = load / total;
    let alpha = tensor
        .try_inverse()
        .map(|inv| inv * moment)
        .unwrap_or_else(Vector3::zeros);
    let (mut sum_f, mut sum_xf, mut sum_t) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    for j in 0..n - 1 {
        let r = position[j] - centre;
        let f = force[j] - mass[j] * (acceleration + alpha.cross(&r));
        sum_f += f;
        sum_xf += r.cross(&f);
        sum_t += torque[j] - spin_inertia[j] * alpha;
        // Moment about the cut, halfway to the next sphere, of everything before it.
        let cut = 0.5 * (position[j] + position[j + 1]) - centre;
        at(j, sum_xf - cut.cross(&sum_f) + sum_t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight chain of `n` unit-spaced spheres along x, unit masses and spin inertias.
    fn chain(n: usize) -> (Vec<Vector3<f64>>, Vec<f64>, Vec<f64>) {
        let x = (0..n).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        (x, vec![1.0; n], vec![0.1; n])
    }

    #[test]
    fn a_chain_in_free_motion_carries_no_internal_load() {
        // Gravity alone (every sphere's weight) and a torque that spins the chain up: the
        // loads are the rigid acceleration's, so no cut passes any moment.
        let (x, m, i_s) = chain(9);
        let g = Vector3::new(0.0, -3.0, -9.81);
        let f: Vec<_> = m.iter().map(|m| g * *m).collect();
        let t = vec![Vector3::zeros(); 9];
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (1.0, 1.0), 1.0);
        assert!(d < 1e-12, "{d:e}");
        // Loads that spin it up about its centre as a whole (each sphere's share of one
        // angular acceleration): no cut passes a moment either.
        let alpha = Vector3::new(0.0, 0.0, 2.0);
        let c = Vector3::new(4.0, 0.0, 0.0);
        let f: Vec<_> = x
            .iter()
            .zip(&m)
            .map(|(x, m)| alpha.cross(&(x - c)) * *m)
            .collect();
        let t: Vec<_> = i_s.iter().map(|i| alpha * *i).collect();
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (1.0, 1.0), 1.0);
        assert!(d < 1e-12, "{d:e}");
    }

    #[test]
    fn three_point_bending_gives_the_beam_moment_at_the_middle() {
        // Forces F/2 up at both ends and F down in the middle of a chain of length L = 8: the
        // largest moment is F·L/4, at the cuts beside the middle sphere (half a spacing off:
        // F/2·(L/2 − 1/2)); bending only, so the deflection is M/EI·arm²/2.
        let (x, m, i_s) = chain(9);
        let big_f = 2.0e-3;
        let mut f = vec![Vector3::zeros(); 9];
        f[0].y = 0.5 * big_f;
        f[8].y = 0.5 * big_f;
        f[4].y = -big_f;
        let t = vec![Vector3::zeros(); 9];
        let (ei, gj, arm) = (3.0e-4, 2.0e-4, 0.5);
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (ei, gj), arm);
        let moment = 0.5 * big_f * 3.5;
        let expected = moment / ei * 0.5 * arm * arm;
        assert!((d - expected).abs() < 1e-12 * expected, "{d} vs {expected}");
    }

    #[test]
    fn a_twisting_couple_is_torsion_against_gj() {
        // Torques ±τ about the chain's axis at its ends: every cut carries the twist τ.
        let (x, m, i_s) = chain(5);
        let f = vec![Vector3::zeros(); 5];
        let mut t = vec![Vector3::zeros(); 5];
        t[0].x = 1e-3;
        t[4].x = -1e-3;
        let (ei, gj, arm) = (5.0, 2.0, 1.0);
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (ei, gj), arm);
        assert!((d - 1e-3 / gj * 0.5).abs() < 1e-15, "{d}");
    }

    #[test]
    fn stored_energy_maps_back_to_the_cantilever_deflection() {
        // A cantilever of stiffness 3EI/L³ bent by δ holds 3EI·δ²/(2L³).
        let (ei, arm, delta): (f64, f64, f64) = (3.9e-7, 5.78e-3, 2.0e-5);
        let energy = 3.0 * ei * delta * delta / (2.0 * arm.powi(3));
        assert!((stored_deflection(energy, ei, arm) - delta).abs() < 1e-15);
        assert_eq!(stored_deflection(-1e-30, ei, arm), 0.0);
    }

    #[test]
    fn the_cut_moments_give_the_largest_deflection_the_wrapper_reports() {
        // Three-point bending again: the moments written per cut are the beam's (F/2 times
        // the distance to the nearer end, half a spacing off), and the wrapper's largest
        // deflection is theirs, to the bit.
        let (x, m, i_s) = chain(9);
        let mut f = vec![Vector3::zeros(); 9];
        f[0].y = 1e-3;
        f[8].y = 1e-3;
        f[4].y = -2e-3;
        let t = vec![Vector3::zeros(); 9];
        let mut out = vec![Vector3::zeros(); 9];
        let (ei, gj, arm) = (3.0e-4, 2.0e-4, 0.5);
        cut_moments(&x, (&m, &i_s), (&f, &t), &mut out);
        for (j, mj) in out[..8].iter().enumerate() {
            let lever = if j < 4 {
                j as f64 + 0.5
            } else {
                7.5 - j as f64
            };
            assert!((mj.norm() - 1e-3 * lever).abs() < 1e-15, "cut {j}: {mj}");
        }
        let worst = (0..8)
            .map(|j| cut_deflection(&out[j], &x, j, (ei, gj), arm))
            .fold(0.0, f64::max);
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (ei, gj), arm);
        assert_eq!(worst.to_bits(), d.to_bits());
    }
}
