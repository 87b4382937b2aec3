//! The step of adaptive staples ([`crate::adaptive`]): rigid staples as bodies and flexible
//! ones as sub-stepped chains inside one multi-rate step, every sphere's contacts evaluated
//! once per step.
//!
//! 1. half kick of dt/2 by the slow loads at the step's start: rigid staples' bodies by their
//!    spheres' loads summed, flexible staples' spheres each by its own, then the drift: the
//!    bodies move dt, the flexible staples take their bonds' n sub-steps (`substeps.rs`);
//! 2. the rigid staples' spheres get their centres, velocities and spins from their bodies and
//!    the slow loads are evaluated at the new positions (with each sphere's closing half kick,
//!    which for the rigid staples' spheres the bodies' own kick supersedes);
//! 3. every `check_every` steps, the switches ([`crate::adaptive::Adaptive::assess`], then
//!    [`crate::adaptive::Adaptive::switch`]).
//!
//! Everything is per staple or per sphere in a fixed order, so the bits do not depend on the
//! thread count.

use super::gather::GatherChunk;
use super::substeps::{mean_motion_over, substep_runs};
use super::{Phase, Stepper};
use crate::rigid::{RigidBodies, SphereUpdate, rotation};
use crate::world::World;
use rayon::prelude::*;

/// Each staple's spheres and bonds as one run (bonds are laid out staple by staple, as
/// [`World::add_staple`] lays them).
pub(super) fn staple_runs(world: &World) -> Vec<GatherChunk> {
    let staples = &world.staples;
    let mut runs: Vec<GatherChunk> = (0..staples.len())
        .map(|k| {
            let r = staples.spheres(k);
            GatherChunk {
                spheres: [r.start as u32, r.end as u32],
                bonds: [0, 0],
            }
        })
        .collect();
    let mut next = 0u32;
    for (k, run) in runs.iter_mut().enumerate() {
        let inside = |s: u32| (run.spheres[0]..run.spheres[1]).contains(&s);
        let start = next;
        while (next as usize) < world.bonds.len() && inside(world.bonds[next as usize].i) {
            let b = &world.bonds[next as usize];
            assert!(inside(b.j), "bond {next} joins staple {k} to another");
            next += 1;
        }
        run.bonds = [start, next];
    }
    assert_eq!(
        next as usize,
        world.bonds.len(),
        "bonds are not laid out staple by staple"
    );
    runs
}

