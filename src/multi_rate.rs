//! Multi-rate steps for flexible staples (issue 19): the contacts on their own step, the bonds
//! sub-stepped inside it.
//!
//! A flexible staple's step is bound by its stiffest bond mode, an axial vibration of a few
//! spheres, about 4.7× faster than the sphere–sphere contact the rigid staples' step resolves
//! (`src/timestep.rs`). With `bond_substeps` = n > 1, a step of the world is the impulse form
//! of velocity Verlet split by force (r-RESPA, Tuckerman, Berne & Martyna 1992):
//!
//! 1. half kick of dt/2 by the slow forces (gravity, drag, external loads, sphere pairs, walls
//!    and rods) evaluated at the step's start;
//! 2. n position-Verlet steps of h = dt/n under the bond forces alone (drift h/2, kick h,
//!    drift h/2), staple by staple (a bond never joins two staples, so each run of staples is
//!    integrated on its own, in cache);
//! 3. the slow forces at the new positions, and their closing half kick of dt/2.
//!
//! It is symplectic and time-reversible like the single-rate step (a symmetric splitting of
//! symplectic parts), and second-order accurate. The contacts now see a step n
//! times longer, capped at the rigid staples' step ([`crate::timestep::multi_rate_dt`]); what
//! that costs in accuracy is measured like every other knob (`docs/accuracy.md`: right on the
//! hooked pair and the quick scene, 7–21 % weaker 100-staple pulls, so not shipped).
//! `world.force` and `world.torque` then hold the slow loads only (the bonds' are recomputed
//! from the positions at every step, so a checkpoint resumes bit for bit).

use crate::timestep::dt_for;
use crate::world::World;

impl World {
    /// Sets the bond sub-steps per contact step (1: the single-rate step) and the time step to
    /// match; nothing changes if the world already has `substeps`.
    pub fn set_bond_substeps(&mut self, substeps: u32) {
        if self.model.params.bond_substeps == substeps {
            return;
        }
        self.model.params.bond_substeps = substeps;
        if !self.staples.shapes.is_empty() {
            self.dt = dt_for(&self.model, &self.staples.shapes, self.staple_model());
        }
        // The stored loads were the other scheme's (bonds included, or not).
        self.forces_current = false;
    }

    /// True when the world's steps are multi-rate: flexible staples with bond sub-steps.
    pub fn is_multi_rate(&self) -> bool {
        self.rigid.is_none() && self.model.params.bond_substeps > 1
    }
}
