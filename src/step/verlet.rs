//! The velocity-Verlet parts of the step that touch every sphere: half kicks and the drift.

use crate::World;
use crate::parallel::MIN_LEN;
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Half kick: velocities and spins advance by `h` seconds of the present forces and torques
/// (frozen spheres are held at rest).
pub(super) fn half_kick(world: &mut World, h: f64) {
    let World {
        particles: p,
        force,
        torque,
        ..
    } = world;
    let (mass, inertia, frozen) = (&p.mass, &p.inertia, &p.frozen);
    p.velocity
        .par_iter_mut()
        .zip(p.angular_velocity.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (v, w))| {
            if frozen[i] {
                *v = Vector3::zeros();
                *w = Vector3::zeros();
            } else {
                *v += force[i] * (h / mass[i]);
                *w += torque[i] * (h / inertia[i]);
            }
        });
}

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

/// Drift: positions and orientations advance by `dt` at the present velocities and spins.
pub(super) fn drift(world: &mut World, dt: f64) {
    let p = &mut world.particles;
    let (velocity, angular_velocity) = (&p.velocity, &p.angular_velocity);
    p.position
        .par_iter_mut()
        .zip(p.orientation.par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (x, q))| {
            *x += velocity[i] * dt;
            let w = angular_velocity[i];
            if w != Vector3::zeros() {
                let turned = turn(&(w * dt)) * q.quaternion();
                *q = UnitQuaternion::new_normalize(turned);
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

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
