//! The segment path's lists: the segment pairs within reach (a sweep over the segments'
//! boxes) and the sphere pairs listed from them.

use super::{SegmentPath, margin_of};
use crate::neighbor::{body_moves, body_references};
use crate::parallel::MIN_LEN;
use crate::rigid::segments::{SegmentTable, near_interval, segment_distance2};
use crate::step::Stepper;
use crate::world::World;
use nalgebra::Vector3;
use rayon::prelude::*;

impl Stepper {
    /// Rebuilds the sphere-pair list from the segment list (first the segment list, when
    /// `segments_stale`).
    pub(super) fn rebuild_segment_lists(&mut self, world: &mut World, segments_stale: bool) {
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
            seg.built_skin = skin;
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
                            // The tolerance of near_interval's roots, against round-off at
                            // a bound that is tight for on-axis spheres.
                            let reach = c + 1e-9 + 1e-9 * c;
                            if segment_distance2(&a0, &a1, &b0, &b1) >= reach * reach {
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
                for &(i, _) in pairs {
                    counts[i as usize] += 1;
                }
            }
            per_body.len()
        };
        self.neighbors
            .rebuild_listed(centres.len(), &mut world.contacts, list);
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
        let radius = &p.radius;
        seg.pair_reach2.clear();
        seg.pair_reach2
            .extend(first_of.iter().zip(partner).map(|(&i, &j)| {
                let reach = radius[i as usize] + radius[j as usize];
                reach * reach
            }));
        // The pass clears the history of a pair that stops touching; after a rebuild the
        // pairs that may hold some are those whose history was carried.
        self.pair_touching.clear();
        self.pair_touching
            .extend(world.contacts.shear.iter().map(|s| *s != Vector3::zeros()));
    }
}

impl SegmentPath {
    /// Lists the segment pairs of different bodies whose capsules are within `extra` of each
    /// other, from the sphere centres placed in `centres`: a sweep over the segments' boxes
    /// along x, then the exact segment distance.
    pub(super) fn build_segment_pairs(&mut self, extra: f64) {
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
