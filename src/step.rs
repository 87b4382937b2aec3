//! The stepper: velocity Verlet over a [`World`], owning only scratch memory.
//!
//! One step (kick–drift–kick): v += F/m·dt/2, ω += τ/I·dt/2; x += v·dt, q ← exp(ω·dt)·q; t += dt;
//! forces at the new positions; v += F/m·dt/2, ω += τ/I·dt/2. The orientation update is exact for
//! a constant world-frame ω (spheres have isotropic inertia, so ω̇ = τ/I has no gyroscopic term).
//!
//! Force evaluation runs in three parallel passes that each write their own outputs: bonds → one
//! record per bond, sphere pairs → one record per listed pair, then one gather per sphere that sums
//! gravity, external load, its bonds, its pairs (as first sphere, then as second, each ascending)
//! and its boundaries in that fixed order. Sums never depend on the thread count.

use crate::bond::BondForce;
use crate::contact::{ContactKinematics, PairEffective};
use crate::neighbor::NeighborList;
use crate::parallel::{MIN_LEN, REDUCTION_CHUNK, par_max};
use crate::rigid::SphereUpdate;
use crate::watch::{Failure, Watch};
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    force_i: Vector3<f64>,
    torque_i: Vector3<f64>,
    torque_j: Vector3<f64>,
}

/// Per-sphere boundary forces of one evaluation, for the reaction totals.
type WallOut = [(u32, Vector3<f64>); WALL_SLOTS];

