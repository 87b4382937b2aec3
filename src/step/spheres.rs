//! The sphere path of the force evaluation: bonds, listed sphere pairs and a gather per sphere
//! (boundaries included), in three parallel passes that each write their own outputs. Flexible
//! staples always take it; rigid ones take it on [`super::RigidPath::Spheres`].

use super::walls::{
    SphereMotion, boundary_forces, bounding_sphere, motions_at, reachable_boundaries,
};
use super::{PairOut, Phase, Stepper};
use crate::contact::{ContactKinematics, PairEffective};
use crate::parallel::{MIN_LEN, REDUCTION_CHUNK, par_max};
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::Vector3;
use rayon::prelude::*;

/// The contact of spheres i and j of `p` that touch (`d` = x_i − x_j, `dist2` = |d|² below
/// the square of their radii's sum), moving with velocities `v` and spins `w`: the force on
/// i and the torques on both, by `law` with the mixed `moduli`; advances the history `shear`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn pair_contact(
    p: &crate::world::Particles,
    [i, j]: [usize; 2],
    d: &Vector3<f64>,
    dist2: f64,
    v: [&Vector3<f64>; 2],
    w: [&Vector3<f64>; 2],
    (law, moduli): (&crate::contact::ContactLaw, &PairEffective),
    shear: &mut Vector3<f64>,
    dt: f64,
) -> PairOut {
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let reach = ri + rj;
    let dist = dist2.sqrt();
    let n = d / dist;
    let overlap = reach - dist;
    let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
    let v_rel = v[0] - v[1] - (ai * w[0] + aj * w[1]).cross(&n);
    let (mi, mj) = (p.mass[i], p.mass[j]);
    let eff = PairEffective {
        radius: ri * rj / reach,
        mass: mi * mj / (mi + mj),
        ..*moduli
    };
    let kin = ContactKinematics {
        overlap,
        normal: n,
        relative_velocity: v_rel,
    };
    let c = law.evaluate(&eff, &kin, shear, dt);
    let arm = n.cross(&c.tangential);
    PairOut {
        force_i: c.force,
        torque_i: -ai * arm,
        torque_j: -aj * arm,
    }
}

/// The pair records of an evaluation, as one sphere's gather reads them.
pub(super) struct PairRecords<'a> {
    /// `first[i]..first[i+1]`: the pairs whose first sphere is i.
    pub first: &'a [u32],
    /// `incoming_first[i]..incoming_first[i+1]` index `incoming_pair`: those whose second is i.
    pub incoming_first: &'a [u32],
    /// Pair indices grouped by second sphere, ascending.
    pub incoming_pair: &'a [u32],
    /// Per pair: whether it touches.
    pub touching: &'a [bool],
    /// Per pair: its force and torques.
    pub out: &'a [PairOut],
}

impl PairRecords<'_> {
    /// Adds sphere i's pair forces and torques to `f`, `tq`: as first sphere, then as second,
    /// each ascending (the fixed order of every gather).
    #[inline]
    pub fn add(&self, i: usize, f: &mut Vector3<f64>, tq: &mut Vector3<f64>) {
        for k in self.first[i] as usize..self.first[i + 1] as usize {
            if self.touching[k] {
                let o = &self.out[k];
                *f += o.force_i;
                *tq += o.torque_i;
            }
        }
        let incoming = self.incoming_first[i] as usize..self.incoming_first[i + 1] as usize;
        for &k in &self.incoming_pair[incoming] {
            if self.touching[k as usize] {
                let o = &self.out[k as usize];
                *f -= o.force_i;
                *tq += o.torque_j;
            }
        }
    }
}

