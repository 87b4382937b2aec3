//! The segment path's force passes: the listed sphere pairs, each body's load from its
//! contacts and boundaries, and the spheres' loads when someone reads them.

use super::WallRecord;
use crate::contact::PairEffective;
use crate::parallel::{MIN_LEN, map_segments_mut2};
use crate::step::gather::PairRecords;
use crate::step::spheres::pair_contact;
use crate::step::walls::{SphereMotion, boundary_forces, motions_at};
use crate::step::{PairOut, Phase, Stepper};
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::Vector3;
use rayon::prelude::*;

impl Stepper {
    /// Pass 1 of the segment path: every listed sphere pair, its spheres placed from their
    /// bodies (the sphere path's pass, bit for bit), plus each contact's torque about the two
    /// bodies' centres.
    pub(super) fn segment_pairs(&mut self, world: &mut World) {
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
        let (centre, pair_active, reach2) =
            (&seg.active_centre, &seg.pair_active, &seg.pair_reach2);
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
                let [ai, aj] = pair_active[k];
                let d = centre[ai as usize] - centre[aj as usize];
                let dist2 = d.norm_squared();
                if dist2 >= reach2[k] {
                    // Only a pair that touched at the last evaluation can hold history.
                    if *touching {
                        *shear = Vector3::zeros();
                        *touching = false;
                    }
                    return;
                }
                let i = pair_first[k] as usize;
                let j = j as usize;
                let (bi, bj) = (staple[i] as usize, staple[j] as usize);
                let (fi, fj) = (&frames[bi], &frames[bj]);
                let arm_i = fi.0 * offset[i];
                let arm_j = fj.0 * offset[j];
                let vi = bodies.velocity[bi] + fi.1.cross(&arm_i);
                let vj = bodies.velocity[bj] + fj.1.cross(&arm_j);
                *out = pair_contact(
                    p,
                    [i, j],
                    &d,
                    dist2,
                    [&vi, &vj],
                    [&fi.1, &fj.1],
                    (&law, &pair_moduli),
                    shear,
                    dt,
                );
                let c = *out;
                *body_torque = [
                    arm_i.cross(&c.force_i) + c.torque_i,
                    arm_j.cross(&(-c.force_i)) + c.torque_j,
                ];
                *touching = true;
            });
    }

    /// Pass 2 of the segment path: per body, gravity and drag in closed form, external loads,
    /// its contacts (outgoing pairs, then incoming, each ascending) and its boundary contacts
    /// (only the spheres of segments that reach a boundary); then the boundary reactions.
    pub(super) fn segment_body_loads(&mut self, world: &mut World) {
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
        motions_at(boundaries, t, &mut self.boundary_motion);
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
                        if w >= 64 {
                            only_planes = false;
                            break;
                        }
                        if reach[s] & (1 << w) == 0 {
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
        for (&mask, &[lo, hi]) in reach.iter().zip(&table.owned) {
            if mask == 0 {
                continue;
            }
            for record in &seg.walls[lo as usize..hi as usize] {
                for &(b, f) in &record.out[..record.count as usize] {
                    boundary_force[b as usize] -= f;
                }
            }
        }
    }

    /// Places rigid staples' spheres and sums each sphere's load from the segment path's last
    /// evaluation, as the sphere path would have: what checkpoints, the watch and analysis read.
    pub(in crate::step) fn gather_rigid_spheres(&mut self, world: &mut World) {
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
            rigid,
            ..
        } = world;
        let bodies = rigid.as_ref().expect("rigid world");
        let drag = *drag;
        let gravity = model.gravity;
        let pairs = PairRecords::listed(
            &contacts.first,
            &self.neighbors,
            &self.pair_touching,
            &self.pair_out,
        );
        let walls = &self.segments.walls;
        let none = WallRecord::default();
        // Drag acted on the velocities of the evaluation, not on those after the last kick
        // (with no drag its term is zero either way).
        let eval = &self.segments.eval_motion;
        let (frames, offset) = (&self.body_frames, &bodies.offset);
        let at_evaluation = drag != 0.0 && eval.len() == bodies.len();
        force
            .par_iter_mut()
            .zip(torque.par_iter_mut())
            .enumerate()
            .with_min_len(MIN_LEN)
            .for_each(|(i, (f_out, t_out))| {
                let (v, w) = if at_evaluation {
                    let k = p.staple[i] as usize;
                    let arm = frames[k].0 * offset[i];
                    (eval[k].0 + eval[k].1.cross(&arm), eval[k].1)
                } else {
                    (p.velocity[i], p.angular_velocity[i])
                };
                let mut f = p.mass[i] * (gravity - drag * v) + p.external_force[i];
                let mut tq = p.external_torque[i] - (drag * p.inertia[i]) * w;
                pairs.add(i, &mut f, &mut tq);
                let w = walls.get(i).unwrap_or(&none);
                *f_out = f + w.force;
                *t_out = tq + w.torque;
            });
        self.lap(Phase::Gather);
    }
}
