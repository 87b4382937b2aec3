//! Boundaries: box planes and vertical rods with prescribed motion.
//!
//! A boundary only answers "overlap, normal and surface velocity at this sphere"; the same
//! [`crate::contact::ContactLaw`] as between spheres turns that into a force (walls of infinite mass
//! and radius). Each boundary accumulates the total force it receives from the spheres.

pub mod cylinder;
pub mod motion;
pub mod plane;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use cylinder::Cylinder;
pub use motion::Motion;
pub use plane::Plane;

/// The geometric shape of a boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Shape {
    /// An infinite plane; spheres live on the side its normal points to.
    Plane(Plane),
    /// An infinite cylinder (rod); spheres live outside it.
    Cylinder(Cylinder),
}

/// Where a sphere touches a boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryContact {
    /// Overlap δ, m (positive in contact).
    pub overlap: f64,
    /// Unit normal pointing from the boundary into the sphere.
    pub normal: Vector3<f64>,
}

/// What a boundary is in the protocol: the stages find the walls they move or remove and the rods
/// they pull by this, never by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryRole {
    /// Not part of the protocol (test fixtures, hand-made scenes).
    #[default]
    Other,
    /// The container's bottom (vibrated with the side walls).
    Bottom,
    /// A side wall of the container (vibrated, removed before the pull).
    SideWall,
    /// A pulling rod.
    Rod,
}

impl BoundaryRole {
    /// Whether the boundary belongs to the container (bottom or side wall).
    pub fn is_container(self) -> bool {
        matches!(self, BoundaryRole::Bottom | BoundaryRole::SideWall)
    }

    /// The role of a boundary stored before roles were (by the names the stages gave them then).
    pub fn of_legacy_name(name: &str) -> Self {
        match name {
            "bottom" => BoundaryRole::Bottom,
            "x_min" | "x_max" | "y_min" | "y_max" => BoundaryRole::SideWall,
            n if n.starts_with("rod_") => BoundaryRole::Rod,
            _ => BoundaryRole::Other,
        }
    }
}

fn is_other(r: &BoundaryRole) -> bool {
    *r == BoundaryRole::Other
}

/// One boundary: a shape, its motion and whether it currently exists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    /// Name used in records (e.g. `bottom`, `rod_left_3`).
    pub name: String,
    /// Its part in the protocol (absent in states stored before roles: read by
    /// [`BoundaryRole::of_legacy_name`]).
    #[serde(default, skip_serializing_if = "is_other")]
    pub role: BoundaryRole,
    /// Shape at the motion's zero offset.
    pub shape: Shape,
    /// Prescribed motion.
    pub motion: Motion,
    /// A removed boundary (e.g. side walls before the pull) exerts no force.
    pub active: bool,
}

impl Boundary {
    /// A new active boundary with no part in the protocol ([`BoundaryRole::Other`]).
    pub fn new(name: impl Into<String>, shape: Shape, motion: Motion) -> Self {
        Self {
            name: name.into(),
            role: BoundaryRole::Other,
            shape,
            motion,
            active: true,
        }
    }

    /// This boundary with `role`.
    pub fn with_role(mut self, role: BoundaryRole) -> Self {
        self.role = role;
        self
    }

    /// Contact with a sphere of radius `r` at `x` at time `t` (s), if they overlap.
    #[inline]
    pub fn contact(&self, t: f64, x: &Vector3<f64>, r: f64) -> Option<BoundaryContact> {
        self.contact_displaced(&self.motion.offset(t), t, x, r)
    }

    /// [`Boundary::contact`] with the boundary's displacement at `t` already evaluated (it is
    /// the same for every sphere of a step: the stepper evaluates it once per step).
    #[inline]
    pub fn contact_displaced(
        &self,
        offset: &Vector3<f64>,
        t: f64,
        x: &Vector3<f64>,
        r: f64,
    ) -> Option<BoundaryContact> {
        match &self.shape {
            Shape::Plane(p) => p.contact(&(x - offset), r),
            Shape::Cylinder(c) => c.contact(&(x - offset), r, t),
        }
    }

    /// Whether a sphere of radius `r` at `x` could touch the boundary (displaced by `offset`)
    /// at time `t`: true whenever [`Boundary::contact_displaced`] would find an overlap, so a
    /// bounding sphere's false rules out everything inside it.
    #[inline]
    pub fn may_touch(&self, offset: &Vector3<f64>, t: f64, x: &Vector3<f64>, r: f64) -> bool {
        let x = x - offset;
        match &self.shape {
            Shape::Plane(p) => p.distance(&x) < r,
            Shape::Cylinder(c) => {
                let rod = c.radius_at(t);
                rod > 0.0 && c.radial(&x).norm_squared() < (rod + r) * (rod + r)
            }
        }
    }

    /// Signed distance of `x` from the boundary displaced by `offset`, m, for a plane; `None`
    /// for other shapes.
    #[inline]
    pub fn plane_distance(&self, offset: &Vector3<f64>, x: &Vector3<f64>) -> Option<f64> {
        match &self.shape {
            Shape::Plane(p) => Some(p.distance(&(x - offset))),
            Shape::Cylinder(_) => None,
        }
    }

    /// Whether a sphere of radius `r` centred anywhere on the segment from `a` to `b` could
    /// touch the boundary (displaced by `offset`) at time `t`: [`Boundary::may_touch`] for a
    /// capsule. A plane's distance is linear along the segment, so its least is at an end; a
    /// rod's radial offset is affine in the point, so its least is the distance from the axis
    /// to the segment's radial image.
    #[inline]
    pub fn capsule_may_touch(
        &self,
        offset: &Vector3<f64>,
        t: f64,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        r: f64,
    ) -> bool {
        let (a, b) = (a - offset, b - offset);
        match &self.shape {
            Shape::Plane(p) => p.distance(&a).min(p.distance(&b)) < r,
            Shape::Cylinder(c) => {
                let rod = c.radius_at(t);
                let (ra, rb) = (c.radial(&a), c.radial(&b));
                let zero = Vector3::zeros();
                rod > 0.0
                    && crate::rigid::segments::segment_distance2(&zero, &zero, &ra, &rb)
                        < (rod + r) * (rod + r)
            }
        }
    }

    /// Velocity of the boundary's surface at time `t`, m/s (rigid translation).
    #[inline]
    pub fn velocity(&self, t: f64) -> Vector3<f64> {
        self.motion.velocity(t)
    }
}
