//! The segment contact path of rigid staples: forces that cost per contact, not per sphere.
//!
//! The sphere path places all spheres of every body each step, searches their pairs in a cell
//! list and sums each sphere's loads before summing them per body. Here the bodies stay the
//! state: a broad phase over the staples' straight segments ([`SegmentTable`]) lists the
//! segment pairs within reach (rebuilt only when the bodies have moved past a wide margin),
//! the sphere pairs are listed from those segment pairs alone
//! ([`crate::rigid::segments::near_interval`] picks the spheres along each segment that can
//! take part), each step places only the spheres the list names, boundaries are tried only by
//! the spheres of segments that reach them, and each body's load is summed straight from its
//! contacts, with gravity and drag in closed form. All spheres are placed, and their loads
//! gathered, only when a checkpoint, the watch or a caller reads them
//! (`Stepper::gather_rigid_spheres`).
//!
//! The sphere-pair list is the sphere path's, pair for pair (both list every pair of spheres of
//! different staples within r_i + r_j + skin, the spheres placed with the same arithmetic), so
//! contact histories, checkpoints and every per-sphere force agree bit for bit; a body's load
//! is the same sum in another order, so it agrees to round-off.

use super::walls::WallOut;
use super::{Phase, Stepper};
use crate::neighbor::{BodyReference, body_moves, top_two};
use crate::rigid::segments::SegmentTable;
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::Vector3;
use rayon::prelude::*;

mod lists;
mod loads;

/// The segment list's margin beyond the sphere list's skin, in skins: the segment pairs are
/// listed within capsule radii + (1 + this)·skin, so the list serves every sphere-list rebuild
/// until the bodies have moved that much more.
pub const SEGMENT_MARGIN_SKINS: f64 = 3.0;

/// Which force evaluation rigid staples use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum RigidPath {
    /// Segment broad phase, loads summed from contacts (this module).
    #[default]
    Segments,
    /// Every sphere placed and gathered each step (the path flexible staples use).
    Spheres,
}

