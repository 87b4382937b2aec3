//! The segment contact path of rigid staples: forces that cost per contact, not per sphere.
//!
//! The sphere path places all spheres of every body each step, searches their pairs in a cell
//! list and sums each sphere's loads before summing them per body. Here the bodies stay the
//! state: a broad phase over the staples' straight segments ([`SegmentTable`]) lists the
//! segment pairs within reach (rebuilt only when the bodies have moved past a wide margin),
//! the sphere pairs are listed from those segment pairs alone ([`near_interval`] picks the
//! spheres along each segment that can take part), each listed pair places its two spheres
//! from their bodies as it is evaluated, boundaries are tried only by the spheres of segments
//! that reach them, and each body's load is summed straight from its contacts, with gravity
//! and drag in closed form. The spheres are placed, and their loads gathered, only when a
//! checkpoint, the watch or a caller reads them ([`SegmentPath::gather_spheres`]).
//!
//! The sphere-pair list is the sphere path's, pair for pair (both list every pair of spheres of
//! different staples within r_i + r_j + skin, the spheres placed with the same arithmetic), so
//! contact histories, checkpoints and every per-sphere force agree bit for bit; a body's load
//! is the same sum in another order, so it agrees to round-off.

use super::walls::{SphereMotion, WallOut, boundary_forces};
use super::{PairOut, Phase, Stepper};
use crate::contact::{ContactKinematics, PairEffective};
use crate::neighbor::{BodyReference, body_moves, body_references, top_two};
use crate::parallel::{MIN_LEN, map_segments_mut2};
use crate::rigid::segments::{SegmentTable, near_interval, segment_distance2};
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::Vector3;
use rayon::prelude::*;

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
    /// Centres of the `active` spheres this step, m.
    active_centre: Vec<Vector3<f64>>,
    /// Per listed pair: the torques about the two bodies' centres of mass, N·m.
    body_torque: Vec<[Vector3<f64>; 2]>,
    /// Per body: whether any of its spheres carries an external load.
    external: Vec<bool>,
    /// Body loads of the evaluation (swapped into the bodies).
    loads: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Segment-list builds so far.
    pub segment_builds: u64,
}

