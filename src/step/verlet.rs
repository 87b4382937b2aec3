//! The velocity-Verlet parts of the step that touch every sphere: kicks and the drift.

use crate::World;
use crate::parallel::MIN_LEN;
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

/// The unit quaternion of rotation vector `r` (axis·angle, rad). A sphere turns by ~1e-4 rad
/// per step, where the series of cos(θ/2) and sin(θ/2)/θ to θ⁴ is exact to round-off (the first
/// omitted terms are below 3e-17 for θ < 0.01), and saves the sin/cos of every sphere.
fn turn(r: &Vector3<f64>) -> nalgebra::Quaternion<f64> {
    let t2 = r.norm_squared();
    if t2 < 1e-4 {
        let c = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
        let s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
        nalgebra::Quaternion::from_parts(c, r * s)
    } else {
        UnitQuaternion::from_scaled_axis(*r).into_inner()
    }
}

/// Velocity Verlet's opening half kick of `h` seconds (frozen spheres held at rest) and its
/// drift of `dt` in one pass over the spheres: positions and orientations advance at the
/// kicked velocities and spins: the arithmetic of a kick pass followed by a drift pass, with
/// one sweep over the spheres instead of two.
pub(super) fn kick_and_drift(world: &mut World, h: f64, dt: f64) {
    let World {
        particles: p,
        force,
        torque,
        ..
    } = world;
    let (mass, inertia, frozen) = (&p.mass, &p.inertia, &p.frozen);
    p.position
        .par_iter_mut()
        .zip(p.orientation.par_iter_mut())
        .zip(p.velocity.par_iter_mut())
        .zip(p.angular_velocity.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (((x, q), v), w))| {
            kick(
                v,
                w,
                frozen[i],
                (&force[i], &torque[i]),
                (mass[i], inertia[i]),
                h,
            );
            drift(x, q, v, w, dt);
        });
}

/// One sphere's drift of `dt` seconds at velocity `v` and spin `w`.
#[inline(always)]
pub(super) fn drift(
    x: &mut Vector3<f64>,
    q: &mut UnitQuaternion<f64>,
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    dt: f64,
) {
    *x += *v * dt;
    if *w != Vector3::zeros() {
        let turned = turn(&(*w * dt)) * q.quaternion();
        *q = UnitQuaternion::new_unchecked(renormalized(turned));
    }
}

/// `q` scaled back to unit length by one Newton step for 1/|q|, q·(3 − |q|²)/2: the product of
/// two unit quaternions is unit to round-off (|q|² = 1 + ε, ε ~ 1e-16), and the step leaves an
/// error of order ε², where dividing by the norm cost a square root and four divisions per
/// sphere (half the drift's time, issue 20).
#[inline(always)]
fn renormalized(q: nalgebra::Quaternion<f64>) -> nalgebra::Quaternion<f64> {
    let n2 = q.norm_squared();
    if (n2 - 1.0).abs() < 1e-6 {
        q * (0.5 * (3.0 - n2))
    } else {
        // Far from unit (a state written elsewhere): the Newton step would converge slowly or
        // not at all.
        q / n2.sqrt()
    }
}

/// One sphere's half kick by `h` seconds of force and torque `load` (a frozen sphere is held
/// at rest), shared by the opening kick and the gather that ends with the closing one.
#[inline(always)]
pub(super) fn kick(
    v: &mut Vector3<f64>,
    w: &mut Vector3<f64>,
    frozen: bool,
    load: (&Vector3<f64>, &Vector3<f64>),
    (mass, inertia): (f64, f64),
    h: f64,
) {
    if frozen {
        *v = Vector3::zeros();
        *w = Vector3::zeros();
    } else {
        *v += load.0 * (h / mass);
        *w += load.1 * (h / inertia);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renormalizing_keeps_a_turning_quaternion_unit() {
        // A million small turns, as a spinning sphere takes them: the norm stays within
        // round-off of one, as normalizing by the norm each time would keep it.
        let mut q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.9)).into_inner();
        let r = Vector3::new(1.3e-4, -0.7e-4, 2.1e-4);
        let mut worst = 0.0f64;
        for _ in 0..1_000_000 {
            q = renormalized(turn(&r) * q);
            worst = worst.max((q.norm() - 1.0).abs());
        }
        println!("largest |q| - 1: {worst:.2e}");
        assert!(worst < 1e-15, "{worst:e}");
        // And a quaternion off unit by 1e-8 comes back to within 1e-15 in one step.
        let off = UnitQuaternion::from_scaled_axis(r).into_inner() * (1.0 + 1e-8);
        assert!((renormalized(off).norm() - 1.0).abs() < 1e-15);
        // One far from unit (a foreign state) is divided by its norm instead.
        let far = UnitQuaternion::from_scaled_axis(r).into_inner() * 3.0;
        assert!((renormalized(far).norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_small_angle_turn_agrees_with_sin_and_cos() {
        let mut worst = 0.0f64;
        for k in 0..3000 {
            let angle = 1e-10 * 10f64.powf(k as f64 * 9.0 / 3000.0);
            let axis = Vector3::new(0.2, (k as f64).sin(), (2.3 * k as f64).cos()).normalize();
            let exact = UnitQuaternion::from_scaled_axis(axis * angle).into_inner();
            let series = turn(&(axis * angle));
            worst = worst.max((series.coords - exact.coords).norm());
        }
        println!("largest difference from sin/cos: {worst:.2e}");
        assert!(worst < 3e-16, "{worst:e}");
    }
}