/// Working memory for stepping a world; rebuildable from the world at any time.
#[derive(Debug, Default)]
pub struct Stepper {
    /// Neighbour search scratch.
    pub neighbors: NeighborList,
    bond_out: Vec<BondForce>,
    pair_out: Vec<PairOut>,
    /// Per listed pair, whether it touches: apart from `pair_out` so that the gather's look at
    /// a pair that does not touch (95 % of them in a settled bed) reads one byte, not a 72-byte
    /// record from anywhere in memory (4–5 % of a rigid 1,000-staple step).
    pair_touching: Vec<bool>,
    bond_first: Vec<u32>,
    bond_entry: Vec<u32>,
    wall_out: Vec<WallOut>,
    /// Entries of `wall_out` in use per sphere (the reduction reads only those).
    wall_count: Vec<u8>,
    wall_partial: Vec<Vector3<f64>>,
    bonds_seen: usize,
    /// Each boundary's displacement and velocity at the evaluation's time (once per step, not
    /// once per sphere: a sinusoid's sine was 12 % of a vibrating step).
    boundary_motion: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per staple, a bit per boundary its bounding sphere reaches this step (all bits when
    /// there are more than 64 boundaries): spheres skip the boundaries their staple cannot
    /// touch, which is most of them in a box (the walls were 13 % of a rigid step).
    staple_reach: Vec<u64>,
    /// `staple_reach` of the previous evaluation: a boundary a staple touched then may hold
    /// wall history to clear now; a staple with no bit in either skips its boundaries.
    staple_reach_before: Vec<u64>,
    /// Rigid staples only: each body's force and torque about its centre of mass.
    body_loads: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The step whose forces `body_loads` sums (the next step's first half kick reuses it).
    body_loads_step: Option<u64>,
    /// Rigid staples only: each body's rotation matrix and angular velocity.
    body_frames: Vec<(nalgebra::Matrix3<f64>, Vector3<f64>)>,
    /// Rigid staples: the last step placed the spheres' centres but not yet their final
    /// velocities and orientations.
    spheres_behind: bool,
    /// Per boundary, Σ force·dt over the steps since [`Stepper::take_mean_boundary_force`].
    boundary_impulse: Vec<Vector3<f64>>,
    /// Duration those steps cover, s.
    impulse_time: f64,
    /// The self-check run every `watch.every` steps and at the end of each [`Stepper::run`].
    pub watch: Watch,
    failure: Option<Failure>,
    since_check: u64,
}

impl Stepper {
    /// Scratch sized for `world`.
    pub fn new(world: &World) -> Self {
        let mut s = Self {
            watch: Watch::for_world(world),
            ..Self::default()
        };
        s.index_bonds(world);
        s
    }

    /// The numerical failure that stopped stepping, if any (see [`crate::watch`]).
    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// Takes the failure out (stepping stays stopped until then).
    pub fn take_failure(&mut self) -> Option<Failure> {
        self.failure.take()
    }

    fn check(&mut self, world: &World) {
        self.since_check = 0;
        let strains = self.bond_out.iter().map(|b| b.strain);
        self.failure = self.watch.check(world, strains);
    }

    fn index_bonds(&mut self, world: &World) {
        let n = world.particles.len();
        self.bond_first.clear();
        self.bond_first.resize(n + 1, 0);
        for b in &world.bonds {
            self.bond_first[b.i as usize + 1] += 1;
            self.bond_first[b.j as usize + 1] += 1;
        }
        for i in 0..n {
            self.bond_first[i + 1] += self.bond_first[i];
        }
        self.bond_entry.clear();
        self.bond_entry.resize(self.bond_first[n] as usize, 0);
        let mut fill = vec![0u32; n];
        // Bond order is the fixed summation order: ascending bond index per sphere.
        for (k, b) in world.bonds.iter().enumerate() {
            for (sphere, role) in [(b.i as usize, 0u32), (b.j as usize, 1u32)] {
                self.bond_entry[(self.bond_first[sphere] + fill[sphere]) as usize] =
                    (k as u32) << 1 | role;
                fill[sphere] += 1;
            }
        }
        self.bond_out.clear();
        self.bond_out
            .resize(world.bonds.len(), BondForce::default());
        self.bonds_seen = world.bonds.len();
    }

    /// Advances `world` by `steps` time steps, or fewer if the watch finds a numerical failure
    /// ([`Stepper::failure`]; no step is taken while one is pending).
    ///
    /// The loop itself runs on a rayon worker, so a pass too small to split runs inline instead
    /// of being handed to the pool and waited for (which dominated small scenes).
    pub fn run(&mut self, world: &mut World, steps: u64) {
        if self.failure.is_some() {
            return;
        }
        rayon::join(
            || {
                for _ in 0..steps {
                    self.advance(world, false);
                    self.since_check += 1;
                    if self.since_check >= self.watch.every {
                        self.sync_rigid_spheres(world);
                        self.check(world);
                        if self.failure.is_some() {
                            return;
                        }
                    }
                }
                if steps > 0 {
                    self.sync_rigid_spheres(world);
                    self.check(world);
                }
            },
            || (),
        );
    }

    /// Advances `world` by one time step.
    pub fn step(&mut self, world: &mut World) {
        self.advance(world, true);
    }

    /// One step; rigid staples leave their spheres' velocities and orientations as the force
    /// evaluation needed them unless `sync` (nothing inside a run reads them before the next
    /// drift places them again, and [`Stepper::sync_rigid_spheres`] catches up before anyone
    /// looks: the bits are those of placing them every step).
    fn advance(&mut self, world: &mut World, sync: bool) {
        if world.rigid.is_some() {
            self.step_rigid(world);
            if sync {
                self.sync_rigid_spheres(world);
            }
        } else {
            if !world.forces_current {
                self.compute_forces(world);
            }
            let dt = world.dt;
            half_kick(world, 0.5 * dt);
            drift(world, dt);
            world.time += dt;
            world.step += 1;
            self.compute_forces(world);
            half_kick(world, 0.5 * dt);
        }
        self.add_boundary_impulse(world);
    }

    /// Adds this step's boundary reactions × dt to the running impulse (the force at the end
    /// of each step stands for the whole step).
    fn add_boundary_impulse(&mut self, world: &World) {
        let forces = &world.boundary_force;
        if self.boundary_impulse.len() != forces.len() {
            self.boundary_impulse = vec![Vector3::zeros(); forces.len()];
            self.impulse_time = 0.0;
        }
        for (acc, f) in self.boundary_impulse.iter_mut().zip(forces) {
            *acc += f * world.dt;
        }
        self.impulse_time += world.dt;
    }

    /// Each boundary's mean reaction force since the last call (the time-integral of its force
    /// over the steps taken, divided by their duration), N; `None` if no step was taken. The
    /// pull records these, not the force of one instant, so its samples do not alias the
    /// contact rattle.
    pub fn take_mean_boundary_force(&mut self) -> Option<Vec<Vector3<f64>>> {
        if self.impulse_time <= 0.0 {
            return None;
        }
        let mean = self
            .boundary_impulse
            .iter()
            .map(|j| j / self.impulse_time)
            .collect();
        self.boundary_impulse
            .iter_mut()
            .for_each(|j| *j = Vector3::zeros());
        self.impulse_time = 0.0;
        Some(mean)
    }

    /// One velocity Verlet step of rigid staples: the bodies are kicked and drifted, and their
    /// spheres placed from them before each force evaluation and after the last kick.
    fn step_rigid(&mut self, world: &mut World) {
        if !world.forces_current {
            self.compute_forces(world);
            self.body_loads_step = None;
        }
        let dt = world.dt;
        if self.body_loads_step != Some(world.step) {
            self.sum_body_loads(world);
        }
        let bodies = world.rigid.as_mut().expect("rigid world");
        bodies.kick(&self.body_loads, 0.5 * dt);
        bodies.drift(dt);
        bodies.place_spheres_with(
            &mut world.particles,
            SphereUpdate::ForForces,
            &mut self.body_frames,
        );
        world.time += dt;
        world.step += 1;
        self.compute_forces(world);
        self.sum_body_loads(world);
        let bodies = world.rigid.as_mut().expect("rigid world");
        bodies.kick(&self.body_loads, 0.5 * dt);
        self.spheres_behind = true;
    }

    /// Places rigid staples' spheres fully from their bodies if a step left them behind.
    fn sync_rigid_spheres(&mut self, world: &mut World) {
        if let (true, Some(bodies)) = (self.spheres_behind, world.rigid.as_ref()) {
            bodies.place_spheres_with(
                &mut world.particles,
                SphereUpdate::Full,
                &mut self.body_frames,
            );
        }
        self.spheres_behind = false;
    }

    /// Sums the sphere loads of the current evaluation into body loads.
    fn sum_body_loads(&mut self, world: &World) {
        let bodies = world.rigid.as_ref().expect("rigid world");
        bodies.loads(
            &world.staples,
            &world.particles,
            &world.force,
            &world.torque,
            &mut self.body_loads,
        );
        self.body_loads_step = Some(world.step);
    }

    /// Evaluates forces and torques at the world's current state into `world.force/torque`.
    ///
    /// This also advances the contact histories by one time step, so call it once per step
    /// ([`Stepper::step`] does); it is public for tests and diagnostics.
    pub fn compute_forces(&mut self, world: &mut World) {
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
                let dist = dist2.sqrt();
                let n = d / dist;
                let overlap = reach - dist;
                let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
                let v_rel = p.velocity[i]
                    - p.velocity[j]
                    - (ai * p.angular_velocity[i] + aj * p.angular_velocity[j]).cross(&n);
                let (mi, mj) = (p.mass[i], p.mass[j]);
                let eff = PairEffective {
                    radius: ri * rj / reach,
                    mass: mi * mj / (mi + mj),
                    ..pair_moduli
                };
                let kin = ContactKinematics {
                    overlap,
                    normal: n,
                    relative_velocity: v_rel,
                };
                let c = law.evaluate(&eff, &kin, shear, dt);
                let arm = n.cross(&c.tangential);
                *out = PairOut {
                    force_i: c.force,
                    torque_i: -ai * arm,
                    torque_j: -aj * arm,
                };
                *touching = true;
            });

        // Pass 3: gather per sphere, boundaries included.
        let gravity = model.gravity;
        let (bond_first, bond_entry, bond_out) =
            (&self.bond_first, &self.bond_entry, &self.bond_out);
        let (pair_out, pair_touching, incoming_first, incoming_pair) = (
            &self.pair_out,
            &self.pair_touching,
            &self.neighbors.incoming_first,
            &self.neighbors.incoming_pair,
        );
        let first = &contacts.first;
        let boundaries = &*boundaries;
        self.boundary_motion.clear();
        self.boundary_motion.extend(
            boundaries
                .iter()
                .map(|b| (b.motion.offset(t), b.velocity(t))),
        );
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
                for k in first[i] as usize..first[i + 1] as usize {
                    if pair_touching[k] {
                        let o = &pair_out[k];
                        f += o.force_i;
                        tq += o.torque_i;
                    }
                }
                for &k in &incoming_pair[incoming_first[i] as usize..incoming_first[i + 1] as usize]
                {
                    if pair_touching[k as usize] {
                        let o = &pair_out[k as usize];
                        f -= o.force_i;
                        tq += o.torque_j;
                    }
                }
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
                    i,
                    p,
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
    }
}