/// The segment list's margin beyond the skin `skin`, m.
fn margin_of(skin: f64) -> f64 {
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
    fn stale(&mut self, bodies: &crate::rigid::RigidBodies, skin: f64) -> Option<bool> {
        if !self.built || !self.list_built || self.list_reference.len() != bodies.len() {
            return Some(!self.built || self.reference.len() != bodies.len());
        }
        body_moves(&self.list_reference, bodies, &mut self.moves);
        let (moves, since) = (&self.moves, &self.since_segments);
        // Maxima are exact whatever the split: the same answer for any thread count.
        let (first, second) = (0..moves.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|k| (since[k] + moves[k], 0.0))
            .reduce(|| (0.0, 0.0), top_two);
        if first + second + 1e-12 > skin + margin_of(skin) {
            return Some(true);
        }
        let worst = self
            .body_pairs
            .par_iter()
            .with_min_len(1024)
            .map(|&[a, b]| moves[a as usize] + moves[b as usize])
            .reduce(|| 0.0, f64::max);
        (worst + 1e-12 > skin).then_some(false)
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
            seg.table = SegmentTable::new(bodies, &world.staples, &world.particles.radius);
            seg.table_for = (bodies.len(), n);
            seg.built = false;
            seg.list_built = false;
            seg.reach_before.clear();
            seg.reach.clear();
            seg.walls.clear();
        }
        if seg.external.len() != bodies.len() {
            seg.note_externals(world);
        }
        bodies.frames(&mut self.body_frames);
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

    /// Rebuilds the sphere-pair list from the segment list (first the segment list, when
    /// `segments_stale`).
    fn rebuild_segment_lists(&mut self, world: &mut World, segments_stale: bool) {
        let bodies = world.rigid.as_ref().expect("rigid world");
        let p = &world.particles;
        let skin = world.skin;
        let margin = margin_of(skin);
        let seg = &mut self.segments;
        // Centres with the arithmetic of placing them, so the list is the sphere path's.
        let frames = &self.body_frames;
        p.staple
            .par_iter()
            .zip(&bodies.offset)
            .with_min_len(MIN_LEN)
            .map(|(&k, o)| bodies.position[k as usize] + frames[k as usize].0 * o)
            .collect_into_vec(&mut seg.centres);
        if segments_stale || !seg.built {
            seg.build_segment_pairs(skin + margin);
            body_references(bodies, &mut seg.reference);
            seg.built = true;
            seg.segment_builds += 1;
            seg.since_segments.clear();
            seg.since_segments.resize(bodies.len(), 0.0);
        } else {
            body_moves(&seg.reference, bodies, &mut seg.since_segments);
        }
        body_references(bodies, &mut seg.list_reference);
        seg.list_built = true;
        let placed = std::mem::take(&mut self.segments.centres);
        let seg = &self.segments;
        let (table, centres) = (&seg.table, &placed);
        let radius = &p.radius;
        let (pair_first, pair_partner) = (&seg.pair_first, &seg.pair_partner);
        let first_sphere = &world.staples.first_sphere;
        let list = |buffers: &mut Vec<Vec<u32>>, counts: &mut [u32]| {
            let per_body: Vec<Vec<(u32, u32)>> = (0..bodies.len())
                .into_par_iter()
                .with_min_len(16)
                .map(|k| {
                    let mut found = Vec::new();
                    let mut along_a = Vec::new();
                    let mut along_b = Vec::new();
                    for a in table.first[k] as usize..table.first[k + 1] as usize {
                        for &b in &pair_partner[pair_first[a] as usize..pair_first[a + 1] as usize]
                        {
                            let b = b as usize;
                            let c = table.radius[a] + table.radius[b] + skin;
                            let [a0, a1] = table.ends[a].map(|i| centres[i as usize]);
                            let [b0, b1] = table.ends[b].map(|i| centres[i as usize]);
                            if segment_distance2(&a0, &a1, &b0, &b1) >= c * c {
                                continue;
                            }
                            candidates(table, centres, a, b, c, &mut along_a);
                            if along_a.is_empty() {
                                continue;
                            }
                            candidates(table, centres, b, a, c, &mut along_b);
                            for &i in &along_a {
                                let xi = centres[i as usize];
                                for &j in &along_b {
                                    let cut = radius[i as usize] + radius[j as usize] + skin;
                                    if (centres[j as usize] - xi).norm_squared() < cut * cut {
                                        found.push((i, j));
                                    }
                                }
                            }
                        }
                    }
                    // A corner sphere ends two segments, so a pair can be found twice.
                    found.sort_unstable();
                    found.dedup();
                    found
                })
                .collect();
            buffers.resize_with(per_body.len().max(buffers.len()), Vec::new);
            for (k, pairs) in per_body.iter().enumerate() {
                let buffer = &mut buffers[k];
                buffer.clear();
                buffer.extend(pairs.iter().map(|&(_, j)| j));
                let base = first_sphere[k] as usize;
                for &(i, _) in pairs {
                    counts[i as usize] += 1;
                }
                debug_assert!(pairs.iter().all(|&(i, _)| i as usize >= base));
            }
            per_body.len()
        };
        self.neighbors
            .rebuild_listed(centres, &mut world.contacts, bodies, list);
        self.segments.centres = placed;
        // The spheres the list names, each once, in ascending order.
        let seg = &mut self.segments;
        let (first_of, partner) = (&self.neighbors.pair_first, &world.contacts.partner);
        seg.active_of.clear();
        seg.active_of.resize(p.len(), u32::MAX);
        for (&i, &j) in first_of.iter().zip(partner) {
            seg.active_of[i as usize] = 0;
            seg.active_of[j as usize] = 0;
        }
        seg.active.clear();
        for (i, slot) in seg.active_of.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = seg.active.len() as u32;
                seg.active.push(i as u32);
            }
        }
        let active_of = &seg.active_of;
        seg.pair_active.clear();
        seg.pair_active.extend(
            first_of
                .iter()
                .zip(partner)
                .map(|(&i, &j)| [active_of[i as usize], active_of[j as usize]]),
        );
    }

    /// Pass 1 of the segment path: every listed sphere pair, its spheres placed from their
    /// bodies (the sphere path's pass, bit for bit), plus each contact's torque about the two
    /// bodies' centres.
    fn segment_pairs(&mut self, world: &mut World) {
        let World {
            model,
            particles: p,
            contacts,
            dt,
            rigid,
            ..
        } = world;
        let bodies = rigid.as_ref().expect("rigid world");
        let dt = *dt;
        let law = model.contact_law;
        let mat = model.material;
        let pair_moduli = PairEffective::sphere_sphere(&mat, 1.0, 1.0, &mat, 1.0, 1.0);
        let n_pairs = contacts.len();
        self.pair_out.resize(n_pairs, PairOut::default());
        self.pair_touching.resize(n_pairs, false);
        self.segments
            .body_torque
            .resize(n_pairs, [Vector3::zeros(); 2]);
        let pair_first = &self.neighbors.pair_first;
        let frames = &self.body_frames;
        let (staple, offset) = (&p.staple, &bodies.offset);
        // Only the spheres the list names are placed, with the arithmetic of placing them all.
        let seg = &mut self.segments;
        seg.active
            .par_iter()
            .with_min_len(MIN_LEN)
            .map(|&i| {
                let k = staple[i as usize] as usize;
                bodies.position[k] + frames[k].0 * offset[i as usize]
            })
            .collect_into_vec(&mut seg.active_centre);
        let (centre, pair_active) = (&seg.active_centre, &seg.pair_active);
        contacts
            .partner
            .par_iter()
            .zip(contacts.shear.par_iter_mut())
            .zip(self.pair_out.par_iter_mut())
            .zip(self.pair_touching.par_iter_mut())
            .zip(seg.body_torque.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(k, ((((&j, shear), out), touching), body_torque))| {
                let i = pair_first[k] as usize;
                let j = j as usize;
                let [ai, aj] = pair_active[k];
                let d = centre[ai as usize] - centre[aj as usize];
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let reach = ri + rj;
                let dist2 = d.norm_squared();
                if dist2 >= reach * reach {
                    if *shear != Vector3::zeros() {
                        *shear = Vector3::zeros();
                    }
                    *touching = false;
                    return;
                }
                let (bi, bj) = (staple[i] as usize, staple[j] as usize);
                let (fi, fj) = (&frames[bi], &frames[bj]);
                let arm_i = fi.0 * offset[i];
                let arm_j = fj.0 * offset[j];
                let vi = bodies.velocity[bi] + fi.1.cross(&arm_i);
                let vj = bodies.velocity[bj] + fj.1.cross(&arm_j);
                let dist = dist2.sqrt();
                let n = d / dist;
                let overlap = reach - dist;
                let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
                let v_rel = vi - vj - (ai * fi.1 + aj * fj.1).cross(&n);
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
                let (torque_i, torque_j) = (-ai * arm, -aj * arm);
                *out = PairOut {
                    force_i: c.force,
                    torque_i,
                    torque_j,
                };
                *body_torque = [
                    arm_i.cross(&c.force) + torque_i,
                    arm_j.cross(&(-c.force)) + torque_j,
                ];
                *touching = true;
            });
    }

    /// Pass 2 of the segment path: per body, gravity and drag in closed form, external loads,
    /// its contacts (outgoing pairs, then incoming, each ascending) and its boundary contacts
    /// (only the spheres of segments that reach a boundary); then the boundary reactions.
    fn segment_body_loads(&mut self, world: &mut World) {
        let t = world.time;
        let dt = world.dt;
        let World {
            model,
            particles: p,
            staples,
            boundaries,
            contacts,
            wall_contacts,
            boundary_force,
            drag,
            rigid,
            ..
        } = world;
        let bodies = rigid.as_mut().expect("rigid world");
        let drag = *drag;
        let law = model.contact_law;
        let mat = model.material;
        let gravity = model.gravity;
        let wall_moduli = PairEffective::sphere_wall(&mat, 1.0, 1.0, &mat);
        let boundaries = &*boundaries;
        self.boundary_motion.clear();
        self.boundary_motion.extend(
            boundaries
                .iter()
                .map(|b| (b.motion.offset(t), b.velocity(t))),
        );
        let motion = &self.boundary_motion;
        let frames = &self.body_frames;
        let seg = &mut self.segments;
        let table = &seg.table;
        let m = table.len();
        // Which boundaries each segment's capsule reaches (a new path looks at all once, to
        // clear history it knows nothing of).
        std::mem::swap(&mut seg.reach, &mut seg.reach_before);
        seg.reach_before.resize(m, u64::MAX);
        seg.ends.resize(m, [Vector3::zeros(); 2]);
        let (positions, offsets) = (&bodies.position, &bodies.offset);
        (0..m)
            .into_par_iter()
            .with_min_len(64)
            .map(|s| {
                let k = table.body[s] as usize;
                let [a, b] =
                    table.ends[s].map(|e| positions[k] + frames[k].0 * offsets[e as usize]);
                if boundaries.len() > 64 {
                    return u64::MAX;
                }
                // 1 nm against the round-off of placing the spheres.
                let r = table.radius[s] + 1e-9;
                let mut mask = 0u64;
                for (i, wall) in boundaries.iter().enumerate() {
                    if wall.active && wall.capsule_may_touch(&motion[i].0, t, &a, &b, r) {
                        mask |= 1 << i;
                    }
                }
                mask
            })
            .collect_into_vec(&mut seg.reach);
        seg.walls.resize(p.len(), WallRecord::default());
        let (reach, reach_before) = (&seg.reach, &seg.reach_before);
        let external = &seg.external;
        let (pair_out, pair_touching, body_torque) =
            (&self.pair_out, &self.pair_touching, &seg.body_torque);
        let (incoming_first, incoming_pair) = (
            &self.neighbors.incoming_first,
            &self.neighbors.incoming_pair,
        );
        let first = &contacts.first;
        let (mass, velocity, momentum) = (&bodies.mass, &bodies.velocity, &bodies.angular_momentum);
        map_segments_mut2(
            wall_contacts,
            &mut seg.walls,
            &staples.first_sphere,
            16,
            &mut seg.loads,
            |k, slots, records| {
                let spheres = staples.spheres(k);
                let s0 = spheres.start;
                let (x_k, (rot, omega)) = (positions[k], &frames[k]);
                // Σ m_i (g − c·v_i) = M (g − c·V); about the centre of mass Σ m_i o_i = 0, so
                // gravity has no torque and drag's is −c·L.
                let mut f = mass[k] * (gravity - drag * velocity[k]);
                let mut tq = -drag * momentum[k];
                if external[k] {
                    for i in spheres.clone() {
                        let arm = rot * offsets[i];
                        f += p.external_force[i];
                        tq += arm.cross(&p.external_force[i]) + p.external_torque[i];
                    }
                }
                for q in first[s0] as usize..first[spheres.end] as usize {
                    if pair_touching[q] {
                        f += pair_out[q].force_i;
                        tq += body_torque[q][0];
                    }
                }
                for &q in &incoming_pair
                    [incoming_first[s0] as usize..incoming_first[spheres.end] as usize]
                {
                    let q = q as usize;
                    if pair_touching[q] {
                        f -= pair_out[q].force_i;
                        tq += body_torque[q][1];
                    }
                }
                for s in table.first[k] as usize..table.first[k + 1] as usize {
                    let [lo, hi] = table.owned[s].map(|v| v as usize - s0);
                    if reach[s] == 0 {
                        if reach_before[s] != 0 {
                            // Left every boundary: no history, no force.
                            for i in lo..hi {
                                slots[i] = [WallSlot::FREE; WALL_SLOTS];
                                records[i].count = 0;
                                records[i].force = Vector3::zeros();
                                records[i].torque = Vector3::zeros();
                            }
                        }
                        continue;
                    }
                    // Planes (all a box has): the distance is linear along the segment, so a
                    // sphere whose point on it is a capsule radius away cannot touch; such a
                    // sphere with no history is skipped.
                    let mut planes = [(0.0f64, 0.0f64); 8];
                    let mut n_planes = 0;
                    let mut only_planes = true;
                    let [a, b] = table.ends[s].map(|e| x_k + rot * offsets[e as usize]);
                    let length = (b - a).norm();
                    for (w, wall) in boundaries.iter().enumerate() {
                        if w >= 64 || reach[s] & (1 << w) == 0 {
                            continue;
                        }
                        match (
                            wall.plane_distance(&motion[w].0, &a),
                            n_planes < planes.len(),
                        ) {
                            (Some(da), true) if length > 0.0 => {
                                let db = wall.plane_distance(&motion[w].0, &b).unwrap_or(da);
                                planes[n_planes] = (da, (db - da) / length);
                                n_planes += 1;
                            }
                            _ => only_planes = false,
                        }
                    }
                    let within = table.radius[s] + 1e-9;
                    let along = table.along(s);
                    let along_first = table.spheres[s][0] as usize - s0;
                    for i in lo..hi {
                        if only_planes && slots[i].iter().all(|x| x.boundary == WallSlot::EMPTY) {
                            let at = along[i - along_first];
                            let near = planes[..n_planes]
                                .iter()
                                .any(|&(d, slope)| d + slope * at < within);
                            if !near {
                                let record = &mut records[i];
                                if record.count != 0 || record.force != Vector3::zeros() {
                                    *record = WallRecord::default();
                                }
                                continue;
                            }
                        }
                        let g = s0 + i;
                        let arm = rot * offsets[g];
                        let sphere = SphereMotion {
                            x: x_k + arm,
                            v: velocity[k] + omega.cross(&arm),
                            w: *omega,
                            r: p.radius[g],
                            m: p.mass[g],
                        };
                        let record = &mut records[i];
                        let (fw, tw, count) = boundary_forces(
                            &sphere,
                            boundaries,
                            reach[s],
                            motion,
                            &mut slots[i],
                            &mut record.out,
                            &law,
                            &wall_moduli,
                            t,
                            dt,
                        );
                        record.count = count as u8;
                        record.force = fw;
                        record.torque = tw;
                        if count > 0 {
                            f += fw;
                            tq += arm.cross(&fw) + tw;
                        }
                    }
                }
                (f, tq)
            },
        );
        std::mem::swap(&mut bodies.loads, &mut seg.loads);

        // Reactions, in body and sphere order: the same sum for any thread count.
        boundary_force
            .iter_mut()
            .for_each(|f| *f = Vector3::zeros());
        for s in 0..m {
            if reach[s] == 0 {
                continue;
            }
            let [lo, hi] = table.owned[s];
            for record in &seg.walls[lo as usize..hi as usize] {
                for &(b, f) in &record.out[..record.count as usize] {
                    boundary_force[b as usize] -= f;
                }
            }
        }
    }

    /// Places rigid staples' spheres and sums each sphere's load from the segment path's last
    /// evaluation, as the sphere path would have: what checkpoints, the watch and analysis read.
    pub(super) fn gather_rigid_spheres(&mut self, world: &mut World) {
        let bodies = world.rigid.as_ref().expect("rigid world");
        bodies.place_spheres_with(
            &mut world.particles,
            crate::rigid::SphereUpdate::Full,
            &mut self.body_frames,
        );
        let World {
            model,
            particles: p,
            contacts,
            force,
            torque,
            drag,
            ..
        } = world;
        let drag = *drag;
        let gravity = model.gravity;
        let (pair_out, pair_touching, incoming_first, incoming_pair) = (
            &self.pair_out,
            &self.pair_touching,
            &self.neighbors.incoming_first,
            &self.neighbors.incoming_pair,
        );
        let first = &contacts.first;
        let walls = &self.segments.walls;
        let none = WallRecord::default();
        force
            .par_iter_mut()
            .zip(torque.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(i, (f_out, t_out))| {
                let mut f = p.mass[i] * (gravity - drag * p.velocity[i]) + p.external_force[i];
                let mut tq = p.external_torque[i] - (drag * p.inertia[i]) * p.angular_velocity[i];
                for k in first[i] as usize..first[i + 1] as usize {
                    if pair_touching[k] {
                        f += pair_out[k].force_i;
                        tq += pair_out[k].torque_i;
                    }
                }
                for &k in &incoming_pair[incoming_first[i] as usize..incoming_first[i + 1] as usize]
                {
                    if pair_touching[k as usize] {
                        f -= pair_out[k as usize].force_i;
                        tq += pair_out[k as usize].torque_j;
                    }
                }
                let w = walls.get(i).unwrap_or(&none);
                *f_out = f + w.force;
                *t_out = tq + w.torque;
            });
        self.lap(Phase::Gather);
    }
}

