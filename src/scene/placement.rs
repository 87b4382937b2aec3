//! Random, non-overlapping staple placements in a box-shaped region (pluviation's start).

use crate::geometry::StapleShape;
use crate::world::Placement;
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Not every staple could be placed without overlap.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error(
    "placed only {placed} of {wanted} staples without overlap in a {height_m:.4} m tall region; \
     make the drop region taller or the staple count smaller"
)]
pub struct PlacementError {
    /// Staples placed.
    pub placed: usize,
    /// Staples requested.
    pub wanted: usize,
    /// Height of the region tried, m.
    pub height_m: f64,
}

/// Uniformly random orientation (Shoemake's method) from three uniforms in [0, 1).
fn random_orientation(u: [f64; 3]) -> UnitQuaternion<f64> {
    use std::f64::consts::TAU;
    let (a, b) = ((1.0 - u[0]).sqrt(), u[0].sqrt());
    let q = nalgebra::Quaternion::new(
        b * (TAU * u[2]).cos(),
        a * (TAU * u[1]).sin(),
        a * (TAU * u[1]).cos(),
        b * (TAU * u[2]).sin(),
    );
    UnitQuaternion::new_normalize(q)
}

/// Places `count` staples of `shape` at random positions and orientations with every sphere
/// inside `lo..hi` (m) and no two spheres of different staples closer than `gap` + 2r.
///
/// Deterministic for a given `seed`. Uses a staple-level bounding-sphere test before checking
/// sphere pairs, so it is fast for the sparse columns pluviation starts from.
pub fn random_placements(
    shape: &StapleShape,
    count: usize,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    gap: f64,
    seed: u64,
) -> Result<Vec<Placement>, PlacementError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let d = shape.geometry.sphere_diameter;
    let bound = shape
        .sphere_positions
        .iter()
        .map(|p| p.norm())
        .fold(0.0, f64::max)
        + 0.5 * d;
    let min_dist2 = (d + gap) * (d + gap);
    let mut placed: Vec<(Placement, Vec<Vector3<f64>>)> = Vec::with_capacity(count);
    let max_attempts = 2000 * count.max(1);
    let mut attempts = 0;
    while placed.len() < count && attempts < max_attempts {
        attempts += 1;
        let q = random_orientation([rng.random(), rng.random(), rng.random()]);
        let body: Vec<Vector3<f64>> = shape
            .sphere_positions
            .iter()
            .map(|p| q.transform_vector(p))
            .collect();
        let (mut blo, mut bhi) = (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        );
        for p in &body {
            blo = blo.inf(p);
            bhi = bhi.sup(p);
        }
        let r = 0.5 * d;
        let (cmin, cmax) = (lo - blo + Vector3::repeat(r), hi - bhi - Vector3::repeat(r));
        if (0..3).any(|a| cmin[a] > cmax[a]) {
            continue;
        }
        let c = Vector3::new(
            rng.random_range(cmin.x..=cmax.x),
            rng.random_range(cmin.y..=cmax.y),
            rng.random_range(cmin.z..=cmax.z),
        );
        let spheres: Vec<Vector3<f64>> = body.iter().map(|p| p + c).collect();
        let clash = placed.iter().any(|(other, os)| {
            (other.position - c).norm() < 2.0 * bound + gap
                && os
                    .iter()
                    .any(|a| spheres.iter().any(|b| (a - b).norm_squared() < min_dist2))
        });
        if !clash {
            placed.push((Placement::at_rest(c, q), spheres));
        }
    }
    if placed.len() < count {
        return Err(PlacementError {
            placed: placed.len(),
            wanted: count,
            height_m: hi.z - lo.z,
        });
    }
    Ok(placed.into_iter().map(|(p, _)| p).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::StapleGeometry;

    #[test]
    fn placements_do_not_overlap_and_stay_inside() {
        let shape = StapleGeometry::default().build().unwrap();
        let (lo, hi) = (
            Vector3::new(-30e-3, -20e-3, 5e-3),
            Vector3::new(30e-3, 20e-3, 60e-3),
        );
        let ps = random_placements(&shape, 40, lo, hi, 1e-5, 3).unwrap();
        let spheres: Vec<Vec<Vector3<f64>>> = ps
            .iter()
            .map(|p| {
                shape
                    .sphere_positions
                    .iter()
                    .map(|s| p.position + p.orientation.transform_vector(s))
                    .collect()
            })
            .collect();
        for (a, sa) in spheres.iter().enumerate() {
            for x in sa {
                assert!((0..3).all(|k| x[k] >= lo[k] && x[k] <= hi[k]));
            }
            for sb in &spheres[a + 1..] {
                for x in sa {
                    for y in sb {
                        assert!((x - y).norm() >= 0.45e-3);
                    }
                }
            }
        }
        // Same seed, same placements.
        assert_eq!(ps, random_placements(&shape, 40, lo, hi, 1e-5, 3).unwrap());
    }

    #[test]
    fn impossible_packing_is_an_error() {
        let shape = StapleGeometry::default().build().unwrap();
        // A 12.27 mm crown (plus its spheres) cannot fit a 7 mm cube, whose diagonal is 12.1 mm.
        let (lo, hi) = (Vector3::repeat(-3.5e-3), Vector3::repeat(3.5e-3));
        let e = random_placements(&shape, 5, lo, hi, 0.0, 1).unwrap_err();
        assert_eq!((e.wanted, e.placed), (5, 0));
    }
}