impl Stepper {
    /// Evaluates forces and torques at the world's current state into `world.force/torque`
    /// (and, for rigid staples, the bodies' loads).
    ///
    /// This also advances the contact histories by one time step, so call it once per step
    /// ([`Stepper::step`] does); it is public for tests and diagnostics.
    pub fn compute_forces(&mut self, world: &mut World) {
        if self.on_segments(world) {
            // The segment path, then the spheres as the sphere path leaves them.
            self.segments.note_externals(world);
            self.evaluate_segments(world);
            self.gather_rigid_spheres(world);
            self.spheres_behind = false;
            return;
        }
        // Steps here move spheres (and may rebuild the list) under any segment lists.
        self.segments.invalidate();
        if self.bonds_seen != world.bonds.len()
            || self.bond_first.len() != world.particles.len() + 1
        {
            self.index_bonds(world);
        }
        let bodies = world.rigid.as_ref();
        if self.neighbors.needs_rebuild(
            &world.particles.position,
            &world.staples,
            world.skin,
            bodies,
        ) {
            self.neighbors
                .rebuild(&world.particles, world.skin, &mut world.contacts, bodies);
        }
        self.lap(Phase::Neighbors);
        let World {
            model,
            particles: p,
            staples,
            bonds,
            boundaries,
            contacts,
            wall_contacts,
            boundary_force,
            force,
            torque,
            dt,
            time,
            max_bond_strain,
            drag,
            ..
        } = world;
        let drag = *drag;
        let dt = *dt;
        let t = *time;
        let law = model.contact_law;
        let mat = model.material;
        // Mixed moduli once per evaluation through the material's mixing rules (one material);
        // radius and mass are filled in per contact.
        let pair_moduli = PairEffective::sphere_sphere(&mat, 1.0, 1.0, &mat, 1.0, 1.0);
        let wall_moduli = PairEffective::sphere_wall(&mat, 1.0, 1.0, &mat);

        // Pass 1: bonds (rigid staples have none to evaluate).
        let bonded = world.rigid.is_none();
        let bonds: &[crate::bond::Bond] = if bonded { bonds } else { &[] };
        bonds
            .par_iter()
            .zip(self.bond_out.par_iter_mut())
            .for_each(|(b, out)| {
                *out = b.force(&p.bond_kinematics(b.i as usize, b.j as usize));
            });
        if bonded && !self.bond_out.is_empty() {
            let worst = par_max(&self.bond_out, |o| o.strain.abs());
            *max_bond_strain = max_bond_strain.max(worst);
        }
        if let Some(c) = &mut self.clock {
            c.lap(Phase::Bonds);
        }

        // Pass 2: sphere pairs.
        self.pair_out.resize(contacts.len(), PairOut::default());
        self.pair_touching.resize(contacts.len(), false);
        let pair_first = &self.neighbors.pair_first;
        contacts
            .partner
            .par_iter()
            .zip(contacts.shear.par_iter_mut())
            .zip(self.pair_out.par_iter_mut())
            .zip(self.pair_touching.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(k, (((&j, shear), out), touching))| {
                let i = pair_first[k] as usize;
                let j = j as usize;
                let d = p.position[i] - p.position[j];
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let reach = ri + rj;
                let dist2 = d.norm_squared();
                if dist2 >= reach * reach {
                    *shear = Vector3::zeros();
                    *touching = false;
                    return;
                }
                *out = pair_contact(
                    p,
                    [i, j],
                    &d,
                    dist2,
                    [&p.velocity[i], &p.velocity[j]],
                    [&p.angular_velocity[i], &p.angular_velocity[j]],
                    (&law, &pair_moduli),
                    shear,
                    dt,
                );
                *touching = true;
            });

        if let Some(c) = &mut self.clock {
            c.lap(Phase::Pairs);
        }

        // Pass 3: gather per sphere, boundaries included.
        let gravity = model.gravity;
        let (bond_first, bond_entry, bond_out) =
            (&self.bond_first, &self.bond_entry, &self.bond_out);
        let pairs = PairRecords {
            first: &contacts.first,
            incoming_first: &self.neighbors.incoming_first,
            incoming_pair: &self.neighbors.incoming_pair,
            touching: &self.pair_touching,
            out: &self.pair_out,
        };
        let boundaries = &*boundaries;
        motions_at(boundaries, t, &mut self.boundary_motion);
        let boundary_motion = &self.boundary_motion;
        std::mem::swap(&mut self.staple_reach, &mut self.staple_reach_before);
        // A new stepper knows nothing of the history slots: all bits, so the first evaluation
        // looks at every boundary.
        self.staple_reach_before.resize(staples.len(), u64::MAX);
        self.staple_reach.resize(staples.len(), u64::MAX);
        // A rigid staple's bounding sphere is its body's (centre of mass, constant radius); a
        // flexible one's is found from its spheres.
        let body_spheres = world
            .rigid
            .as_ref()
            .filter(|b| b.bounds.len() == staples.len())
            .map(|b| (&b.position, &b.bounds));
        if boundaries.len() <= 64 {
            self.staple_reach
                .par_iter_mut()
                .enumerate()
                .with_min_len(16)
                .for_each(|(k, mask)| {
                    let (centre, reach) = match body_spheres {
                        Some((centre, bounds)) => (centre[k], bounds[k].reach + 1e-9),
                        None => bounding_sphere(p, staples.spheres(k)),
                    };
                    *mask = reachable_boundaries(&centre, reach, boundaries, boundary_motion, t);
                });
        }
        let (staple_reach, staple_reach_before) = (&self.staple_reach, &self.staple_reach_before);
        self.wall_out
            .resize(p.len(), [(WallSlot::EMPTY, Vector3::zeros()); WALL_SLOTS]);
        self.wall_count.resize(p.len(), 0);
        force
            .par_iter_mut()
            .zip(torque.par_iter_mut())
            .zip(wall_contacts.par_iter_mut())
            .zip(self.wall_out.par_iter_mut())
            .zip(self.wall_count.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(i, ((((f_out, t_out), slots), wall_out), wall_count))| {
                let mut f = p.mass[i] * (gravity - drag * p.velocity[i]) + p.external_force[i];
                let mut tq = p.external_torque[i] - (drag * p.inertia[i]) * p.angular_velocity[i];
                let my_bonds = if bonded {
                    &bond_entry[bond_first[i] as usize..bond_first[i + 1] as usize]
                } else {
                    &[]
                };
                for &e in my_bonds {
                    let o = &bond_out[(e >> 1) as usize];
                    if e & 1 == 0 {
                        f -= o.force_j;
                        tq += o.torque_i;
                    } else {
                        f += o.force_j;
                        tq += o.torque_j;
                    }
                }
                pairs.add(i, &mut f, &mut tq);
                let k = p.staple[i] as usize;
                if staple_reach[k] | staple_reach_before[k] == 0 {
                    // No boundary within reach, now or at the last evaluation, so no history
                    // to clear either.
                    *wall_count = 0;
                    *f_out = f;
                    *t_out = tq;
                    return;
                }
                let (fw, tw, n) = boundary_forces(
                    &SphereMotion::of(p, i),
                    boundaries,
                    staple_reach[k],
                    boundary_motion,
                    slots,
                    wall_out,
                    &law,
                    &wall_moduli,
                    t,
                    dt,
                );
                *wall_count = n as u8;
                *f_out = f + fw;
                *t_out = tq + tw;
            });

        if let Some(c) = &mut self.clock {
            c.lap(Phase::Gather);
        }

        // Boundary reactions: fixed chunks, then a sequential sum over chunks.
        let nb = boundaries.len();
        boundary_force
            .iter_mut()
            .for_each(|f| *f = Vector3::zeros());
        if nb > 0 && !p.is_empty() {
            let chunks = p.len().div_ceil(REDUCTION_CHUNK);
            self.wall_partial.clear();
            self.wall_partial.resize(chunks * nb, Vector3::zeros());
            self.wall_partial
                .par_chunks_mut(nb)
                .zip(self.wall_out.par_chunks(REDUCTION_CHUNK))
                .zip(self.wall_count.par_chunks(REDUCTION_CHUNK))
                .for_each(|((acc, outs), counts)| {
                    for (out, &n) in outs.iter().zip(counts) {
                        for &(b, f) in &out[..n as usize] {
                            acc[b as usize] -= f;
                        }
                    }
                });
            for partial in self.wall_partial.chunks(nb) {
                for (total, part) in boundary_force.iter_mut().zip(partial) {
                    *total += part;
                }
            }
        }
        world.forces_current = true;
        self.lap(Phase::Reactions);
        if world.rigid.is_some() {
            self.sum_body_loads(world);
        }
    }
}
