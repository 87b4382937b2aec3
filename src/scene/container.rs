//! The paper's open box: a bottom and four side walls (60 × 40 × 30 mm by default).

use crate::boundary::{Boundary, BoundaryRole, Motion, Plane, Shape};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// An open rectangular container centred on x = y = 0 with its bottom at z = 0, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Container {
    /// Inner length along x, m (paper: 60 mm).
    pub length: f64,
    /// Inner width along y, m (paper: 40 mm).
    pub width: f64,
    /// Wall height, m (paper: 30 mm); spheres above it are not contained.
    pub height: f64,
}

impl Default for Container {
    fn default() -> Self {
        Self {
            length: 60e-3,
            width: 40e-3,
            height: 30e-3,
        }
    }
}

impl Container {
    /// Bottom and side walls as boundaries, all moving with `motion`, in the order
    /// bottom, x_min, x_max, y_min, y_max.
    pub fn boundaries(&self, motion: Motion) -> Vec<Boundary> {
        let (hx, hy) = (0.5 * self.length, 0.5 * self.width);
        [
            ("bottom", Vector3::zeros(), Vector3::z()),
            ("x_min", Vector3::new(-hx, 0.0, 0.0), Vector3::x()),
            ("x_max", Vector3::new(hx, 0.0, 0.0), -Vector3::x()),
            ("y_min", Vector3::new(0.0, -hy, 0.0), Vector3::y()),
            ("y_max", Vector3::new(0.0, hy, 0.0), -Vector3::y()),
        ]
        .into_iter()
        .map(|(name, p, n)| {
            let role = if name == "bottom" {
                BoundaryRole::Bottom
            } else {
                BoundaryRole::SideWall
            };
            Boundary::new(name, Shape::Plane(Plane::new(p, n)), motion).with_role(role)
        })
        .collect()
    }

    /// True if a sphere of radius `r` at `x` lies inside the walls and below the rim, allowing a
    /// contact overlap of up to 5 % of r (pressed against a wall is still inside).
    pub fn contains(&self, x: &Vector3<f64>, r: f64) -> bool {
        let slack = 0.05 * r;
        x.x.abs() <= 0.5 * self.length - r + slack
            && x.y.abs() <= 0.5 * self.width - r + slack
            && x.z >= r - slack
            && x.z <= self.height
    }
}