/// Centre (the mean) and radius of a sphere holding every surface of `spheres`, plus 1 nm
/// against round-off.
fn bounding_sphere(
    p: &crate::world::Particles,
    spheres: std::ops::Range<usize>,
) -> (Vector3<f64>, f64) {
    let n = spheres.len();
    if n == 0 {
        return (Vector3::zeros(), -1.0);
    }
    let centre = p.position[spheres.clone()].iter().sum::<Vector3<f64>>() / n as f64;
    let reach = spheres
        .map(|i| (p.position[i] - centre).norm() + p.radius[i])
        .fold(0.0, f64::max)
        + 1e-9;
    (centre, reach)
}

/// Bit b set when boundary b is active and overlaps the sphere (`centre`, `reach`): no sphere
/// inside it can touch a boundary whose bit is clear. A negative `reach` (no spheres) reaches
/// nothing.
fn reachable_boundaries(
    centre: &Vector3<f64>,
    reach: f64,
    boundaries: &[crate::boundary::Boundary],
    motion: &[(Vector3<f64>, Vector3<f64>)],
    t: f64,
) -> u64 {
    if reach < 0.0 {
        return 0;
    }
    let mut mask = 0u64;
    for (b, wall) in boundaries.iter().enumerate() {
        if wall.active && wall.may_touch(&motion[b].0, t, centre, reach) {
            mask |= 1 << b;
        }
    }
    mask
}

