//! A staple's backbone (leg 1 → crown → leg 2) and the chain of spheres on it.
//!
//! Body frame: the crown lies on the x axis, centred on x = 0 before re-centring, the legs point
//! towards −y, and the staple is planar in z = 0. The crown–leg angle θ is the interior angle at
//! each corner: θ = 90° is the office-staple U, θ = 20° folds both legs inwards under the crown.
//! Finally the frame is shifted so its origin is the centre of mass of the spheres (all spheres
//! have equal mass), which a rigid-body model can later use directly.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Parameters that build one staple (lengths in m, angle in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StapleGeometry {
    /// Crown length l, m (paper: 12.27 mm).
    pub crown_length: f64,
    /// Leg length w, m (paper: 5.78 mm).
    pub leg_length: f64,
    /// Crown–leg angle θ, degrees (paper: 20° and 90°).
    pub theta_deg: f64,
    /// Sphere diameter d, m (paper: 0.45 mm, the wire thickness).
    pub sphere_diameter: f64,
    /// Target spacing s between bonded sphere centres, m (paper: 0.45 mm).
    pub spacing: f64,
}

impl Default for StapleGeometry {
    fn default() -> Self {
        Self {
            crown_length: 12.27e-3,
            leg_length: 5.78e-3,
            theta_deg: 90.0,
            sphere_diameter: 0.45e-3,
            spacing: 0.45e-3,
        }
    }
}

/// Error in a staple description.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GeometryError {
    /// A length is not finite and positive.
    #[error("staple {field} must be a positive length in m, got {value}")]
    NonPositive {
        /// Name of the offending field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The angle is outside [0°, 180°].
    #[error("staple theta_deg must lie in [0, 180] degrees, got {0}")]
    Angle(f64),
}

/// A built staple: spheres in the body frame and the backbone bookkeeping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StapleShape {
    /// The parameters it was built from.
    pub geometry: StapleGeometry,
    /// Sphere centres in the body frame (origin at the centre of mass), m.
    pub sphere_positions: Vec<Vector3<f64>>,
    /// Index of the sphere at leg-1's tip (always 0).
    pub leg1_tip: usize,
    /// Index of the sphere at the corner between leg 1 and the crown.
    pub corner1: usize,
    /// Index of the sphere at the corner between the crown and leg 2.
    pub corner2: usize,
    /// Index of the sphere at leg-2's tip (the last one).
    pub leg2_tip: usize,
    /// Rest distance of each bond (sphere k to k+1), m.
    pub bond_rest_lengths: Vec<f64>,
}

impl StapleGeometry {
    /// Checks that every length is positive and θ lies in [0°, 180°].
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (field, value) in [
            ("crown_length", self.crown_length),
            ("leg_length", self.leg_length),
            ("sphere_diameter", self.sphere_diameter),
            ("spacing", self.spacing),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GeometryError::NonPositive { field, value });
            }
        }
        if !(0.0..=180.0).contains(&self.theta_deg) {
            return Err(GeometryError::Angle(self.theta_deg));
        }
        Ok(())
    }

    /// Number of bonds on the crown: l/s rounded, at least one.
    pub fn crown_bonds(&self) -> usize {
        ((self.crown_length / self.spacing).round() as usize).max(1)
    }

    /// Number of bonds on each leg: w/s rounded, at least one.
    pub fn leg_bonds(&self) -> usize {
        ((self.leg_length / self.spacing).round() as usize).max(1)
    }

    /// Total backbone length l + 2w, m.
    pub fn backbone_length(&self) -> f64 {
        self.crown_length + 2.0 * self.leg_length
    }

    /// Staple mass of a steel-like wire of diameter d along the backbone, kg.
    pub fn wire_mass(&self, density: f64) -> f64 {
        let area = std::f64::consts::PI * self.sphere_diameter.powi(2) / 4.0;
        density * area * self.backbone_length()
    }

    /// Builds the spheres on the backbone.
    pub fn build(&self) -> Result<StapleShape, GeometryError> {
        self.validate()?;
        let half = 0.5 * self.crown_length;
        let theta = self.theta_deg.to_radians();
        let c1 = Vector3::new(-half, 0.0, 0.0);
        let c2 = Vector3::new(half, 0.0, 0.0);
        // Interior angle θ at each corner: the leg leaves corner 1 towards +x·cosθ, −y·sinθ.
        let tip1 = c1 + self.leg_length * Vector3::new(theta.cos(), -theta.sin(), 0.0);
        let tip2 = c2 + self.leg_length * Vector3::new(-theta.cos(), -theta.sin(), 0.0);
        let (nl, nc) = (self.leg_bonds(), self.crown_bonds());
        let mut points = Vec::with_capacity(2 * nl + nc + 1);
        for (a, b, n) in [(tip1, c1, nl), (c1, c2, nc), (c2, tip2, nl)] {
            for k in 0..n {
                points.push(a + (b - a) * (k as f64 / n as f64));
            }
        }
        points.push(tip2);
        let centre = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
        for p in &mut points {
            *p -= centre;
        }
        let bond_rest_lengths = points.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
        let last = points.len() - 1;
        Ok(StapleShape {
            geometry: *self,
            sphere_positions: points,
            leg1_tip: 0,
            corner1: nl,
            corner2: nl + nc,
            leg2_tip: last,
            bond_rest_lengths,
        })
    }
}

