//! The sphere path of the force evaluation: bonds, listed sphere pairs and a gather per sphere
//! (boundaries included), in three parallel passes that each write their own outputs. Flexible
//! staples always take it; rigid ones take it on [`super::RigidPath::Spheres`].

use super::gather::{Gather, PairRecords};
use super::walls::{bounding_sphere, motions_at, reachable_boundaries};
use super::{PairOut, Phase, Stepper};
use crate::bond::{BondForce, SphereStates, bond_forces_here};
use crate::contact::{ContactKinematics, PairEffective};
use crate::parallel::DisjointMut;
use crate::parallel::{MIN_LEN, REDUCTION_CHUNK};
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

thread_local! {
    /// Per worker thread, the bond records of the chunk it gathers (reused: no allocation
    /// once it has grown to a chunk's bonds).
    static CHUNK_BONDS: std::cell::RefCell<Vec<BondForce>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Stepper {
    /// Evaluates forces and torques at the world's current state into `world.force/torque`
    /// (and, for rigid staples, the bodies' loads).
    ///
    /// This also advances the contact histories by one time step, so call it once per step
    /// ([`Stepper::step`] does); it is public for tests and diagnostics.
    pub fn compute_forces(&mut self, world: &mut World) {
        self.evaluate_spheres(world, None);
    }

    /// [`Stepper::compute_forces`]; with `kick` = Some(h) (flexible staples only) each sphere's
    /// gather ends with its closing half kick of h seconds (the arithmetic of a kick pass of its
    /// own, one sweep fewer over the spheres).
    pub(super) fn evaluate_spheres(&mut self, world: &mut World, kick: Option<f64>) {
        debug_assert!(kick.is_none() || world.rigid.is_none());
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
            || self.staples_seen != world.staples.first_sphere.len()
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
        let multi_rate = world.is_multi_rate();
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

        // Pass 1: bonds (rigid staples have none to evaluate), unless the gather evaluates
        // them chunk by chunk (see `gather.rs`).
        // Multi-rate steps take the bonds in sub-steps of their own (`substeps.rs`).
        let bonded = world.rigid.is_none() && !multi_rate;
        let chunked = bonded && self.gather_chunks.is_some();
        if bonded && !chunked {
            let worst = crate::bond::bond_forces(bonds, p, &mut self.bond_out[..bonds.len()]);
            *max_bond_strain = max_bond_strain.max(worst);
        }
        if let Some(c) = &mut self.clock {
            c.lap(Phase::Bonds);
        }

        // Pass 2: sphere pairs.
        self.pair_out.resize(contacts.len(), PairOut::default());
        self.pair_touching.resize(contacts.len(), false);
        let pair_first = &self.neighbors.pair_first;
        // Contacts see each sphere's mean motion over the step where a multi-rate step left
        // it (`substeps.rs`), else its velocity and spin.
        let contact_motion = std::mem::take(&mut self.contact_motion_ready)
            .then_some((&self.contact_motion.0[..], &self.contact_motion.1[..]));
        let (cv, cw) = contact_motion.unwrap_or((&p.velocity[..], &p.angular_velocity[..]));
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
                    [&cv[i], &cv[j]],
                    [&cw[i], &cw[j]],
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
        let pairs = PairRecords::listed(
            &contacts.first,
            &self.neighbors,
            &self.pair_touching,
            &self.pair_out,
        );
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
        self.wall_out
            .resize(p.len(), [(WallSlot::EMPTY, Vector3::zeros()); WALL_SLOTS]);
        self.wall_count.resize(p.len(), 0);
        // The gather writes each sphere's velocity and spin (its kick) after reading them;
        // nothing else reads them in this pass but the bonds of the sphere's own chunk.
        let crate::world::Particles {
            position,
            orientation,
            velocity,
            angular_velocity,
            radius,
            mass,
            inertia,
            staple,
            frozen,
            external_force,
            external_torque,
        } = p;
        let gather = Gather {
            gravity,
            drag,
            position,
            radius,
            mass,
            inertia,
            staple,
            frozen,
            external: (external_force, external_torque),
            bonded,
            bond_index: (&self.bond_first, &self.bond_entry),
            pairs,
            reach: (&self.staple_reach, &self.staple_reach_before),
            boundaries: (boundaries, &self.boundary_motion),
            wall_law: (&law, &wall_moduli),
            t,
            dt,
            kick,
            contact_motion,
        };
        match self.gather_chunks.as_deref().filter(|_| bonded) {
            None => {
                let records = &self.bond_out;
                force
                    .par_iter_mut()
                    .zip(torque.par_iter_mut())
                    .zip(wall_contacts.par_iter_mut())
                    .zip(self.wall_out.par_iter_mut())
                    .zip(self.wall_count.par_iter_mut())
                    .zip(velocity.par_iter_mut())
                    .zip(angular_velocity.par_iter_mut())
                    .enumerate()
                    .with_min_len(MIN_LEN)
                    .for_each(|(i, outputs)| gather.sphere(i, outputs.into(), records, 0));
            }
            Some(chunks) => {
                let outputs = (
                    DisjointMut::new(force),
                    DisjointMut::new(torque),
                    DisjointMut::new(wall_contacts),
                    DisjointMut::new(&mut self.wall_out),
                    DisjointMut::new(&mut self.wall_count),
                    DisjointMut::new(velocity),
                    DisjointMut::new(angular_velocity),
                );
                let (position, orientation) = (&*position, &*orientation);
                let worst = chunks
                    .par_iter()
                    .map(|c| {
                        let r = c.spheres[0] as usize..c.spheres[1] as usize;
                        // SAFETY: the chunks' sphere ranges are disjoint (consecutive runs
                        // of staples, `gather_chunks`), each taken once.
                        let (f, tq, slots, wall_out, wall_count, v, w) = unsafe {
                            (
                                outputs.0.range(r.clone()),
                                outputs.1.range(r.clone()),
                                outputs.2.range(r.clone()),
                                outputs.3.range(r.clone()),
                                outputs.4.range(r.clone()),
                                outputs.5.range(r.clone()),
                                outputs.6.range(r.clone()),
                            )
                        };
                        let bonds = &bonds[c.bonds[0] as usize..c.bonds[1] as usize];
                        CHUNK_BONDS.with_borrow_mut(|records| {
                            records.resize(bonds.len(), BondForce::default());
                            let states = SphereStates {
                                first: r.start,
                                position: &position[r.clone()],
                                orientation: &orientation[r.clone()],
                                velocity: v,
                                angular_velocity: w,
                            };
                            let worst = bond_forces_here(bonds, &states, records);
                            let outs = f
                                .iter_mut()
                                .zip(tq)
                                .zip(slots)
                                .zip(wall_out)
                                .zip(wall_count)
                                .zip(v.iter_mut())
                                .zip(w.iter_mut());
                            for (k, outputs) in outs.enumerate() {
                                let i = r.start + k;
                                gather.sphere(i, outputs.into(), records, c.bonds[0] as usize);
                            }
                            worst
                        })
                    })
                    .reduce(|| f64::NEG_INFINITY, f64::max);
                *max_bond_strain = max_bond_strain.max(worst);
            }
        }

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
