//! The stepper: velocity Verlet over a [`World`], owning only scratch memory.
//!
//! One step (kick–drift–kick): v += F/m·dt/2, ω += τ/I·dt/2; x += v·dt, q ← exp(ω·dt)·q; t += dt;
//! forces at the new positions; v += F/m·dt/2, ω += τ/I·dt/2. The orientation update is exact for
//! a constant world-frame ω (spheres have isotropic inertia, so ω̇ = τ/I has no gyroscopic term).
//!
//! Forces take one of two paths. The sphere path (`spheres.rs`) runs three parallel passes that
//! each write their own outputs: bonds → one record per bond (four bonds at a time, see
//! [`crate::bond::lanes`]), sphere pairs → one record per listed pair, then one gather per
//! sphere that sums gravity, external load, its bonds, its pairs (as first sphere, then as
//! second, each ascending) and its boundaries in that fixed order. Where the bonds are laid out
//! staple by staple (always, for staples built here) the bond pass is folded into the gather,
//! chunk by chunk (`gather.rs`), and a flexible step makes one sweep over the spheres besides
//! the force passes: the opening kick with the drift (the closing kick ends the gather).
//! Rigid staples take the segment path (`segments/`) unless told otherwise: the same pair
//! records, summed per body. Sums never depend on the thread count.

use crate::bond::BondForce;
use crate::neighbor::NeighborList;
use crate::rigid::SphereUpdate;
use crate::watch::{Failure, Watch};
use crate::world::World;

mod adaptive;
mod gather;
mod phases;
mod segments;
mod spheres;
mod substeps;
mod verlet;
mod walls;
use nalgebra::Vector3;
pub use phases::{Phase, PhaseClock};
pub use segments::{
    RigidPath, SEGMENT_MARGIN_SKINS, SegmentPath, default_rigid_path, set_default_rigid_path,
};
use verlet::kick_and_drift;
use walls::WallOut;

#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    force_i: Vector3<f64>,
    torque_i: Vector3<f64>,
    torque_j: Vector3<f64>,
}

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
    /// Runs of whole staples whose bonds the gather evaluates itself (`None`: the bonds are
    /// not laid out staple by staple, and take a pass of their own).
    gather_chunks: Option<Vec<gather::GatherChunk>>,
    wall_out: Vec<WallOut>,
    /// Entries of `wall_out` in use per sphere (the reduction reads only those).
    wall_count: Vec<u8>,
    wall_partial: Vec<Vector3<f64>>,
    bonds_seen: usize,
    /// Staple count (+1) the bond index and chunks were made for.
    staples_seen: usize,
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
    /// The step whose forces the rigid bodies' loads sum (the next step's first half kick
    /// reuses them).
    body_loads_step: Option<u64>,
    /// How rigid staples' forces are evaluated.
    rigid_path: RigidPath,
    /// Scratch of the segment path.
    pub segments: SegmentPath,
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
    /// Wall time per phase, when set (`tangle bench speed --phases`).
    pub clock: Option<PhaseClock>,
    /// Per sphere its mean velocity and spin over the multi-rate step just taken, for the
    /// contacts of the evaluation that ends it (valid while `contact_motion_ready`, which that
    /// evaluation clears; the buffers are kept, so no step allocates).
    contact_motion: (Vec<Vector3<f64>>, Vec<Vector3<f64>>),
    /// `contact_motion` holds this step's mean motion.
    contact_motion_ready: bool,
    /// Positions and orientations at the start of a multi-rate step (scratch).
    step_start: (Vec<Vector3<f64>>, Vec<nalgebra::UnitQuaternion<f64>>),
    /// Adaptive staples: each staple's spheres and bonds as one run.
    staple_runs: Vec<gather::GatherChunk>,
    /// Adaptive staples: the runs of the flexible ones this step (scratch).
    flexible_runs: Vec<gather::GatherChunk>,
    /// Adaptive staples: the step whose sphere loads the bodies' loads sum.
    adaptive_loads_step: Option<u64>,
}

impl Stepper {
    /// Scratch sized for `world`; rigid staples take the process's default path (the
    /// segment path unless [`set_default_rigid_path`] said otherwise).
    pub fn new(world: &World) -> Self {
        Self::with_rigid_path(world, default_rigid_path())
    }

    /// Scratch sized for `world`, rigid staples evaluated by `path` (the two agree to
    /// round-off; [`RigidPath::Spheres`] is the reference the segment path is tested and
    /// timed against).
    pub fn with_rigid_path(world: &World, path: RigidPath) -> Self {
        let mut s = Self {
            watch: Watch::for_world(world),
            rigid_path: path,
            ..Self::default()
        };
        s.index_bonds(world);
        s
    }

    /// The path rigid staples' forces take.
    pub fn rigid_path(&self) -> RigidPath {
        self.rigid_path
    }

    /// True when the segment path evaluates `world`'s forces.
    fn on_segments(&self, world: &World) -> bool {
        self.rigid_path == RigidPath::Segments && world.rigid.is_some()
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
        // Flexible staples' bond strains from the positions (the records of the chunked
        // gather do not outlive their chunk); rigid staples evaluate no bonds.
        let x = &world.particles.position;
        let bonds = if world.rigid.is_none() {
            &world.bonds[..]
        } else {
            &[]
        };
        let strains = bonds.iter().map(|b| b.axial_strain(x));
        self.failure = self.watch.check(world, strains);
        self.lap(Phase::Watch);
    }