/// [`RigidPath::Segments`] as 0, [`RigidPath::Spheres`] as 1: what [`Stepper::new`] takes.
static DEFAULT_PATH: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Sets the path every [`Stepper::new`] after this takes, process-wide (the seed study's
/// `--knob rigid-path`; a run's stages make their own steppers).
pub fn set_default_rigid_path(path: RigidPath) {
    let code = match path {
        RigidPath::Segments => 0,
        RigidPath::Spheres => 1,
    };
    DEFAULT_PATH.store(code, std::sync::atomic::Ordering::Relaxed);
}

/// The path [`Stepper::new`] takes.
pub fn default_rigid_path() -> RigidPath {
    match DEFAULT_PATH.load(std::sync::atomic::Ordering::Relaxed) {
        0 => RigidPath::Segments,
        _ => RigidPath::Spheres,
    }
}

/// One sphere's boundary contacts at the last evaluation.
#[derive(Debug, Clone, Copy)]
pub(super) struct WallRecord {
    out: WallOut,
    count: u8,
    force: Vector3<f64>,
    torque: Vector3<f64>,
}

impl Default for WallRecord {
    fn default() -> Self {
        WallRecord {
            out: [(WallSlot::EMPTY, Vector3::zeros()); WALL_SLOTS],
            count: 0,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }
}

/// Scratch of the segment path; holds no physical state.
#[derive(Debug, Default)]
pub struct SegmentPath {
    table: SegmentTable,
    /// Bodies and spheres the table was made for.
    table_for: (usize, usize),
    /// Segment pairs (first < second, different bodies) within reach at the last segment
    /// build, CSR by first segment.
    pair_first: Vec<u32>,
    pair_partner: Vec<u32>,
    /// The bodies at the last segment build.
    reference: Vec<BodyReference>,
    built: bool,
    /// The bodies at the last sphere-list build.
    list_reference: Vec<BodyReference>,
    list_built: bool,
    /// Per body: how far it had moved between the segment build and the sphere-list build, m.
    since_segments: Vec<f64>,
    /// Per body: how far it has moved since the sphere-list build, m (scratch).
    moves: Vec<f64>,
    /// Body pairs (first < second) with a segment pair in the segment list.
    body_pairs: Vec<[u32; 2]>,
    /// Sphere centres placed for a sphere-list rebuild.
    centres: Vec<Vector3<f64>>,
    /// Per segment: its end points at the last build or evaluation, m.
    ends: Vec<[Vector3<f64>; 2]>,
    /// Per segment: a bit per boundary in reach now, and at the last evaluation.
    reach: Vec<u64>,
    reach_before: Vec<u64>,
    /// Per sphere: its boundary contacts at the last evaluation.
    walls: Vec<WallRecord>,
    /// The spheres of the listed pairs, ascending: the only ones placed each step.
    active: Vec<u32>,
    /// Per sphere: its place in `active` (scratch of building it).
    active_of: Vec<u32>,
    /// Per listed pair: its two spheres' places in `active`.
    pair_active: Vec<[u32; 2]>,
    /// Per listed pair: the square of its radii's sum, m² (below it the spheres touch).
    pair_reach2: Vec<f64>,
    /// Centres of the `active` spheres this step, m.
    active_centre: Vec<Vector3<f64>>,
    /// Per listed pair: the torques about the two bodies' centres of mass, N·m.
    body_torque: Vec<[Vector3<f64>; 2]>,
    /// Per body: whether any of its spheres carries an external load.
    external: Vec<bool>,
    /// Per body: velocity and angular velocity at the last evaluation (kept only under drag,
    /// whose sphere terms [`Stepper::gather_rigid_spheres`] sums at those velocities).
    eval_motion: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The skin the lists were built with, m.
    built_skin: f64,
    /// Body loads of the evaluation (swapped into the bodies).
    loads: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Segment-list builds so far.
    pub segment_builds: u64,
}

/// The segment list's margin beyond the skin `skin`, m.
pub(super) fn margin_of(skin: f64) -> f64 {
    SEGMENT_MARGIN_SKINS * skin
}

impl SegmentPath {
    /// Whether the lists must be rebuilt before this evaluation: `None` when both still hold
    /// every pair they must, `Some(true)` when the segment list must be rebuilt too.
    ///
    /// A sphere pair not in the sphere list was at least its cutoff apart when the list was
    /// built, so it can touch only after its two bodies have moved, relative to each other,
    /// more than the skin; only bodies with a segment pair in the segment list can hold such
    /// a pair, unless two bodies have moved more than skin + margin since the segment list
    /// was built (then their segments may have come within reach). So the test is the worst
    /// listed body pair against the skin, and the two largest moves since the segment build
    /// against skin + margin, each move bounded as in [`crate::neighbor`]; a few fast
    /// staples far from the others no longer rebuild the list for everyone.
    ///
    /// A sphere list rebuilt from the segment list holds every pair within its cutoff only
    /// while the two largest moves since the segment build add up to at most the margin, so
    /// past that a rebuild of the sphere list rebuilds the segment list first.
    fn stale(&mut self, bodies: &crate::rigid::RigidBodies, skin: f64) -> Option<bool> {
        if !self.built || self.built_skin != skin || self.reference.len() != bodies.len() {
            return Some(true);
        }
        if !self.list_built || self.list_reference.len() != bodies.len() {
            return Some(true);
        }
        body_moves(&self.list_reference, bodies, &mut self.moves);
        let (moves, since) = (&self.moves, &self.since_segments);
        // Maxima are exact whatever the split: the same answer for any thread count.
        let (first, second) = (0..moves.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|k| (since[k] + moves[k], 0.0))
            .reduce(|| (0.0, 0.0), top_two);
        let since_build = first + second + 1e-12;
        if since_build > skin + margin_of(skin) {
            return Some(true);
        }
        let worst = self
            .body_pairs
            .par_iter()
            .with_min_len(1024)
            .map(|&[a, b]| moves[a as usize] + moves[b as usize])
            .reduce(|| 0.0, f64::max);
        (worst + 1e-12 > skin).then_some(since_build > margin_of(skin))
    }

    /// Forgets the table, both lists and the boundary bookkeeping: the world changed under
    /// the stepper (steps on the sphere path, new bodies).
    pub(super) fn invalidate(&mut self) {
        self.table_for = (usize::MAX, usize::MAX);
        self.built = false;
        self.list_built = false;
        self.reach.clear();
        self.reach_before.clear();
        self.walls.clear();
    }

    /// Segment pairs in the list.
    pub fn listed_pairs(&self) -> usize {
        self.pair_partner.len()
    }

    /// Marks which bodies carry external loads (they are summed from their spheres; the
    /// others skip them). Call when externals may have changed (the stepper does, per run).
    pub(super) fn note_externals(&mut self, world: &World) {
        let p = &world.particles;
        let zero = Vector3::zeros();
        self.external.clear();
        self.external.extend((0..world.staples.len()).map(|k| {
            world
                .staples
                .spheres(k)
                .any(|i| p.external_force[i] != zero || p.external_torque[i] != zero)
        }));
    }
}

impl Stepper {
    /// One force evaluation of rigid staples by the segment path: contact histories advance
    /// one step, the bodies' loads are set (`world.rigid.loads`), boundary reactions summed.
    /// The spheres' own state and loads are left as they were until
    /// [`Stepper::gather_rigid_spheres`].
    pub(super) fn evaluate_segments(&mut self, world: &mut World) {
        let bodies = world.rigid.as_ref().expect("rigid world");
        if bodies.bounds.len() != bodies.len() {
            world
                .rigid
                .as_mut()
                .expect("rigid world")
                .set_bounds(&world.staples, &world.particles.radius);
        }
        let bodies = world.rigid.as_ref().expect("rigid world");
        let n = world.particles.len();
        let seg = &mut self.segments;
        if seg.table_for != (bodies.len(), n) {
            seg.invalidate();
            seg.table = SegmentTable::new(bodies, &world.staples, &world.particles.radius);
            seg.table_for = (bodies.len(), n);
        }
        if seg.external.len() != bodies.len() {
            seg.note_externals(world);
        }
        bodies.frames(&mut self.body_frames);
        seg.eval_motion.clear();
        if world.drag != 0.0 {
            let frames = &self.body_frames;
            seg.eval_motion
                .extend((0..bodies.len()).map(|k| (bodies.velocity[k], frames[k].1)));
        }
        if let Some(segments_stale) = seg.stale(bodies, world.skin) {
            self.rebuild_segment_lists(world, segments_stale);
        }
        self.lap(Phase::Neighbors);
        self.segment_pairs(world);
        self.lap(Phase::Pairs);
        self.segment_body_loads(world);
        self.lap(Phase::BodyLoads);
        world.forces_current = true;
    }
}
