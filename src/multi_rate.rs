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

impl World {
    /// Makes every staple an adaptive one ([`crate::adaptive`]), rigid to begin with, on the
    /// multi-rate step of `substeps` bond sub-steps (at least 2: the rigid staples' contact
    /// step is what makes adaptive staples cheap). Returns the kinetic energy the rigid fit
    /// dropped, J. Flexible staples only (a rigid world is made flexible first by the caller).
    pub fn make_adaptive(
        &mut self,
        params: crate::adaptive::AdaptiveParams,
        substeps: u32,
    ) -> Result<f64, String> {
        params.validate()?;
        if self.rigid.is_some() {
            return Err("adaptive staples start from flexible ones".into());
        }
        if substeps < 2 {
            return Err(format!(
                "adaptive staples step multi-rate: bond_substeps = {substeps} must be 2 or more"
            ));
        }
        let Some(shape) = self.staples.shapes.first() else {
            return Err("adaptive staples need staples".into());
        };
        let g = shape.geometry;
        let second_moment = std::f64::consts::PI * g.sphere_diameter.powi(4) / 64.0;
        let wire = (
            self.model.youngs_modulus * second_moment,
            self.model.shear_modulus * 2.0 * second_moment,
        );
        self.set_bond_substeps(substeps);
        let a = crate::adaptive::Adaptive::all_rigid(
            params,
            &self.staples,
            &mut self.particles,
            wire,
            (g.sphere_diameter, g.leg_length),
        );
        let dropped = a.kinetic_energy_dropped;
        self.adaptive = Some(a);
        // The step is the rigid staples' contact step: their skin (the result is the same).
        self.skin = g.sphere_diameter * crate::rigid::RIGID_SKIN_DIAMETERS;
        self.forces_current = false;
        Ok(dropped)
    }
}
