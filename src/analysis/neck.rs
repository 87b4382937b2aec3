//! The neck of a pulled bundle (paper Fig. 9): the cross-section between the two rod sets that
//! the fewest staples cross, and how much more tension its staples carry than the rest.
//!
//! The paper reads it off its force-chain snapshots: in θ = 20° bundles the staples of the neck
//! carry more force than the others, so the neck holds and propagates. Here it is a number per
//! pull snapshot. Planes normal to the pull axis (x) are laid across the middle of the gap
//! between the innermost rods (the parts beside the rods are held by them and are not where a
//! bundle parts); a staple crosses a plane when its spheres lie on both sides. The neck is the
//! plane crossed by the fewest staples (the one nearest the middle among equals). Its load
//! ratio is the mean backbone tension of the staples crossing it over the mean of all the
//! others; its depth is its count over the median count of the planes.

use super::force_chains::tensile_backbone_forces;
use crate::World;
use crate::boundary::{BoundaryRole, Shape};

/// Planes laid across the gap between the rod sets.
pub const NECK_PLANES: usize = 15;
/// Fraction of the gap left out next to each rod set.
pub const NECK_MARGIN: f64 = 0.15;

/// The neck of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neck {
    /// Position of the neck plane along the pull axis, m.
    pub x_m: f64,
    /// Staples crossing it.
    pub crossing: usize,
    /// Its count over the median count of all the planes (1: no neck).
    pub depth: f64,
    /// Mean tension of its staples over the mean tension of all the other staples.
    pub load_ratio: f64,
}

/// The neck of a pull state: `None` before the rods are in, or when the staples off the neck
/// carry no tension (nothing to compare with).
pub fn neck_of_world(world: &World) -> Option<Neck> {
    let (left, right) = rod_gap(world)?;
    let p = &world.particles;
    let extents: Vec<(f64, f64)> = (0..world.staples.len())
        .map(|k| {
            world
                .staples
                .spheres(k)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| {
                    (lo.min(p.position[i].x), hi.max(p.position[i].x))
                })
        })
        .collect();
    neck(&extents, &tensile_backbone_forces(world), left, right)
}

/// x of the innermost rods of the left and right sets, m, at the world's time.
fn rod_gap(world: &World) -> Option<(f64, f64)> {
    let (mut left, mut right) = (f64::NEG_INFINITY, f64::INFINITY);
    for b in world
        .boundaries
        .iter()
        .filter(|b| b.role == BoundaryRole::Rod)
    {
        let Shape::Cylinder(c) = &b.shape else {
            continue;
        };
        let x = c.point.x + b.motion.offset(world.time).x;
        if b.name.starts_with("rod_left") {
            left = left.max(x);
        } else {
            right = right.min(x);
        }
    }
    (left.is_finite() && right.is_finite() && right > left).then_some((left, right))
}

/// The neck of staples spanning `extents` (least and largest x of each, m) with backbone
/// tensions `tension` (N), over planes between `left` and `right` (m).
pub fn neck(extents: &[(f64, f64)], tension: &[f64], left: f64, right: f64) -> Option<Neck> {
    let gap = right - left;
    let planes: Vec<f64> = (0..NECK_PLANES)
        .map(|k| {
            let f = NECK_MARGIN + (1.0 - 2.0 * NECK_MARGIN) * k as f64 / (NECK_PLANES - 1) as f64;
            left + f * gap
        })
        .collect();
    let crosses = |x: f64, (lo, hi): (f64, f64)| lo < x && x < hi;
    let counts: Vec<usize> = planes
        .iter()
        .map(|&x| extents.iter().filter(|e| crosses(x, **e)).count())
        .collect();
    let middle = 0.5 * (left + right);
    let at = (0..planes.len()).min_by(|&a, &b| {
        counts[a].cmp(&counts[b]).then(
            (planes[a] - middle)
                .abs()
                .total_cmp(&(planes[b] - middle).abs()),
        )
    })?;
    let x = planes[at];
    let (mut on, mut off) = ((0.0, 0usize), (0.0, 0usize));
    for (e, t) in extents.iter().zip(tension) {
        let s = if crosses(x, *e) { &mut on } else { &mut off };
        s.0 += t;
        s.1 += 1;
    }
    if on.1 == 0 || off.1 == 0 || off.0 <= 0.0 {
        return None;
    }
    let mut sorted = counts.clone();
    sorted.sort_unstable();
    let median = sorted[sorted.len() / 2] as f64;
    Some(Neck {
        x_m: x,
        crossing: on.1,
        depth: on.1 as f64 / median,
        load_ratio: (on.0 / on.1 as f64) / (off.0 / off.1 as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bundle of 40 staples 4 mm long between rods at ±10 mm: 10 in each of four columns,
    /// the columns overlapping except where only 2 staples bridge x = 1 mm.
    fn bundle() -> (Vec<(f64, f64)>, Vec<f64>) {
        let mut e = Vec::new();
        let mut t = Vec::new();
        for (lo, n) in [(-11.0, 10), (-7.5, 10), (-3.5, 8), (3.0, 10), (6.5, 10)] {
            for _ in 0..n {
                e.push((lo * 1e-3, (lo + 4.0) * 1e-3));
                t.push(1.0);
            }
        }
        // The two bridges carry the whole load between the halves.
        for _ in 0..2 {
            e.push((-1.0e-3, 3.5e-3));
            t.push(5.0);
        }
        (e, t)
    }

    #[test]
    fn finds_the_narrowest_cross_section_and_its_load() {
        let (e, t) = bundle();
        let n = neck(&e, &t, -10e-3, 10e-3).expect("a neck");
        assert_eq!(n.crossing, 2);
        assert!((0.5e-3..3.0e-3).contains(&n.x_m), "neck at {}", n.x_m);
        assert!((n.load_ratio - 5.0).abs() < 1e-12, "{}", n.load_ratio);
        assert!(n.depth < 0.5, "{}", n.depth);
    }

    #[test]
    fn a_uniform_bundle_has_no_neck_and_even_load() {
        // Staples every 0.5 mm, 6 mm long: every plane is crossed by 11 or 12.
        let e: Vec<(f64, f64)> = (0..60)
            .map(|k| {
                let lo = -16e-3 + 0.5e-3 * k as f64;
                (lo, lo + 6e-3)
            })
            .collect();
        let t = vec![2.0; e.len()];
        let n = neck(&e, &t, -10e-3, 10e-3).expect("a neck plane");
        assert!(n.depth > 0.9, "{}", n.depth);
        assert!((n.load_ratio - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_ratio_without_tension_off_the_neck() {
        let (e, mut t) = bundle();
        for x in t.iter_mut().take(48) {
            *x = 0.0;
        }
        assert_eq!(neck(&e, &t, -10e-3, 10e-3), None);
    }
}
