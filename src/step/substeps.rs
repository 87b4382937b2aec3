//! The multi-rate step of flexible staples ([`crate::multi_rate`]): slow half kick, the bonds'
//! sub-steps run by run of whole staples, slow forces and their closing half kick.

use super::gather::GatherChunk;
use super::verlet::{drift, kick};
use super::{Phase, Stepper};
use crate::bond::{Bond, BondForce, SphereStates, bond_forces_here};
use crate::parallel::DisjointMut;
use crate::world::World;
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Per worker thread: the bond records and the bonds' loads on the spheres of the run it
/// sub-steps (reused, so a step allocates nothing once they have grown).
#[derive(Default)]
struct RunScratch {
    records: Vec<BondForce>,
    force: Vec<Vector3<f64>>,
    torque: Vec<Vector3<f64>>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<RunScratch> = std::cell::RefCell::new(RunScratch::default());
}

/// The sphere state of one run of staples, spheres `first..first + position.len()`.
pub(super) struct RunState<'a> {
    /// Index of the run's first sphere.
    pub first: usize,
    /// Centres, m.
    pub position: &'a mut [Vector3<f64>],
    /// Orientations.
    pub orientation: &'a mut [UnitQuaternion<f64>],
    /// Velocities, m/s.
    pub velocity: &'a mut [Vector3<f64>],
    /// Spins, rad/s.
    pub angular_velocity: &'a mut [Vector3<f64>],
    /// Masses, kg.
    pub mass: &'a [f64],
    /// Spin inertias, kg·m².
    pub inertia: &'a [f64],
    /// Spheres held at rest.
    pub frozen: &'a [bool],
}

/// The forces of `bonds` (all between spheres of `s`) summed per sphere into `force` and
/// `torque` (bond by bond, ascending: a fixed order); returns the largest |axial strain|.
fn bond_loads(
    bonds: &[Bond],
    s: &RunState,
    records: &mut Vec<BondForce>,
    force: &mut [Vector3<f64>],
    torque: &mut [Vector3<f64>],
) -> f64 {
    records.resize(bonds.len(), BondForce::default());
    let states = SphereStates {
        first: s.first,
        position: s.position,
        orientation: s.orientation,
        velocity: s.velocity,
        angular_velocity: s.angular_velocity,
    };
    let worst = bond_forces_here(bonds, &states, records);
    force.iter_mut().for_each(|f| *f = Vector3::zeros());
    torque.iter_mut().for_each(|t| *t = Vector3::zeros());
    for (b, r) in bonds.iter().zip(records.iter()) {
        let (i, j) = (b.i as usize - s.first, b.j as usize - s.first);
        force[i] -= r.force_j;
        force[j] += r.force_j;
        torque[i] += r.torque_i;
        torque[j] += r.torque_j;
    }
    worst
}

/// Kicks every sphere of `s` by `h` seconds of `load`, then drifts it `d` seconds (one sweep).
fn kick_and_drift(s: &mut RunState, load: (&[Vector3<f64>], &[Vector3<f64>]), h: f64, d: f64) {
    for k in 0..s.position.len() {
        kick(
            &mut s.velocity[k],
            &mut s.angular_velocity[k],
            s.frozen[k],
            (&load.0[k], &load.1[k]),
            (s.mass[k], s.inertia[k]),
            h,
        );
        drift(
            &mut s.position[k],
            &mut s.orientation[k],
            &s.velocity[k],
            &s.angular_velocity[k],
            d,
        );
    }
}

/// One run's part of a multi-rate step: the slow half kick of `half` seconds by `slow`, then
/// `substeps` steps of `h` under `bonds`; returns the largest |axial strain| the bonds saw.
///
/// The sub-steps are position Verlet (drift h/2, bond loads, kick h, drift h/2), whose two
/// half drifts between sub-steps merge into one: one bond evaluation per sub-step, none at the
/// step's start, and no bond load carried from one step to the next (a checkpoint holds
/// none).
pub(super) fn substep_run(
    mut s: RunState,
    slow: (&[Vector3<f64>], &[Vector3<f64>]),
    bonds: &[Bond],
    (half, h, substeps): (f64, f64, u32),
) -> f64 {
    SCRATCH.with_borrow_mut(|scratch| {
        let n = s.position.len();
        let RunScratch {
            records,
            force,
            torque,
        } = scratch;
        force.resize(n, Vector3::zeros());
        torque.resize(n, Vector3::zeros());
        kick_and_drift(&mut s, slow, half, 0.5 * h);
        let mut worst = f64::NEG_INFINITY;
        for step in 0..substeps {
            worst = worst.max(bond_loads(bonds, &s, records, force, torque));
            let d = if step + 1 == substeps { 0.5 * h } else { h };
            kick_and_drift(&mut s, (force, torque), h, d);
        }
        worst
    })
}