    /// Books the time since the last phase to `phase` when the clock runs.
    fn lap(&mut self, phase: Phase) {
        if let Some(c) = &mut self.clock {
            c.lap(phase);
        }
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
        self.gather_chunks = gather::gather_chunks(
            &world.staples.first_sphere,
            n,
            &world.bonds,
            &self.bond_first,
            &self.bond_entry,
        );
        self.bond_out.clear();
        if self.gather_chunks.is_none() {
            self.bond_out
                .resize(world.bonds.len(), BondForce::default());
        }
        self.bonds_seen = world.bonds.len();
        self.staples_seen = world.staples.first_sphere.len();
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
        if let Some(c) = &mut self.clock {
            c.mark();
        }
        if self.on_segments(world) {
            self.segments.note_externals(world);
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
        if self.on_segments(world) {
            self.segments.note_externals(world);
        }
        self.advance(world, true);
    }

    /// One step; rigid staples leave their spheres' velocities and orientations as the force
    /// evaluation needed them unless `sync` (nothing inside a run reads them before the next
    /// drift places them again, and [`Stepper::sync_rigid_spheres`] catches up before anyone
    /// looks: the bits are those of placing them every step).
    fn advance(&mut self, world: &mut World, sync: bool) {
        if world.adaptive.is_some() {
            self.step_adaptive(world);
            if sync {
                self.sync_rigid_spheres(world);
            }
        } else if world.rigid.is_some() {
            self.step_rigid(world);
            if sync {
                self.sync_rigid_spheres(world);
            }
        } else if world.is_multi_rate() {
            self.step_multi_rate(world);
        } else {
            if !world.forces_current {
                self.compute_forces(world);
            }
            // Kick–drift in one pass, and the closing kick inside the force gather: the
            // arithmetic of separate passes, with two fewer sweeps over the spheres.
            let dt = world.dt;
            kick_and_drift(world, 0.5 * dt, dt);
            world.time += dt;
            world.step += 1;
            self.lap(Phase::Motion);
            self.evaluate_spheres(world, Some(0.5 * dt));
        }
        self.add_boundary_impulse(world);
        self.lap(Phase::Reactions);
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

    /// One velocity Verlet step of rigid staples: the bodies are kicked and drifted, and (on
    /// the sphere path) their spheres placed from them before each force evaluation.
    fn step_rigid(&mut self, world: &mut World) {
        let segments = self.on_segments(world);
        if !world.forces_current {
            self.compute_forces(world);
            self.body_loads_step = Some(world.step);
        }
        let dt = world.dt;
        let bodies = world.rigid.as_ref().expect("rigid world");
        let stored = bodies.loads.len() == bodies.len();
        if self.body_loads_step != Some(world.step) || !stored {
            // A resumed or new stepper: the stored loads are those of this state's evaluation;
            // states stored before bodies kept them sum them from the spheres.
            if !stored {
                self.sum_body_loads(world);
            }
            self.body_loads_step = Some(world.step);
        }
        let bodies = world.rigid.as_mut().expect("rigid world");
        bodies.kick(0.5 * dt);
        bodies.drift(dt);
        if !segments {
            bodies.place_spheres_with(
                &mut world.particles,
                SphereUpdate::ForForces,
                &mut self.body_frames,
            );
        }
        world.time += dt;
        world.step += 1;
        self.lap(Phase::Motion);
        if segments {
            self.evaluate_segments(world);
        } else {
            self.compute_forces(world);
        }
        self.body_loads_step = Some(world.step);
        let bodies = world.rigid.as_mut().expect("rigid world");
        bodies.kick(0.5 * dt);
        self.spheres_behind = true;
        self.lap(Phase::Motion);
    }

    /// Places rigid staples' spheres fully from their bodies if a step left them behind (and,
    /// on the segment path, sums their loads).
    fn sync_rigid_spheres(&mut self, world: &mut World) {
        if self.spheres_behind && world.adaptive.is_some() {
            self.sync_adaptive_spheres(world);
        } else if self.spheres_behind && world.rigid.is_some() {
            if self.on_segments(world) {
                self.gather_rigid_spheres(world);
            } else {
                let bodies = world.rigid.as_ref().expect("rigid world");
                bodies.place_spheres_with(
                    &mut world.particles,
                    SphereUpdate::Full,
                    &mut self.body_frames,
                );
                self.lap(Phase::Motion);
            }
        }
        self.spheres_behind = false;
    }

    /// Sums the sphere loads of the current evaluation into the bodies' loads.
    fn sum_body_loads(&mut self, world: &mut World) {
        let World {
            staples,
            particles,
            force,
            torque,
            rigid,
            ..
        } = world;
        let bodies = rigid.as_mut().expect("rigid world");
        let mut loads = std::mem::take(&mut bodies.loads);
        bodies.loads(staples, particles, force, torque, &mut loads);
        bodies.loads = loads;
        self.lap(Phase::BodyLoads);
    }
}
