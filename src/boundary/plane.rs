//! An infinite plane boundary.

use super::BoundaryContact;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Plane through `point` with unit `normal` pointing into the spheres' side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// A point on the plane, m.
    pub point: Vector3<f64>,
    /// Unit normal towards the spheres.
    pub normal: Vector3<f64>,
}

impl Plane {
    /// A plane through `point` with normal `normal` (normalised here).
    pub fn new(point: Vector3<f64>, normal: Vector3<f64>) -> Self {
        Self {
            point,
            normal: normal.normalize(),
        }
    }

    /// Signed distance of `x` from the plane, positive on the normal's side, m.
    #[inline]
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        (x - self.point).dot(&self.normal)
    }

    /// Contact with a sphere of radius `r` centred at `x`.
    #[inline]
    pub fn contact(&self, x: &Vector3<f64>, r: f64) -> Option<BoundaryContact> {
        let overlap = r - self.distance(x);
        (overlap > 0.0).then_some(BoundaryContact {
            overlap,
            normal: self.normal,
        })
    }
}
