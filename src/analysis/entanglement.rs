//! Entanglement from nets (paper Fig. 10: "flat regions partially enclosed by the crown and
//! legs").
//!
//! Each staple has two nets, one per leg, built from its own backbone points only (sphere
//! centres), so a bent staple bounds its own nets and nothing is extrapolated. With M the
//! crown's arc-length midpoint and, per leg, M′ = M + the tip's offset from the crown line
//! (the line through the two corners):
//!
//! ```text
//!   corner1 ─────── M ─────── corner2      half-u (default), net of leg 1:
//!     │   net 1     ┊    net 2    │          corner1 → leg 1 → tip1 → M′₁ → M → half crown
//!     │             ┊             │        per-leg, net of leg 1 (the triangle-like region):
//!   tip1 ───────── M′ ────────── tip2        corner1 → leg 1 → tip1 → M → half crown
//! ```
//!
//! θ = 90°: half-u nets are the two halves of the l × w rectangle, per-leg nets the halves of
//! those. θ = 20°: a tip near (or past) the bisector still closes its net through M′ at the
//! tip's own distance from the crown, so the area stays bounded by the staple's size.
//!
//! Nets are triangulated as fans around each net's centroid. Staple j *engages* i when a
//! segment of j's backbone (polyline through its sphere centres) crosses a triangle of one of
//! i's nets, with a relative tolerance of [`CROSSING_TOLERANCE`] on the barycentric
//! coordinates so a segment through a shared fan edge counts. T_i counts the j that engage i
//! and that i engages back (reciprocal, the paper's), or just the former when one-way counting
//! is asked for.

use crate::World;
use nalgebra::Vector3;

/// A triangle of a net.
type Tri = [Vector3<f64>; 3];

/// Which region of a staple counts as its nets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum NetKind {
    /// Per leg, the half of the U between the leg, the half crown and M′ (default).
    #[default]
    HalfU,
    /// Per leg, the region closed by the line from its tip to the crown midpoint.
    PerLeg,
}

impl NetKind {
    /// Both kinds, the default first.
    pub const ALL: [NetKind; 2] = [NetKind::HalfU, NetKind::PerLeg];

    /// Name as on the command line (`half-u`, `per-leg`).
    pub fn name(&self) -> &'static str {
        match self {
            NetKind::HalfU => "half-u",
            NetKind::PerLeg => "per-leg",
        }
    }
}

/// Relative tolerance of the segment–triangle test (barycentric coordinates and the segment
/// parameter): a crossing through an edge shared by two fan triangles is not lost to round-off.
pub const CROSSING_TOLERANCE: f64 = 1e-9;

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

impl Nets {
    /// Summed area of the triangles, m².
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm())
            .sum()
    }
}

fn fan(poly: &[Vector3<f64>], out: &mut Vec<Tri>) {
    let c = poly.iter().sum::<Vector3<f64>>() / poly.len() as f64;
    for k in 0..poly.len() {
        out.push([c, poly[k], poly[(k + 1) % poly.len()]]);
    }
}

