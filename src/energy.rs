//! Energy bookkeeping for conservation checks.

use crate::contact::PairEffective;
use crate::world::{WallSlot, World};
use nalgebra::{Matrix3, Vector3};

/// The parts of the total mechanical energy, J (gravity measured from z = 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy {
    /// Translational kinetic energy.
    pub kinetic: f64,
    /// Rotational kinetic energy.
    pub rotational: f64,
    /// Gravitational potential energy −Σ m·g·x.
    pub gravity: f64,
    /// Elastic energy stored in bonds.
    pub bond: f64,
    /// Elastic energy stored in sphere–sphere and sphere–boundary contacts.
    pub contact: f64,
}

/// Total kinetic energy, translation and spin, J.
pub fn kinetic_energy(world: &World) -> f64 {
    world.particles.kinetic_energy()
}

/// Kinetic energy of the staples' deformation, J: per staple, its spheres' kinetic energy
/// (translation and spin) less that of the rigid body with the same linear and angular
/// momentum (½·M·V² + ½·Ω·L, Ω = I⁻¹·L about the centre of mass, the spheres' own inertia in
/// I). What the bonds' fast modes hold, which a rigid staple cannot; a staple of one sphere,
/// or one whose inertia cannot be inverted, counts for nothing.
pub fn internal_kinetic_energy(world: &World) -> f64 {
    let p = &world.particles;
    (0..world.staples.len())
        .map(|k| {
            let spheres = world.staples.spheres(k);
            let mass: f64 = p.mass[spheres.clone()].iter().sum();
            if spheres.len() < 2 || mass <= 0.0 {
                return 0.0;
            }
            let weighted = |f: &dyn Fn(usize) -> Vector3<f64>| {
                spheres
                    .clone()
                    .map(|i| f(i) * p.mass[i])
                    .sum::<Vector3<f64>>()
                    / mass
            };
            let centre = weighted(&|i| p.position[i]);
            let velocity = weighted(&|i| p.velocity[i]);
            let mut momentum = Vector3::zeros();
            let mut inertia = Matrix3::zeros();
            let mut kinetic = 0.0;
            for i in spheres.clone() {
                let (m, d, u) = (p.mass[i], p.position[i] - centre, p.velocity[i] - velocity);
                momentum += m * d.cross(&u) + p.inertia[i] * p.angular_velocity[i];
                inertia += m * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
                    + Matrix3::identity() * p.inertia[i];
                kinetic += 0.5 * m * u.norm_squared()
                    + 0.5 * p.inertia[i] * p.angular_velocity[i].norm_squared();
            }
            let Some(inverse) = inertia.try_inverse() else {
                return 0.0;
            };
            let spin = inverse * momentum;
            (kinetic - 0.5 * spin.dot(&momentum)).max(0.0)
        })
        .sum()
}

impl Energy {
    /// Sum of all parts.
    pub fn total(&self) -> f64 {
        self.kinetic + self.rotational + self.gravity + self.bond + self.contact
    }

    /// Measures the energy of `world` (positions and the stored velocities).
    pub fn of(world: &World) -> Self {
        let p = &world.particles;
        let mut e = Energy::default();
        for i in 0..p.len() {
            e.kinetic += 0.5 * p.mass[i] * p.velocity[i].norm_squared();
            e.rotational += 0.5 * p.inertia[i] * p.angular_velocity[i].norm_squared();
            e.gravity -= p.mass[i] * world.model.gravity.dot(&p.position[i]);
        }
        e.bond = world
            .bonds
            .iter()
            .map(|b| b.energy(&p.bond_kinematics(b.i as usize, b.j as usize)))
            .sum();
        let law = &world.model.contact_law;
        let mat = &world.model.material;
        let c = &world.contacts;
        for i in 0..p.len() {
            for k in c.first[i] as usize..c.first[i + 1] as usize {
                let j = c.partner[k] as usize;
                let overlap = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
                if overlap > 0.0 {
                    let eff = PairEffective::sphere_sphere(
                        mat,
                        p.radius[i],
                        p.mass[i],
                        mat,
                        p.radius[j],
                        p.mass[j],
                    );
                    e.contact += law.elastic_energy(&eff, overlap, &c.shear[k]);
                }
            }
            for slot in &world.wall_contacts[i] {
                if slot.boundary == WallSlot::EMPTY {
                    continue;
                }
                let wall = &world.boundaries[slot.boundary as usize];
                if let Some(hit) = wall.contact(world.time, &p.position[i], p.radius[i]) {
                    let eff = PairEffective::sphere_wall(mat, p.radius[i], p.mass[i], mat);
                    e.contact += law.elastic_energy(&eff, hit.overlap, &slot.shear);
                }
            }
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_staple_in_rigid_motion_has_no_internal_kinetic_energy() {
        use crate::bench::{BenchScene, bench_world};
        let mut world = bench_world(BenchScene::Pluviation, 3, 1).unwrap();
        // Every staple moving and turning as a rigid body: v = V + Ω × (x − c), ω = Ω.
        let p = &mut world.particles;
        for k in 0..world.staples.len() {
            let r = world.staples.spheres(k);
            let c = p.position[r.clone()].iter().sum::<Vector3<f64>>() / r.len() as f64;
            let (v, w) = (
                Vector3::new(0.1, -0.2, 0.05 * k as f64),
                Vector3::new(3.0, 1.0 + k as f64, -2.0),
            );
            for i in r {
                p.velocity[i] = v + w.cross(&(p.position[i] - c));
                p.angular_velocity[i] = w;
            }
        }
        let total = p.kinetic_energy();
        let internal = internal_kinetic_energy(&world);
        assert!(total > 0.0);
        assert!(internal < 1e-12 * total, "{internal:e} of {total:e}");
        // One sphere of the first staple shaken: that staple's motion is no longer rigid.
        world.particles.velocity[5] += Vector3::new(0.0, 0.0, 0.3);
        let internal = internal_kinetic_energy(&world);
        let m = world.particles.mass[5];
        // Most of the kick's ½·m·(0.3 m/s)² is internal (a little moves the staple as a whole).
        assert!(
            internal > 0.9 * 0.5 * m * 0.09 && internal < 0.5 * m * 0.09 * 1.01,
            "{internal:e}"
        );
    }
}