impl SegmentPath {
    /// Lists the segment pairs of different bodies whose capsules are within `extra` of each
    /// other, from the sphere centres placed in `centres`: a sweep over the segments' boxes
    /// along x, then the exact segment distance.
    fn build_segment_pairs(&mut self, extra: f64) {
        let table = &self.table;
        let m = table.len();
        let centres = &self.centres;
        self.ends.clear();
        self.ends
            .extend(table.ends.iter().map(|e| e.map(|i| centres[i as usize])));
        let ends = &self.ends;
        // The boxes sorted by their lower x, laid out in that order: the sweep reads them
        // front to back.
        let mut order: Vec<u32> = (0..m as u32).collect();
        let lower_x = |s: usize| {
            let [a, b] = &ends[s];
            a.x.min(b.x) - (table.radius[s] + 0.5 * extra)
        };
        order.sort_unstable_by(|&x, &y| {
            lower_x(x as usize)
                .total_cmp(&lower_x(y as usize))
                .then(x.cmp(&y))
        });
        let boxes: Vec<[f64; 6]> = order
            .iter()
            .map(|&s| {
                let s = s as usize;
                let [a, b] = ends[s];
                let g = table.radius[s] + 0.5 * extra;
                let (lo, hi) = (a.inf(&b), a.sup(&b));
                [lo.x - g, hi.x + g, lo.y - g, hi.y + g, lo.z - g, hi.z + g]
            })
            .collect();
        let body: Vec<u32> = order.iter().map(|&s| table.body[s as usize]).collect();
        const CHUNK: usize = 64;
        let mut pairs: Vec<(u32, u32)> = (0..m.div_ceil(CHUNK))
            .into_par_iter()
            .flat_map_iter(|c| {
                let mut found = Vec::new();
                for p in c * CHUNK..((c + 1) * CHUNK).min(m) {
                    let bp = &boxes[p];
                    for q in p + 1..m {
                        let bq = &boxes[q];
                        if bq[0] > bp[1] {
                            break;
                        }
                        if bq[2] > bp[3]
                            || bp[2] > bq[3]
                            || bq[4] > bp[5]
                            || bp[4] > bq[5]
                            || body[p] == body[q]
                        {
                            continue;
                        }
                        let (a, b) = (order[p] as usize, order[q] as usize);
                        let cut = table.radius[a] + table.radius[b] + extra;
                        let [a0, a1] = &ends[a];
                        let [b0, b1] = &ends[b];
                        if segment_distance2(a0, a1, b0, b1) < cut * cut {
                            found.push((a.min(b) as u32, a.max(b) as u32));
                        }
                    }
                }
                found
            })
            .collect();
        pairs.sort_unstable();
        self.pair_first.clear();
        self.pair_first.resize(m + 1, 0);
        for &(a, _) in &pairs {
            self.pair_first[a as usize + 1] += 1;
        }
        for s in 0..m {
            self.pair_first[s + 1] += self.pair_first[s];
        }
        self.pair_partner.clear();
        self.pair_partner.extend(pairs.iter().map(|&(_, b)| b));
        self.body_pairs.clear();
        self.body_pairs.extend(
            pairs
                .iter()
                .map(|&(a, b)| [table.body[a as usize], table.body[b as usize]]),
        );
        self.body_pairs.sort_unstable();
        self.body_pairs.dedup();
    }
}

/// The spheres of segment `a` (indices, ascending) whose axis point lies within `c` of
/// segment `b`, the segments' ends taken from the sphere centres `centres`.
fn candidates(
    table: &SegmentTable,
    centres: &[Vector3<f64>],
    a: usize,
    b: usize,
    c: f64,
    out: &mut Vec<u32>,
) {
    out.clear();
    let [a0, a1] = table.ends[a].map(|i| centres[i as usize]);
    let [b0, b1] = table.ends[b].map(|i| centres[i as usize]);
    let axis = a1 - a0;
    let length = axis.norm();
    let u = if length > 0.0 {
        axis / length
    } else {
        Vector3::zeros()
    };
    let Some((lo, hi)) = near_interval(&a0, &u, &b0, &b1, c) else {
        return;
    };
    let first = table.spheres[a][0];
    for (m, &s) in table.along(a).iter().enumerate() {
        // A point end (u = 0) has every sphere at s = 0 of the interval [0, 0].
        let s = if length > 0.0 { s } else { 0.0 };
        if lo <= s && s <= hi {
            out.push(first + m as u32);
        }
    }
}