/// The first half of a multi-rate step for the staples of `runs` (disjoint sphere ranges of
/// whole staples with their bonds): each run's slow half kick of dt/2 and its bonds' `substeps`
/// sub-steps, in parallel over the runs; the largest bond strain goes into the world's.
pub(super) fn substep_runs(runs: &[GatherChunk], world: &mut World, dt: f64, substeps: u32) {
    let h = dt / substeps as f64;
    let World {
        particles: p,
        bonds,
        force,
        torque,
        max_bond_strain,
        ..
    } = world;
    let (mass, inertia, frozen) = (&p.mass, &p.inertia, &p.frozen);
    let (force, torque) = (&*force, &*torque);
    let state = (
        DisjointMut::new(&mut p.position),
        DisjointMut::new(&mut p.orientation),
        DisjointMut::new(&mut p.velocity),
        DisjointMut::new(&mut p.angular_velocity),
    );
    let worst = runs
        .par_iter()
        .map(|c| {
            let r = c.spheres[0] as usize..c.spheres[1] as usize;
            // SAFETY: the runs' sphere ranges are disjoint (consecutive runs of whole
            // staples, single staples, or the one run of every sphere), each taken once.
            let s = unsafe {
                RunState {
                    first: r.start,
                    position: state.0.range(r.clone()),
                    orientation: state.1.range(r.clone()),
                    velocity: state.2.range(r.clone()),
                    angular_velocity: state.3.range(r.clone()),
                    mass: &mass[r.clone()],
                    inertia: &inertia[r.clone()],
                    frozen: &frozen[r.clone()],
                }
            };
            let bonds = &bonds[c.bonds[0] as usize..c.bonds[1] as usize];
            let slow = (&force[r.clone()], &torque[r.clone()]);
            substep_run(s, slow, bonds, (0.5 * dt, h, substeps))
        })
        .reduce(|| f64::NEG_INFINITY, f64::max);
    *max_bond_strain = max_bond_strain.max(worst);
}

impl Stepper {
    /// One multi-rate step of flexible staples ([`crate::multi_rate`]).
    pub(super) fn step_multi_rate(&mut self, world: &mut World) {
        if !world.forces_current {
            self.compute_forces(world);
        }
        let dt = world.dt;
        let substeps = world.model.params.bond_substeps;
        let whole = [GatherChunk {
            spheres: [0, world.particles.len() as u32],
            bonds: [0, world.bonds.len() as u32],
        }];
        let runs = self.gather_chunks.as_deref().unwrap_or(&whole);
        let mean_motion = world.model.params.multi_rate_mean_contacts;
        if mean_motion {
            self.step_start.0.clone_from(&world.particles.position);
            self.step_start.1.clone_from(&world.particles.orientation);
        }
        substep_runs(runs, world, dt, substeps);
        let p = &world.particles;
        if mean_motion {
            mean_motion_over(&self.step_start, p, dt, &[], &mut self.contact_motion);
            self.contact_motion_ready = true;
        }
        world.time += dt;
        world.step += 1;
        self.lap(Phase::Bonds);
        self.evaluate_spheres(world, Some(0.5 * dt));
    }
}

/// Each sphere's mean velocity and spin over a step of `dt` seconds from `start` (positions,
/// orientations) to the present state of `p`, into `out`: what its contacts' dashpots and
/// tangential springs should see when the bonds have made it oscillate within the step, where
/// the velocity at the step's end would alias those oscillations into the friction history.
/// Spheres of staples whose entry in `flexible` is false (none when it is empty) keep their
/// velocity and spin: a rigid staple's spheres do not oscillate.
pub(super) fn mean_motion_over(
    start: &(Vec<Vector3<f64>>, Vec<nalgebra::UnitQuaternion<f64>>),
    p: &crate::world::Particles,
    dt: f64,
    flexible: &[bool],
    out: &mut (Vec<Vector3<f64>>, Vec<Vector3<f64>>),
) {
    out.0.resize(p.len(), Vector3::zeros());
    out.1.resize(p.len(), Vector3::zeros());
    let oscillates = |i: usize| flexible.is_empty() || flexible[p.staple[i] as usize];
    out.0
        .par_iter_mut()
        .zip(out.1.par_iter_mut())
        .enumerate()
        .with_min_len(crate::parallel::MIN_LEN)
        .for_each(|(i, (v, w))| {
            if oscillates(i) {
                *v = (p.position[i] - start.0[i]) / dt;
                *w = (p.orientation[i] * start.1[i].inverse()).scaled_axis() / dt;
            } else {
                *v = p.velocity[i];
                *w = p.angular_velocity[i];
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_motion_of_a_steady_sphere_is_its_velocity_and_spin() {
        let mut p = crate::world::Particles::default();
        let (v, w, dt) = (
            Vector3::new(0.3, -0.1, 0.02),
            Vector3::new(40.0, -5.0, 12.0),
            2.7e-6,
        );
        let x0 = Vector3::new(1e-2, 2e-2, 3e-2);
        let q0 = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(0.4, 0.1, -0.7));
        p.position.push(x0 + v * dt);
        p.orientation
            .push(nalgebra::UnitQuaternion::from_scaled_axis(w * dt) * q0);
        let mut out = (Vec::new(), Vec::new());
        mean_motion_over(&(vec![x0], vec![q0]), &p, dt, &[], &mut out);
        let (mv, mw) = out;
        assert!((mv[0] - v).norm() < 1e-9 * v.norm(), "{:?}", mv[0]);
        assert!((mw[0] - w).norm() < 1e-9 * w.norm(), "{:?}", mw[0]);
    }
}
