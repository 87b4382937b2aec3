//! Rigid staples as straight segments (leg, crown, leg): what the segment contact path of the
//! stepper searches instead of spheres, and the geometry it needs.
//!
//! A segment runs between two backbone vertices of its body (their sphere centres) and carries
//! the spheres between them, evenly spaced along it; the capsule of radius
//! [`SegmentTable::radius`] about it holds every one of those spheres. Two spheres of different
//! staples can only be within a cutoff c of each other when their segments' capsules are within
//! c of each other, and along a segment only the spheres whose axis point lies within
//! c + radii of the other segment's line can take part ([`near_interval`]), so a contact search
//! never loops over all spheres of a staple.

use super::RigidBodies;
use crate::particles::Staples;
use nalgebra::Vector3;

/// The segments of every rigid body, in body order (structure of arrays).
#[derive(Debug, Clone, Default)]
pub struct SegmentTable {
    /// `first[k]..first[k+1]`: the segments of body k.
    pub first: Vec<u32>,
    /// Per segment: its body.
    pub body: Vec<u32>,
    /// Per segment: the spheres whose centres define its two ends.
    pub ends: Vec<[u32; 2]>,
    /// Per segment: the spheres along it, `lo..hi` (a corner sphere ends two segments).
    pub spheres: Vec<[u32; 2]>,
    /// Per segment: the spheres it answers for in boundary contacts, `lo..hi` (each sphere of
    /// a body in exactly one segment).
    pub owned: Vec<[u32; 2]>,
    /// Per segment: the largest radius of its spheres plus the largest distance of their
    /// centres from it, m: the capsule of this radius about it holds every sphere along it,
    /// and a sphere of radius r along it is within `radius − r` of the segment.
    pub radius: Vec<f64>,
    /// Per segment: `along[spheres.lo..spheres.hi]`, shifted by `along_first`, are the
    /// distances from the first end of its spheres' closest points on it, m (within 0 and
    /// its length).
    pub along_first: Vec<u32>,
    /// See [`SegmentTable::along_first`].
    pub along: Vec<f64>,
}

