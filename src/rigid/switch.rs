//! Switching a world between flexible and rigid staples at a stage boundary.

use super::{ConversionResidual, RigidBodies, StapleModel};
use crate::timestep::{DEFAULT_REFERENCE_SPEED, limits};
use crate::world::World;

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
    /// staples, the smaller of bond and contact for flexible ones. Going rigid returns what the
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
            let l = limits(&self.model, &self.staples.shapes, DEFAULT_REFERENCE_SPEED);
            let critical = match model {
                StapleModel::Rigid => l.contact,
                StapleModel::Flexible => l.critical(),
            };
            self.dt = self.model.params.time_step_fraction * critical;
        }
        // Forces from the other model (bond forces in particular) are not this model's.
        self.forces_current = false;
        residual
    }
}
