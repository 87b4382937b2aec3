//! An infinite cylinder boundary (a rod); spheres are kept outside it.

use super::BoundaryContact;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Cylinder of `radius` around the line through `point` along unit `axis`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// A point on the axis, m.
    pub point: Vector3<f64>,
    /// Unit axis direction.
    pub axis: Vector3<f64>,
    /// Final rod radius, m.
    pub radius: f64,
    /// Time the rod starts growing from zero radius, s (inserting it gently into a bed).
    #[serde(default)]
    pub grow_start: f64,
    /// Duration of the linear growth to `radius`, s; 0 means full size at once.
    #[serde(default)]
    pub grow_duration: f64,
}

impl Cylinder {
    /// A vertical rod (axis along z) through (x, y) with the given radius.
    pub fn vertical(x: f64, y: f64, radius: f64) -> Self {
        Self {
            point: Vector3::new(x, y, 0.0),
            axis: Vector3::z(),
            radius,
            grow_start: 0.0,
            grow_duration: 0.0,
        }
    }

    /// The same rod growing linearly from zero radius over `duration` (s) from `start` (s).
    pub fn growing(self, start: f64, duration: f64) -> Self {
        Self {
            grow_start: start,
            grow_duration: duration,
            ..self
        }
    }

    /// Radius at time `t`, m.
    #[inline]
    pub fn radius_at(&self, t: f64) -> f64 {
        if self.grow_duration <= 0.0 {
            return self.radius;
        }
        self.radius * ((t - self.grow_start) / self.grow_duration).clamp(0.0, 1.0)
    }

    /// Component of `x − point` perpendicular to the axis, m.
    pub fn radial(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let d = x - self.point;
        d - d.dot(&self.axis) * self.axis
    }

    /// Contact with a sphere of radius `r` centred at `x` at time `t`.
    #[inline]
    pub fn contact(&self, x: &Vector3<f64>, r: f64, t: f64) -> Option<BoundaryContact> {
        let rod = self.radius_at(t);
        if rod <= 0.0 {
            return None;
        }
        let radial = self.radial(x);
        let dist2 = radial.norm_squared();
        let reach = rod + r;
        if dist2 >= reach * reach {
            return None;
        }
        let dist = dist2.sqrt();
        if dist == 0.0 {
            return None; // centre on the axis: no defined normal; cannot happen from outside
        }
        Some(BoundaryContact {
            overlap: reach - dist,
            normal: radial / dist,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rod_contact_points_outwards() {
        let c = Cylinder::vertical(0.0, 0.0, 1e-3);
        let hit = c
            .contact(&Vector3::new(1.1e-3, 0.0, 5.0), 0.2e-3, 0.0)
            .unwrap();
        assert!((hit.overlap - 0.1e-3).abs() < 1e-15);
        assert_eq!(hit.normal, Vector3::x());
        assert!(
            c.contact(&Vector3::new(0.0, 1.3e-3, 0.0), 0.2e-3, 0.0)
                .is_none()
        );
    }

    #[test]
    fn growing_rod_starts_from_nothing() {
        let c = Cylinder::vertical(0.0, 0.0, 1e-3).growing(1.0, 2.0);
        assert_eq!(c.radius_at(0.5), 0.0);
        assert!((c.radius_at(2.0) - 0.5e-3).abs() < 1e-18);
        assert_eq!(c.radius_at(5.0), 1e-3);
        assert!(
            c.contact(&Vector3::new(1e-4, 0.0, 0.0), 0.2e-3, 0.0)
                .is_none()
        );
    }
}
