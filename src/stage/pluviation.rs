//! Pluviation: staples dropped into the container from random non-overlapping positions (or
//! from positions the user gives) until the bed is at rest ([`super::settle::Settling`]).

use super::settle::{SettleRecord, Settling, bed_height};
use crate::boundary::Motion;
use crate::geometry::StapleGeometry;
use crate::scene::{Container, PlacementError, random_placements};
use crate::{Model, Placement, World};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A staple placed by hand: angle, centre-of-mass position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplicitStaple {
    /// Crown–leg angle θ, degrees.
    pub theta_deg: f64,
    /// Centre of mass, m.
    pub position: [f64; 3],
    /// Orientation quaternion (w, x, y, z) of the body frame (crown along x, legs towards −y).
    pub orientation: [f64; 4],
}

/// Parameters of a pluviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Pluviation {
    /// Number of random staples (paper: 1000); ignored when `initial` is given.
    pub staples: usize,
    /// Staple shape (θ and dimensions) of the random staples.
    pub staple: StapleGeometry,
    /// Staples placed by hand instead of at random.
    pub initial: Vec<ExplicitStaple>,
    /// Container (paper: 60 × 40 × 30 mm).
    pub container: Container,
    /// Top of the drop region above the bottom, m; 0 picks a column at 3 % solid fraction.
    pub drop_top: f64,
    /// Seed of the random placement.
    pub seed: u64,
    /// When the bed counts as settled, and the time limit (an error if reached).
    pub settling: Settling,
}

impl Default for Pluviation {
    fn default() -> Self {
        Self {
            staples: 1000,
            staple: StapleGeometry::default(),
            initial: Vec::new(),
            container: Container::default(),
            drop_top: 0.0,
            seed: 1,
            settling: Settling::default(),
        }
    }
}

/// What a pluviation records.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PluviationRecord {
    /// The settling history.
    pub settle: SettleRecord,
    /// Final bed height, m.
    pub bed_height: f64,
    /// Final packing fraction: sphere volume / (container area × bed height).
    pub packing_fraction: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Why a stage failed.
#[derive(Debug, thiserror::Error)]
pub enum PluviationError {
    /// The staples could not be placed.
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// Bad staple geometry.
    #[error(transparent)]
    Geometry(#[from] crate::geometry::staple::GeometryError),
    /// The bed did not settle in time.
    #[error(
        "pluviation did not settle within settling.max_time = {max_time} s: mean kinetic energy per \
         staple {kinetic:.3e} J, threshold {threshold:.3e} J; raise settling.max_time or settling.fraction"
    )]
    NotSettled {
        /// The limit, s.
        max_time: f64,
        /// Last mean kinetic energy per staple, J.
        kinetic: f64,
        /// The threshold, J.
        threshold: f64,
    },
}

impl Pluviation {
    /// Builds the world: staples above (and inside) the container, walls fixed.
    pub fn build(&self, model: Model) -> Result<World, PluviationError> {
        let shape = self.staple.build()?;
        let mut shapes = vec![shape.clone()];
        let mut hand: Vec<(crate::geometry::StapleShape, Placement)> = Vec::new();
        for s in &self.initial {
            let g = StapleGeometry {
                theta_deg: s.theta_deg,
                ..self.staple
            };
            let sh = g.build()?;
            let [w, x, y, z] = s.orientation;
            let q = UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z));
            hand.push((sh.clone(), Placement::at_rest(Vector3::from(s.position), q)));
            shapes.push(sh);
        }
        let dt = crate::timestep::default_dt(&model, &shapes);
        let mut world = World::new(model, dt, 0.25 * self.staple.sphere_diameter);
        if !hand.is_empty() {
            for (sh, p) in &hand {
                world.add_staple(sh, p);
            }
        } else {
            let c = &self.container;
            let solid = self.staples as f64 * shape.sphere_count() as f64 * std::f64::consts::PI
                / 6.0
                * self.staple.sphere_diameter.powi(3);
            let top = if self.drop_top > 0.0 {
                self.drop_top
            } else {
                (solid / (0.03 * c.length * c.width)).max(c.height)
            };
            let margin = 0.3e-3;
            let lo = Vector3::new(-0.5 * c.length + margin, -0.5 * c.width + margin, margin);
            let hi = Vector3::new(0.5 * c.length - margin, 0.5 * c.width - margin, top);
            for p in random_placements(&shape, self.staples, lo, hi, 1e-5, self.seed)? {
                world.add_staple(&shape, &p);
            }
        }
        for b in self.container.boundaries(Motion::Fixed) {
            world.add_boundary(b);
        }
        Ok(world)
    }

    /// Runs `world` until the bed settles; returns the record.
    pub fn settle(&self, world: &mut World) -> Result<PluviationRecord, PluviationError> {
        let mut stepper = crate::Stepper::new(world);
        let start = world.step;
        let settle = self.settling.run(world, &mut stepper);
        if !settle.settled {
            return Err(PluviationError::NotSettled {
                max_time: self.settling.max_time,
                kinetic: settle
                    .kinetic_per_staple
                    .last()
                    .copied()
                    .unwrap_or(f64::NAN),
                threshold: settle.threshold,
            });
        }
        let height = bed_height(world);
        let c = &self.container;
        let solid: f64 = world
            .particles
            .radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        Ok(PluviationRecord {
            settle,
            bed_height: height,
            packing_fraction: solid / (c.length * c.width * height),
            steps: world.step - start,
        })
    }
}
