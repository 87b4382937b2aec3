//! Energy bookkeeping for conservation checks.

use crate::contact::PairEffective;
use crate::world::{WallSlot, World};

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