/// The crown's arc-length midpoint on `points[corner1..=corner2]`: (point, index a of the
/// segment a → a + 1 it lies on).
fn crown_midpoint(
    points: &[Vector3<f64>],
    corner1: usize,
    corner2: usize,
) -> (Vector3<f64>, usize) {
    if corner2 <= corner1 {
        return (points[corner1], corner1);
    }
    let total: f64 = (corner1..corner2)
        .map(|a| (points[a + 1] - points[a]).norm())
        .sum();
    let mut walked = 0.0;
    for a in corner1..corner2 {
        let len = (points[a + 1] - points[a]).norm();
        if walked + len >= 0.5 * total || a + 1 == corner2 {
            let s = if len > 0.0 {
                ((0.5 * total - walked) / len).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return (points[a] + s * (points[a + 1] - points[a]), a);
        }
        walked += len;
    }
    unreachable!("the loop returns on its last segment")
}

/// Builds the nets of a staple from its backbone points (tip 1 first) and corner indices.
pub fn nets(points: &[Vector3<f64>], corner1: usize, corner2: usize, kind: NetKind) -> Nets {
    let (c1, c2) = (points[corner1], points[corner2]);
    let axis = (c2 - c1).try_normalize(1e-300).unwrap_or_else(Vector3::x);
    let offset = |tip: &Vector3<f64>| {
        let d = tip - c1;
        d - d.dot(&axis) * axis
    };
    let (m, a) = crown_midpoint(points, corner1, corner2);
    let last = points.len() - 1;
    // Leg 1: corner1 → … → tip1, [M′], M, crown points back towards corner1 (exclusive).
    let mut net1: Vec<Vector3<f64>> = points[..=corner1].iter().rev().copied().collect();
    // Leg 2: corner2 → … → tip2, [M′], M, crown points on towards corner2 (exclusive).
    let mut net2: Vec<Vector3<f64>> = points[corner2..].to_vec();
    if kind == NetKind::HalfU {
        net1.push(m + offset(&points[0]));
        net2.push(m + offset(&points[last]));
    }
    // A crown point that is M itself (an even sphere count) is not repeated.
    net1.push(m);
    net1.extend(
        points[corner1 + 1..=a.max(corner1)]
            .iter()
            .rev()
            .filter(|p| **p != m),
    );
    net2.push(m);
    net2.extend(
        points[(a + 1).min(corner2)..corner2]
            .iter()
            .filter(|p| **p != m),
    );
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

/// Whether segment a–b crosses triangle t (Möller–Trumbore, end points and edges included
/// within [`CROSSING_TOLERANCE`]). A segment in the triangle's plane does not cross it.
pub fn segment_crosses(a: &Vector3<f64>, b: &Vector3<f64>, t: &Tri) -> bool {
    segment_crosses_within(a, b, t, CROSSING_TOLERANCE)
}

/// [`segment_crosses`] with tolerance `eps` on the barycentric coordinates and the segment
/// parameter (0: the exact test).
pub fn segment_crosses_within(a: &Vector3<f64>, b: &Vector3<f64>, t: &Tri, eps: f64) -> bool {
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
    if !(-eps..=1.0 + eps).contains(&u) {
        return false;
    }
    let q = s.cross(&e1);
    let v = inv * d.dot(&q);
    if v < -eps || u + v > 1.0 + eps {
        return false;
    }
    let w = inv * e2.dot(&q);
    (-eps..=1.0 + eps).contains(&w)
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

/// Per-staple entanglement partners with the default (half-U) nets: `partners[i]` lists the j
/// counted in T_i, ascending.
pub fn partners(world: &World, reciprocal: bool) -> Vec<Vec<u32>> {
    partners_with(world, NetKind::default(), reciprocal)
}

/// Per-staple entanglement partners with nets of `kind`.
pub fn partners_with(world: &World, kind: NetKind, reciprocal: bool) -> Vec<Vec<u32>> {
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
                nets(backbone[k], s.corner1, s.corner2, kind)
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
            // j can engage i only where j's backbone box meets i's nets' box (M′ may lie
            // outside i's own backbone box).
            let Some(net) = nets[i].as_ref() else {
                continue;
            };
            let b = &boxes[j];
            if (0..3).any(|k| net.hi[k] < b.0[k] || b.1[k] < net.lo[k]) {
                continue;
            }
            if engages(j, i) && (!reciprocal || engages(i, j)) {
                list.push(j as u32);
            }
        }
    });
    out
}

/// Mean entanglement ⟨T⟩ of a world with the default nets.
pub fn mean_entanglement(world: &World, reciprocal: bool) -> f64 {
    mean_count(&partners(world, reciprocal))
}