impl StapleShape {
    /// Number of spheres.
    pub fn sphere_count(&self) -> usize {
        self.sphere_positions.len()
    }

    /// Number of bonds (consecutive spheres).
    pub fn bond_count(&self) -> usize {
        self.sphere_positions.len() - 1
    }

    /// Sphere indices of the crown, corners included.
    pub fn crown(&self) -> std::ops::RangeInclusive<usize> {
        self.corner1..=self.corner2
    }

    /// Sphere indices of leg 1, from its tip to corner 1 inclusive.
    pub fn leg1(&self) -> std::ops::RangeInclusive<usize> {
        self.leg1_tip..=self.corner1
    }

    /// Sphere indices of leg 2, from corner 2 to its tip inclusive.
    pub fn leg2(&self) -> std::ops::RangeInclusive<usize> {
        self.corner2..=self.leg2_tip
    }

    /// The four backbone vertices (leg-1 tip, corner 1, corner 2, leg-2 tip) in the body frame, m.
    pub fn backbone_vertices(&self) -> [Vector3<f64>; 4] {
        [
            self.sphere_positions[self.leg1_tip],
            self.sphere_positions[self.corner1],
            self.sphere_positions[self.corner2],
            self.sphere_positions[self.leg2_tip],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_staple_has_54_spheres_and_53_bonds() {
        let s = StapleGeometry::default().build().unwrap();
        assert_eq!(s.sphere_count(), 54);
        assert_eq!(s.bond_count(), 53);
        assert_eq!((s.corner1, s.corner2, s.leg2_tip), (13, 40, 53));
    }

    #[test]
    fn segment_lengths_are_exact_and_spacing_adjusted() {
        for theta in [20.0, 90.0, 135.0] {
            let g = StapleGeometry {
                theta_deg: theta,
                ..Default::default()
            };
            let s = g.build().unwrap();
            let [t1, c1, c2, t2] = s.backbone_vertices();
            assert!(((c2 - c1).norm() - g.crown_length).abs() < 1e-15);
            assert!(((c1 - t1).norm() - g.leg_length).abs() < 1e-15);
            assert!(((t2 - c2).norm() - g.leg_length).abs() < 1e-15);
            let crown_spacing = g.crown_length / 27.0;
            assert!((s.bond_rest_lengths[20] - crown_spacing).abs() < 1e-15);
            assert!((s.bond_rest_lengths[0] - g.leg_length / 13.0).abs() < 1e-15);
        }
    }

    #[test]
    fn crown_leg_angle_is_theta() {
        for theta in [20.0_f64, 90.0, 160.0] {
            let s = StapleGeometry {
                theta_deg: theta,
                ..Default::default()
            }
            .build()
            .unwrap();
            let [t1, c1, c2, t2] = s.backbone_vertices();
            let a1 = (t1 - c1).angle(&(c2 - c1)).to_degrees();
            let a2 = (t2 - c2).angle(&(c1 - c2)).to_degrees();
            assert!((a1 - theta).abs() < 1e-9 && (a2 - theta).abs() < 1e-9);
            // planar, legs on the same side (−y) of the crown
            assert!(s.sphere_positions.iter().all(|p| p.z.abs() < 1e-15));
            assert!(t1.y < c1.y && t2.y < c2.y);
        }
    }

    #[test]
    fn centre_of_mass_at_origin() {
        let s = StapleGeometry {
            theta_deg: 20.0,
            ..Default::default()
        }
        .build()
        .unwrap();
        let c: Vector3<f64> = s.sphere_positions.iter().sum();
        assert!(c.norm() < 1e-15);
    }

    #[test]
    fn bad_geometry_is_rejected() {
        let g = StapleGeometry {
            leg_length: -1.0,
            ..Default::default()
        };
        assert_eq!(
            g.build().unwrap_err(),
            GeometryError::NonPositive {
                field: "leg_length",
                value: -1.0
            }
        );
        let g = StapleGeometry {
            theta_deg: 200.0,
            ..Default::default()
        };
        assert!(matches!(g.build(), Err(GeometryError::Angle(_))));
    }
}