/// Half kick of `h` seconds of the rigid bodies (those not `flexible`) by their loads.
fn kick_bodies(b: &mut RigidBodies, flexible: &[bool], h: f64) {
    let (mass, frozen, loads) = (&b.mass, &b.frozen, &b.loads);
    b.velocity
        .par_iter_mut()
        .zip(b.angular_momentum.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .for_each(|(k, (v, l))| {
            if flexible[k] {
                return;
            }
            if frozen[k] {
                *v = nalgebra::Vector3::zeros();
                *l = nalgebra::Vector3::zeros();
            } else {
                *v += loads[k].0 * (h / mass[k]);
                *l += loads[k].1 * h;
            }
        });
}

/// Drift of `dt` seconds of the rigid bodies.
fn drift_bodies(b: &mut RigidBodies, flexible: &[bool], dt: f64) {
    let (velocity, momentum, inertia) = (&b.velocity, &b.angular_momentum, &b.principal_inertia);
    b.position
        .par_iter_mut()
        .zip(b.orientation.par_iter_mut())
        .enumerate()
        .with_min_len(64)
        .for_each(|(k, (x, q))| {
            if !flexible[k] {
                *x += velocity[k] * dt;
                *q = rotation::free_rotation(*q, &momentum[k], &inertia[k], dt);
            }
        });
}

impl Stepper {
    /// Sums the present sphere loads into every body's load (the flexible staples' too, so
    /// that a staple turned rigid by a check has its load).
    fn adaptive_body_loads(&mut self, world: &mut World) {
        let World {
            staples,
            particles,
            force,
            torque,
            adaptive,
            ..
        } = world;
        let bodies = &mut adaptive.as_mut().expect("adaptive world").bodies;
        let mut loads = std::mem::take(&mut bodies.loads);
        bodies.loads(staples, particles, force, torque, &mut loads);
        bodies.loads = loads;
        self.adaptive_loads_step = Some(world.step);
        self.lap(Phase::BodyLoads);
    }

    /// One step of a world of adaptive staples (see the module's comment). As on the rigid
    /// sphere path, the rigid staples' spheres get their centres, velocities and spins before
    /// the evaluation, and the rest (their final velocities, their orientations) only when
    /// [`Stepper::sync_rigid_spheres`] catches up or a staple turns flexible.
    pub(super) fn step_adaptive(&mut self, world: &mut World) {
        if self.staple_runs.len() != world.staples.len() {
            self.staple_runs = staple_runs(world);
        }
        if !world.forces_current {
            self.compute_forces(world);
            self.adaptive_loads_step = None;
        }
        if self.adaptive_loads_step != Some(world.step) {
            self.adaptive_body_loads(world);
        }
        let dt = world.dt;
        let substeps = world.model.params.bond_substeps;
        let mean_motion = world.model.params.multi_rate_mean_contacts;
        if mean_motion {
            self.step_start.0.clone_from(&world.particles.position);
            self.step_start.1.clone_from(&world.particles.orientation);
        }
        let a = world.adaptive.as_mut().expect("adaptive world");
        kick_bodies(&mut a.bodies, &a.flexible, 0.5 * dt);
        drift_bodies(&mut a.bodies, &a.flexible, dt);
        self.flexible_runs.clear();
        self.flexible_runs.extend(
            self.staple_runs
                .iter()
                .zip(&a.flexible)
                .filter(|&(_, &f)| f)
                .map(|(r, _)| *r),
        );
        self.lap(Phase::Motion);
        substep_runs(&self.flexible_runs, world, dt, substeps);
        self.lap(Phase::Bonds);
        let World {
            particles: p,
            adaptive,
            ..
        } = world;
        let a = adaptive.as_ref().expect("adaptive world");
        a.bodies.place_spheres_of(
            p,
            SphereUpdate::ForForces,
            &mut self.body_frames,
            &a.flexible,
        );
        if mean_motion {
            mean_motion_over(
                &self.step_start,
                p,
                dt,
                &a.flexible,
                &mut self.contact_motion,
            );
            self.contact_motion_ready = true;
        }
        world.time += dt;
        world.step += 1;
        self.lap(Phase::Motion);
        self.evaluate_spheres(world, Some(0.5 * dt));
        self.adaptive_body_loads(world);
        let World {
            staples,
            particles: p,
            bonds,
            force,
            torque,
            adaptive,
            ..
        } = world;
        let a = adaptive.as_mut().expect("adaptive world");
        kick_bodies(&mut a.bodies, &a.flexible, 0.5 * dt);
        self.spheres_behind = true;
        self.lap(Phase::Motion);
        a.since_check += 1;
        if a.since_check >= a.params.check_every {
            a.since_check = 0;
            let runs = &self.staple_runs;
            let p_now = &*p;
            let bond_energy = |k: usize| -> f64 {
                let [b0, b1] = runs[k].bonds;
                bonds[b0 as usize..b1 as usize]
                    .iter()
                    .map(|b| b.energy(&p_now.bond_kinematics(b.i as usize, b.j as usize)))
                    .sum()
            };
            a.assess(staples, p_now, (force, torque), bond_energy);
            if a.switch(staples, p) > 0 {
                // A staple refrozen has a new centre: its load is summed again next step.
                self.adaptive_loads_step = None;
            }
            self.lap(Phase::Watch);
        }
    }

    /// Places the rigid staples' spheres fully from their bodies (see [`Stepper::step_adaptive`]).
    pub(super) fn sync_adaptive_spheres(&mut self, world: &mut World) {
        let World {
            particles: p,
            adaptive,
            ..
        } = world;
        let a = adaptive.as_ref().expect("adaptive world");
        a.bodies
            .place_spheres_of(p, SphereUpdate::Full, &mut self.body_frames, &a.flexible);
        self.lap(Phase::Motion);
    }
}