/// Mean list length of `partners` (⟨T⟩), 0 for no staples.
pub fn mean_count(partners: &[Vec<u32>]) -> f64 {
    if partners.is_empty() {
        return 0.0;
    }
    partners.iter().map(|l| l.len()).sum::<usize>() as f64 / partners.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector2};

    fn in_plane(pts: &[(f64, f64)]) -> Vec<Vector3<f64>> {
        pts.iter().map(|&(x, y)| Vector3::new(x, y, 0.0)).collect()
    }

    /// A segment along z through (x, y).
    fn pin(x: f64, y: f64) -> [Vector3<f64>; 2] {
        [Vector3::new(x, y, -1.0), Vector3::new(x, y, 1.0)]
    }

    #[test]
    fn rectangle_nets_tile_the_u_and_per_leg_nets_halve_it() {
        // θ = 90° U: tips (0,0), corners (0,1), (2,1), tip (2,0); points on the backbone.
        let pts = in_plane(&[(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, 1.0), (2.0, 0.0)]);
        let n = nets(&pts, 1, 3, NetKind::HalfU);
        assert!((n.area() - 2.0).abs() < 1e-12, "area {}", n.area());
        // A vertical segment through the middle of the U crosses a net; one outside does not.
        assert!(backbone_crosses(&pin(1.0, 0.5), &n));
        assert!(!backbone_crosses(&pin(3.0, 0.5), &n));
        let leg = nets(&pts, 1, 3, NetKind::PerLeg);
        assert!((leg.area() - 1.0).abs() < 1e-12, "area {}", leg.area());
        // Just below the crown, inside leg 1's reach: in both; between the tips: only half-U;
        // just below the crown midpoint lies between the two per-leg nets.
        assert!(backbone_crosses(&pin(0.5, 0.9), &leg));
        assert!(backbone_crosses(&pin(1.0, 0.9), &n));
        assert!(!backbone_crosses(&pin(1.0, 0.9), &leg));
        assert!(backbone_crosses(&pin(1.0, 0.1), &n));
        assert!(!backbone_crosses(&pin(1.0, 0.1), &leg));
    }

    /// Backbone points of a θ-staple in the plane: crown from (0, 0) to (l, 0) with `nc`
    /// segments, legs of length w at angle θ below it, each leg tip moved by `tip_shift`
    /// (bending the leg's last segments towards it).
    fn staple_points(
        theta_deg: f64,
        l: f64,
        w: f64,
        nc: usize,
        nl: usize,
        tip_shift: Vector2<f64>,
    ) -> (Vec<Vector3<f64>>, usize, usize) {
        let th = theta_deg.to_radians();
        let leg = |corner: Vector2<f64>, dir: Vector2<f64>, k: usize| {
            let t = k as f64 / nl as f64;
            corner + dir * (w * t) + tip_shift * t * t
        };
        let d1 = Vector2::new(th.cos(), -th.sin());
        let d2 = Vector2::new(-th.cos(), -th.sin());
        let mut pts = Vec::new();
        for k in (1..=nl).rev() {
            pts.push(leg(Vector2::zeros(), d1, k));
        }
        for k in 0..=nc {
            pts.push(Vector2::new(l * k as f64 / nc as f64, 0.0));
        }
        let c2 = Vector2::new(l, 0.0);
        for k in 1..=nl {
            let mut p = leg(c2, d2, k);
            p.x -= 2.0 * tip_shift.x * (k as f64 / nl as f64).powi(2); // mirror the shift
            pts.push(p);
        }
        let pts = pts.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect();
        (pts, nl, nl + nc)
    }

    #[test]
    fn a_theta_20_staple_whose_tips_cross_the_bisector_keeps_a_bounded_net() {
        // l = 12.27, w = 5.78 (mm): θ = 20° tips sit 0.7 mm short of the bisector; bend them
        // past it by up to 3 mm. The net area stays below the U's own rectangle, l·w.
        let (l, w) = (12.27, 5.78);
        for shift in [0.0, 0.5, 0.7, 0.71, 1.0, 3.0] {
            let (pts, c1, c2) = staple_points(20.0, l, w, 27, 13, Vector2::new(shift, 0.0));
            for kind in NetKind::ALL {
                let n = nets(&pts, c1, c2, kind);
                let area = n.area();
                assert!(
                    area.is_finite() && area > 0.0 && area < l * w,
                    "{shift} {kind:?}: {area}"
                );
                assert!(n.hi.x - n.lo.x <= l + 1e-9 && n.hi.y - n.lo.y <= w + 1e-9);
            }
        }
        // Both tips exactly on the bisector (the old tip-to-tip closing point Q was undefined).
        let (pts, c1, c2) = staple_points(20.0, l, w, 27, 13, Vector2::new(0.7 - 0.0001, 0.0));
        assert!(nets(&pts, c1, c2, NetKind::HalfU).area() < l * w);
    }

    #[test]
    fn theta_20_net_catches_what_passes_under_the_crown_and_not_beside() {
        let (pts, c1, c2) = staple_points(20.0, 12.27, 5.78, 27, 13, Vector2::zeros());
        let n = nets(&pts, c1, c2, NetKind::HalfU);
        // Under the crown, inside a leg's reach (tip 1 at x ≈ 5.43, y ≈ −1.98).
        assert!(backbone_crosses(&pin(3.0, -0.5), &n));
        assert!(backbone_crosses(&pin(9.0, -1.0), &n));
        // Beyond the tips' depth, and outside the crown's span.
        assert!(!backbone_crosses(&pin(6.0, -2.5), &n));
        assert!(!backbone_crosses(&pin(-0.5, -0.5), &n));
        // Per-leg nets are closed by the tip → crown-midpoint line: (5.8, −1.5) lies beyond it.
        let leg = nets(&pts, c1, c2, NetKind::PerLeg);
        assert!(backbone_crosses(&pin(3.0, -0.5), &leg));
        assert!(backbone_crosses(&pin(5.8, -1.5), &n));
        assert!(!backbone_crosses(&pin(5.8, -1.5), &leg));
    }

    #[test]
    fn a_bent_theta_90_leg_bounds_its_own_net() {
        // Leg 1 bent outwards by 2 mm at its tip: the net follows the leg, so a pin just
        // inside the bent tip is caught, and one where the straight leg's net was is caught too.
        let (pts, c1, c2) = staple_points(90.0, 12.27, 5.78, 27, 13, Vector2::new(-2.0, 0.0));
        let n = nets(&pts, c1, c2, NetKind::HalfU);
        assert!(
            backbone_crosses(&pin(-1.5, -5.5), &n),
            "inside the bent tip"
        );
        assert!(backbone_crosses(&pin(3.0, -3.0), &n));
        assert!(
            !backbone_crosses(&pin(-2.5, -1.0), &n),
            "outside the bent leg"
        );
    }

    #[test]
    fn a_segment_through_a_shared_fan_edge_counts() {
        // The rectangle U, in mm, turned and moved so the coordinates are not round numbers;
        // pins through points of the edges that fan triangles share (centroid → vertex).
        let rot = Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let shift = Vector3::new(12.345, -6.789, 3.21);
        let place = |p: Vector3<f64>| rot * p + shift;
        let pts: Vec<Vector3<f64>> = in_plane(&[
            (0.0, 0.0),
            (0.0, 5.78),
            (6.135, 5.78),
            (12.27, 5.78),
            (12.27, 0.0),
        ])
        .into_iter()
        .map(place)
        .collect();
        let n = nets(&pts, 1, 3, NetKind::HalfU);
        let normal = rot * Vector3::z();
        let (mut exact_missed, mut tolerant_missed, mut tries) = (0, 0, 0);
        for t in &n.triangles {
            for k in 1..200 {
                let on_edge = t[0] + (t[1] - t[0]) * (k as f64 / 200.0);
                let (a, b) = (on_edge - normal, on_edge + normal);
                tries += 1;
                if !n
                    .triangles
                    .iter()
                    .any(|t| segment_crosses_within(&a, &b, t, 0.0))
                {
                    exact_missed += 1;
                }
                if !n.triangles.iter().any(|t| segment_crosses(&a, &b, t)) {
                    tolerant_missed += 1;
                }
            }
        }
        println!(
            "pins through shared edges missed: exact {exact_missed}/{tries}, tolerant {tolerant_missed}"
        );
        assert_eq!(tolerant_missed, 0);
        assert!(
            exact_missed > 0,
            "the exact test should lose some to round-off"
        );
    }
}