/// Contacts of sphere `i` with every active boundary in `reach` (a bit per boundary); updates
/// its history slots.
#[allow(clippy::too_many_arguments)]
#[inline]
fn boundary_forces(
    i: usize,
    p: &crate::world::Particles,
    boundaries: &[crate::boundary::Boundary],
    reach: u64,
    motion: &[(Vector3<f64>, Vector3<f64>)],
    slots: &mut [WallSlot; WALL_SLOTS],
    wall_out: &mut WallOut,
    law: &crate::contact::ContactLaw,
    wall_moduli: &PairEffective,
    t: f64,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>, usize) {
    let mut f = Vector3::zeros();
    let mut tq = Vector3::zeros();
    let mut touched = [false; WALL_SLOTS];
    let (x, r) = (p.position[i], p.radius[i]);
    let mut n_out = 0;
    for (b, wall) in boundaries.iter().enumerate() {
        if !wall.active || (b < 64 && reach & (1 << b) == 0) {
            continue;
        }
        let (offset, velocity) = &motion[b];
        let Some(hit) = wall.contact_displaced(offset, t, &x, r) else {
            continue;
        };
        // A sphere past a fifth boundary at once has left the box (the stability watch reports
        // that); its extra contacts act without stored friction history rather than abort.
        let mut spare = WallSlot::FREE;
        let slot = match slots.iter().position(|s| s.boundary == b as u32) {
            Some(s) => Some(s),
            None => slots
                .iter()
                .position(|s| s.boundary == WallSlot::EMPTY)
                .inspect(|&s| {
                    slots[s] = WallSlot {
                        boundary: b as u32,
                        shear: Vector3::zeros(),
                    };
                }),
        };
        let shear = match slot {
            Some(s) => {
                touched[s] = true;
                &mut slots[s].shear
            }
            None => &mut spare.shear,
        };
        let arm = r - 0.5 * hit.overlap;
        let v_rel = p.velocity[i] - arm * p.angular_velocity[i].cross(&hit.normal) - velocity;
        let eff = PairEffective {
            radius: r,
            mass: p.mass[i],
            ..*wall_moduli
        };
        let kin = ContactKinematics {
            overlap: hit.overlap,
            normal: hit.normal,
            relative_velocity: v_rel,
        };
        let c = law.evaluate(&eff, &kin, shear, dt);
        f += c.force;
        tq -= arm * hit.normal.cross(&c.tangential);
        if n_out < WALL_SLOTS {
            wall_out[n_out] = (b as u32, c.force);
            n_out += 1;
        }
    }
    for (s, slot) in slots.iter_mut().enumerate() {
        if !touched[s] && slot.boundary != WallSlot::EMPTY {
            *slot = WallSlot::FREE;
        }
    }
    (f, tq, n_out)
}

fn half_kick(world: &mut World, h: f64) {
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

fn drift(world: &mut World, dt: f64) {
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
