//! Switching a world between flexible and rigid staples at a stage boundary.

use super::{ConversionResidual, RigidBodies, StapleModel};
use crate::timestep::dt_for;
use crate::world::World;

/// Neighbour skin of flexible staples, sphere diameters (the pluviation's default).
pub const FLEXIBLE_SKIN_DIAMETERS: f64 = 0.25;

/// Neighbour skin of rigid staples, sphere diameters. Their step is ~4.7x longer, so spheres
/// cross a skin in fewer steps; on a vibrating 1,000-staple bed 0.5 d halved the rebuilds and
/// ran 1.2x faster than 0.25 d (`tangle bench speed --skin`); for flexible staples it was no
/// faster. The skin changes the cost, never the result: touching pairs are listed either way.
pub const RIGID_SKIN_DIAMETERS: f64 = 0.5;

impl World {
    /// The staple model the world is stepped with.
    pub fn staple_model(&self) -> StapleModel {
        if self.rigid.is_some() {
            StapleModel::Rigid
        } else {
            StapleModel::Flexible
        }
    }

    /// Switches to `model` (nothing happens if the world already uses it) and sets the time
    /// step to the model's fraction of the new critical step: the contact limit for rigid
    /// staples, the smaller of bond and contact for flexible ones. The neighbour skin becomes
    /// [`RIGID_SKIN_DIAMETERS`] or [`FLEXIBLE_SKIN_DIAMETERS`] sphere diameters. Going rigid returns what the
    /// rigid fit changed; going flexible is exact (the spheres already sit where the bodies put
    /// them).
    pub fn set_staple_model(&mut self, model: StapleModel) -> Option<ConversionResidual> {
        if model == self.staple_model() {
            return None;
        }
        let residual = match model {
            StapleModel::Rigid => {
                let (bodies, residual) =
                    RigidBodies::from_spheres(&self.staples, &mut self.particles);
                self.rigid = Some(bodies);
                Some(residual)
            }
            StapleModel::Flexible => {
                self.rigid = None;
                None
            }
        };
        if !self.staples.shapes.is_empty() {
            self.dt = dt_for(&self.model, &self.staples.shapes, model);
            let d = self.staples.shapes[0].geometry.sphere_diameter;
            self.skin = d * match model {
                StapleModel::Rigid => RIGID_SKIN_DIAMETERS,
                StapleModel::Flexible => FLEXIBLE_SKIN_DIAMETERS,
            };
        }
        // Forces from the other model (bond forces in particular) are not this model's.
        self.forces_current = false;
        residual
    }
}