impl SegmentTable {
    /// The segments of `bodies` (whose bounds must be set), with sphere radii `radius`, m.
    ///
    /// A body whose backbone vertices do not split its spheres into leg, crown and leg (a lone
    /// sphere, a shape the body does not match) gets one segment from its first to its last
    /// sphere; every capsule radius is measured from the offsets, so it holds whatever shape.
    pub fn new(bodies: &RigidBodies, staples: &Staples, radius: &[f64]) -> Self {
        let mut t = SegmentTable::default();
        t.first.push(0);
        for k in 0..bodies.len() {
            let r = staples.spheres(k);
            if r.is_empty() {
                t.first.push(t.body.len() as u32);
                continue;
            }
            let v = bodies.bounds[k].vertices.map(|v| v as usize);
            let (start, end) = (r.start, r.end);
            let split =
                v[0] == start && v[3] == end - 1 && v[0] < v[1] && v[1] < v[2] && v[2] < v[3];
            let pieces: Vec<([usize; 2], [usize; 2])> = if split {
                vec![
                    ([v[0], v[1]], [start, v[1] + 1]),
                    ([v[1], v[2]], [v[1] + 1, v[2] + 1]),
                    ([v[2], v[3]], [v[2] + 1, end]),
                ]
            } else {
                vec![([start, end - 1], [start, end])]
            };
            for (ends, owned) in pieces {
                let (a, b) = (bodies.offset[ends[0]], bodies.offset[ends[1]]);
                let axis = b - a;
                let length = axis.norm();
                let u = if length > 0.0 {
                    axis / length
                } else {
                    Vector3::zeros()
                };
                t.along_first.push(t.along.len() as u32);
                let (mut off, mut largest) = (0.0f64, 0.0f64);
                let along = ends[0]..=ends[1];
                for (o, &r) in bodies.offset[along.clone()].iter().zip(&radius[along]) {
                    let w = o - a;
                    let s = w.dot(&u).clamp(0.0, length);
                    t.along.push(s);
                    off = off.max((w - s * u).norm());
                    largest = largest.max(r);
                }
                t.body.push(k as u32);
                t.ends.push([ends[0] as u32, ends[1] as u32]);
                t.spheres.push([ends[0] as u32, ends[1] as u32 + 1]);
                t.owned.push([owned[0] as u32, owned[1] as u32]);
                t.radius.push(largest + off);
            }
            t.first.push(t.body.len() as u32);
        }
        t
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.body.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    /// Distances along segment `s`'s axis of its spheres' centres, m (sphere `spheres[s][0]`
    /// first).
    pub fn along(&self, s: usize) -> &[f64] {
        let n = (self.spheres[s][1] - self.spheres[s][0]) as usize;
        let a = self.along_first[s] as usize;
        &self.along[a..a + n]
    }
}

/// Squared distance between the segments p0–p1 and q0–q1 (either may be a point), m².
pub fn segment_distance2(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let tiny = 1e-30;
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // The closest point of the first line to the second, on the segment; then the
            // second's parameter from it, clamped, and the first's again from that.
            let mut s = if denom > tiny * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm_squared()
}

/// The distances s along the line a0 + s·u (u a unit vector, or zero for a point) at which a
/// point can be within `c` of the segment b0–b1: a closed interval that holds every such s
/// (it may hold more), or `None` when there is none. It is the intersection of the points
/// within c of the line through b0 and b1 (a quadratic in s) and of the slab between b0's and
/// b1's projections onto u, widened by c; both hold the points within c of the segment.
pub fn near_interval(
    a0: &Vector3<f64>,
    u: &Vector3<f64>,
    b0: &Vector3<f64>,
    b1: &Vector3<f64>,
    c: f64,
) -> Option<(f64, f64)> {
    // Round-off of the roots and of the points themselves: a millionth of a sphere's size is
    // far below any skin.
    let c = c + 1e-9 + 1e-9 * c;
    if *u == Vector3::zeros() {
        // A point: all of it or nothing.
        let inside = segment_distance2(a0, a0, b0, b1) <= c * c;
        return inside.then_some((0.0, 0.0));
    }
    let (pb0, pb1) = ((b0 - a0).dot(u), (b1 - a0).dot(u));
    let (mut lo, mut hi) = (pb0.min(pb1) - c, pb0.max(pb1) + c);
    let axis = b1 - b0;
    let length2 = axis.norm_squared();
    let w0 = a0 - b0;
    let (p0, pu) = if length2 > 0.0 {
        let v = axis / length2.sqrt();
        (w0 - w0.dot(&v) * v, u - u.dot(&v) * v)
    } else {
        (w0, *u)
    };
    // |p0 + s·pu|² ≤ c²: A s² + 2B s + C ≤ 0.
    let (qa, qb, qc) = (pu.norm_squared(), p0.dot(&pu), p0.norm_squared() - c * c);
    if qa > 1e-18 {
        let disc = qb * qb - qa * qc;
        if disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        lo = lo.max((-qb - root) / qa);
        hi = hi.min((-qb + root) / qa);
    } else if qc > 0.0 {
        // Parallel lines, farther apart than c.
        return None;
    }
    (lo <= hi).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn point(state: &mut u64, scale: f64) -> Vector3<f64> {
        Vector3::new(lcg(state) - 0.5, lcg(state) - 0.5, lcg(state) - 0.5) * scale
    }

    /// Brute force: the distance from x to the segment by dense sampling.
    fn sampled_distance(x: &Vector3<f64>, b0: &Vector3<f64>, b1: &Vector3<f64>) -> f64 {
        (0..=4000)
            .map(|k| (x - (b0 + (b1 - b0) * (k as f64 / 4000.0))).norm())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn segment_distance_matches_sampling() {
        let mut s = 7u64;
        let mut worst = 0.0f64;
        for case in 0..400 {
            let (p0, mut p1) = (point(&mut s, 1.0), point(&mut s, 1.0));
            let (q0, mut q1) = (point(&mut s, 1.0), point(&mut s, 1.0));
            match case % 5 {
                0 => p1 = p0,
                1 => q1 = q0,
                // Parallel pieces.
                2 => q1 = q0 + (p1 - p0) * 0.7,
                _ => {}
            }
            let exact = segment_distance2(&p0, &p1, &q0, &q1).sqrt();
            let sampled = (0..=400)
                .map(|k| sampled_distance(&(p0 + (p1 - p0) * (k as f64 / 400.0)), &q0, &q1))
                .fold(f64::INFINITY, f64::min);
            // Sampling can only overestimate, by at most a step of either segment.
            assert!(exact <= sampled + 1e-12, "case {case}: {exact} > {sampled}");
            worst = worst.max(sampled - exact);
        }
        assert!(
            worst < 5e-3,
            "sampled distance above the exact one by {worst}"
        );
    }

    #[test]
    fn near_interval_holds_every_near_point() {
        let mut s = 11u64;
        let mut narrow = 0usize;
        for case in 0..300 {
            let a0 = point(&mut s, 1.0);
            let u = if case % 7 == 0 {
                Vector3::zeros()
            } else {
                point(&mut s, 1.0).normalize()
            };
            let b0 = point(&mut s, 1.0);
            let b1 = match case % 4 {
                0 => b0,
                1 => b0 + u * 0.4,
                _ => point(&mut s, 1.0),
            };
            let c = 0.05 + 0.3 * lcg(&mut s);
            let interval = near_interval(&a0, &u, &b0, &b1, c);
            let mut width = 0.0;
            for k in 0..=600 {
                let t = -1.5 + 3.0 * k as f64 / 600.0;
                let x = a0 + u * t;
                let near = segment_distance2(&x, &x, &b0, &b1).sqrt() < c;
                let t_eff = if u == Vector3::zeros() { 0.0 } else { t };
                let inside = interval.is_some_and(|(lo, hi)| lo <= t_eff && t_eff <= hi);
                assert!(
                    !near || inside,
                    "case {case}: s = {t} near but outside {interval:?}"
                );
                if inside && !near {
                    width += 3.0 / 600.0;
                }
            }
            // The interval is not everything: points it lets through in excess are few.
            if width < 1.0 {
                narrow += 1;
            }
        }
        assert!(
            narrow > 250,
            "the interval is too wide too often ({narrow} of 300 tight)"
        );
    }
}
