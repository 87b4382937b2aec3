//! Entanglement from nets (paper Fig. 10).
//!
//! Each staple encloses the region leg-1 tip → leg 1 → crown → leg 2 → leg-2 tip → back to the
//! leg-1 tip. The crown's perpendicular bisector (through the crown's midpoint, perpendicular to
//! corner 1 → corner 2, in the staple's plane) splits it into two nets:
//!
//! ```text
//!   corner1 ─────── M ─────── corner2        net 1: tip1 → leg 1 → corner1 → crown → M → Q → tip1
//!     │   net 1     ┊    net 2    │          net 2: M → crown → corner2 → leg 2 → tip2 → Q → M
//!     │             ┊             │          Q: where the tip1–tip2 segment meets the bisector
//!   tip1 ────────── Q ────────── tip2        (θ = 90°: two halves of the l × w rectangle)
//! ```
//!
//! Nets are rebuilt from the current sphere centres and triangulated as fans around each net's
//! centroid, so a slightly bent staple is handled. Staple j *engages* i when a segment of j's
//! backbone (polyline through its sphere centres) crosses a triangle of one of i's nets; T_i
//! counts the j that engage i and that i engages back (reciprocal), or just the former when
//! one-way counting is asked for.

use crate::World;
use nalgebra::Vector3;

/// A triangle of a net.
type Tri = [Vector3<f64>; 3];

/// The two nets of one staple as triangles, and the axis-aligned box around them.
#[derive(Debug, Clone)]
pub struct Nets {
    /// Triangles of both nets.
    pub triangles: Vec<Tri>,
    /// Lower corner of the bounding box, m.
    pub lo: Vector3<f64>,
    /// Upper corner of the bounding box, m.
    pub hi: Vector3<f64>,
}

fn fan(poly: &[Vector3<f64>], out: &mut Vec<Tri>) {
    let c = poly.iter().sum::<Vector3<f64>>() / poly.len() as f64;
    for k in 0..poly.len() {
        out.push([c, poly[k], poly[(k + 1) % poly.len()]]);
    }
}

/// Builds the nets of a staple from its backbone points and corner/tip indices.
pub fn nets(points: &[Vector3<f64>], corner1: usize, corner2: usize) -> Nets {
    let tip1 = points[0];
    let tip2 = *points.last().expect("non-empty");
    let (c1, c2) = (points[corner1], points[corner2]);
    let axis = (c2 - c1).normalize();
    let mid = 0.5 * (c1 + c2);
    // Crown point nearest the bisector plane, and the tip1–tip2 segment's crossing of it.
    let side = |p: &Vector3<f64>| (p - mid).dot(&axis);
    let (s1, s2) = (side(&tip1), side(&tip2));
    let q = if (s1 - s2).abs() > 1e-15 {
        tip1 + (tip2 - tip1) * (s1 / (s1 - s2))
    } else {
        0.5 * (tip1 + tip2)
    };
    let crown = &points[corner1..=corner2];
    let split = crown
        .iter()
        .position(|p| side(p) >= 0.0)
        .unwrap_or(crown.len());
    let m = mid;
    let mut net1: Vec<Vector3<f64>> = points[..corner1].to_vec();
    net1.extend_from_slice(&crown[..split]);
    net1.push(m);
    net1.push(q);
    let mut net2: Vec<Vector3<f64>> = vec![m];
    net2.extend_from_slice(&crown[split..]);
    net2.extend_from_slice(&points[corner2 + 1..]);
    net2.push(q);
    let mut triangles = Vec::with_capacity(net1.len() + net2.len());
    fan(&net1, &mut triangles);
    fan(&net2, &mut triangles);
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for t in &triangles {
        for p in t {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
    }
    Nets { triangles, lo, hi }
}

/// Whether segment a–b crosses triangle t (Möller–Trumbore, end points included).
pub fn segment_crosses(a: &Vector3<f64>, b: &Vector3<f64>, t: &Tri) -> bool {
    let d = b - a;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = d.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-30 {
        return false;
    }
    let inv = 1.0 / det;
    let s = a - t[0];
    let u = inv * s.dot(&h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(&e1);
    let v = inv * d.dot(&q);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let w = inv * e2.dot(&q);
    (0.0..=1.0).contains(&w)
}

/// Whether the polyline `backbone` crosses any of `nets`' triangles.
pub fn backbone_crosses(backbone: &[Vector3<f64>], nets: &Nets) -> bool {
    backbone.windows(2).any(|s| {
        let (lo, hi) = (s[0].inf(&s[1]), s[0].sup(&s[1]));
        (0..3).all(|k| hi[k] >= nets.lo[k] && lo[k] <= nets.hi[k])
            && nets
                .triangles
                .iter()
                .any(|t| segment_crosses(&s[0], &s[1], t))
    })
}

/// Per-staple entanglement partners: `partners[i]` lists the j counted in T_i, ascending.
pub fn partners(world: &World, reciprocal: bool) -> Vec<Vec<u32>> {
    let st = &world.staples;
    let n = st.len();
    let backbone: Vec<&[Vector3<f64>]> = (0..n)
        .map(|k| &world.particles.position[st.spheres(k)])
        .collect();
    let nets: Vec<Option<Nets>> = (0..n)
        .map(|k| {
            let shape = st.shape[k];
            (shape != u32::MAX).then(|| {
                let s = &st.shapes[shape as usize];
                nets(backbone[k], s.corner1, s.corner2)
            })
        })
        .collect();
    // Staple pairs whose bounding boxes touch, through a uniform grid of staple boxes.
    let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = backbone
        .iter()
        .map(|b| {
            b.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(l, h), p| (l.inf(p), h.sup(p)),
            )
        })
        .collect();
    let engages = |j: usize, i: usize| -> bool {
        nets[i]
            .as_ref()
            .is_some_and(|net| backbone_crosses(backbone[j], net))
    };
    let mut out = vec![Vec::new(); n];
    use rayon::prelude::*;
    out.par_iter_mut().enumerate().for_each(|(i, list)| {
        for j in 0..n {
            if i == j {
                continue;
            }
            let (a, b) = (&boxes[i], &boxes[j]);
            if (0..3).any(|k| a.1[k] < b.0[k] || b.1[k] < a.0[k]) {
                continue;
            }
            if engages(j, i) && (!reciprocal || engages(i, j)) {
                list.push(j as u32);
            }
        }
    });
    out
}

/// Mean entanglement ⟨T⟩ of a world.
pub fn mean_entanglement(world: &World, reciprocal: bool) -> f64 {
    let p = partners(world, reciprocal);
    if p.is_empty() {
        return 0.0;
    }
    p.iter().map(|l| l.len()).sum::<usize>() as f64 / p.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_nets_tile_the_u() {
        // θ = 90° U: tips (0,0), corners (0,1), (2,1), tip (2,0); points on the backbone.
        let pts: Vec<Vector3<f64>> = [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, 1.0), (2.0, 0.0)]
            .iter()
            .map(|&(x, y)| Vector3::new(x, y, 0.0))
            .collect();
        let n = nets(&pts, 1, 3);
        let area: f64 = n
            .triangles
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm())
            .sum();
        assert!((area - 2.0).abs() < 1e-12, "area {area}");
        // A vertical segment through the middle of the U crosses a net; one outside does not.
        let through = [Vector3::new(1.0, 0.5, -1.0), Vector3::new(1.0, 0.5, 1.0)];
        let outside = [Vector3::new(3.0, 0.5, -1.0), Vector3::new(3.0, 0.5, 1.0)];
        assert!(backbone_crosses(&through, &n));
        assert!(!backbone_crosses(&outside, &n));
    }
}
