//! Adaptive staples (issue 19): each staple a rigid body until the loads on it would bend it
//! measurably, then a flexible chain of bonded spheres, rigid again once it has stayed quiet.
//!
//! A quasi-static pull loads few staples at a time: the hooks in the chains that carry the
//! force. The rest lie in the bed, where a rigid body costs a fraction of a chain of bonds;
//! frozen throughout, though, staples cannot open their hooks and the bundle pulls 1.4–2.9×
//! too strong (`docs/accuracy.md`, adaptive staples). The world steps multi-rate
//! ([`crate::multi_rate`]): every sphere's contacts on the contact step, rigid staples as
//! bodies, and only the flexible staples' bonds sub-stepped, so the cost follows the number of
//! flexible staples (`src/step/adaptive.rs`).
//!
//! The criterion is the deflection the present loads would cause in the wire: at each cut of
//! a staple (each bond), the internal force and moment the spheres on one side pass to the
//! other (their loads less their share of the staple's rigid acceleration, so a staple in free
//! flight or spinning freely carries none), split into bending and torsion, as the deflection
//! `(M_b/EI + M_t/GJ)·w²/2` of a leg of length w clamped at the cut. A staple turns flexible
//! when the largest deflection exceeds `flexible_above` wire diameters and rigid again after
//! `quiet_checks` checks in a row below `rigid_below` (hysteresis, so a staple near the
//! threshold does not flip every check) — below it in its loads and in the deflection its
//! bonds' stored elastic energy stands for, so that a staple is never frozen bent. The same
//! estimate serves both models: with the multi-rate step the world's sphere loads are the
//! contacts', gravity's and the walls', never the bonds' (those are internal to the staple
//! either way). It counts the whole load, the bed's own weight included: in a deep bed that
//! alone passes half a wire diameter for most staples (`make bench-pull`). The `load_change`
//! criterion ([`Criterion::LoadChange`], `load_change.rs`) counts only the change since the
//! staple was frozen; measured at 1,000 staples it saves more (3.3× against 2.4×) but starts
//! the pull too stiff at the same threshold, so `load` stays the default (`docs/accuracy.md`).
//!
//! Switching is the exact switch of [`crate::rigid`]: going flexible keeps every sphere's state
//! as its body placed it and the bonds resume from the deformation they had; going rigid
//! replaces the spheres' velocities by the rigid fit (momentum and angular momentum kept) and
//! reports the kinetic energy that dropped.

mod cut_loads;
mod load_change;

pub use cut_loads::{cut_deflection, cut_moments, load_deflection, stored_deflection};

use crate::particles::{Particles, Staples};
use crate::rigid::RigidBodies;
use nalgebra::Vector3;
use rayon::prelude::*;

/// What the switching thresholds measure.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// The deflection the staple's whole present load would cause.
    #[default]
    Load,
    /// The deflection the change of its load since it was frozen would cause.
    LoadChange,
}

impl Criterion {
    /// True for the default (so configurations without the field keep their hashes).
    pub fn is_load(&self) -> bool {
        *self == Criterion::Load
    }
}

/// When staples switch, in wire diameters of deflection and in checks.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveParams {
    /// A rigid staple turns flexible above this deflection, wire diameters.
    pub flexible_above: f64,
    /// A flexible staple is quiet below this deflection, wire diameters.
    pub rigid_below: f64,
    /// Checks in a row a flexible staple must stay quiet before it turns rigid.
    pub quiet_checks: u32,
    /// Steps between checks.
    pub check_every: u32,
    /// What the thresholds measure: `load` (the default) or `load_change`.
    #[serde(skip_serializing_if = "Criterion::is_load")]
    pub criterion: Criterion,
}

impl Default for AdaptiveParams {
    /// 0.5 and 0.25 wire diameters, from `docs/accuracy.md` (adaptive staples): 0.05 made
    /// every staple of a 100-staple pull flexible (a settled bed's median is ~0.2), 2 pulled
    /// 26 % too strong, 1 was 5–10 % strong on three beds out of three, 0.5 within −7 to +2 %
    /// (the multi-rate step's own −4 %) and +0.01 ± 0.22 in the quick scene's ⟨ln F_s⟩, all to
    /// u/L = 0.25; whole pulls to 0.5 peak 28 % strong, so no pipeline uses adaptive staples.
    fn default() -> Self {
        Self {
            flexible_above: 0.5,
            rigid_below: 0.25,
            quiet_checks: 20,
            check_every: 10,
            criterion: Criterion::Load,
        }
    }
}

impl AdaptiveParams {
    /// Checks the thresholds' order and signs.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.flexible_above > 0.0 && self.flexible_above.is_finite()) {
            return Err(format!(
                "flexible_above = {} must be a positive number of wire diameters",
                self.flexible_above
            ));
        }
        if !(self.rigid_below >= 0.0 && self.rigid_below <= self.flexible_above) {
            return Err(format!(
                "rigid_below = {} must lie in [0, flexible_above = {}]",
                self.rigid_below, self.flexible_above
            ));
        }
        if self.check_every == 0 {
            return Err("check_every must be at least 1 step".into());
        }
        Ok(())
    }
}

/// The state of a world of adaptive staples: a body for every staple (those of flexible
/// staples stale until they turn rigid again), which are flexible, and the counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Adaptive {
    /// When staples switch.
    pub params: AdaptiveParams,
    /// One body per staple; only the rigid staples' are current.
    pub bodies: RigidBodies,
    /// Per staple: simulated as a chain of bonded spheres now.
    pub flexible: Vec<bool>,
    /// Per staple: checks in a row it has been quiet (flexible staples).
    pub quiet: Vec<u32>,
    /// Bending stiffness EI and torsional stiffness GJ of the wire, N·m².
    pub wire_stiffness: (f64, f64),
    /// Wire diameter, m, and the lever arm of the deflection estimate (leg length), m.
    pub lengths: (f64, f64),
    /// Steps since the last check.
    pub since_check: u32,
    /// Switches from rigid to flexible so far.
    pub to_flexible: u64,
    /// Switches from flexible to rigid so far.
    pub to_rigid: u64,
    /// Kinetic energy dropped by the switches to rigid (deformation modes' share), J.
    pub kinetic_energy_dropped: f64,
    /// Per staple, the last check's deflections under its loads (with `load_change`: under
    /// the change of its loads since its reference) and from its bonds' stored energy
    /// (flexible staples; 0 for rigid ones), m (scratch, reused).
    pub deflection: Vec<(f64, f64)>,
    /// `load_change` only, per sphere: the reference moment at the cut after it (N·m) — for a
    /// rigid staple when it was frozen, in its body's frame; for a flexible one where its quiet
    /// stretch began, in the world's. Empty before the first check (and with `load`).
    pub reference: Vec<Vector3<f64>>,
    /// `load_change` only, per sphere: the last check's moment at the cut after it, N·m, in
    /// the world's frame (scratch, reused).
    pub moments: Vec<Vector3<f64>>,
}

impl Adaptive {
    /// Every staple of `p` rigid (its spheres placed from its new body, momentum kept);
    /// `ei`, `gj` the wire's stiffnesses (N·m²), `d` its diameter and `arm` the leg length (m).
    pub fn all_rigid(
        params: AdaptiveParams,
        staples: &Staples,
        p: &mut Particles,
        (ei, gj): (f64, f64),
        (d, arm): (f64, f64),
    ) -> Self {
        let (mut bodies, residual) = RigidBodies::from_spheres(staples, p);
        // Neighbour tests of a mixed world go by spheres, never by bodies' bounds.
        bodies.bounds.clear();
        Self {
            params,
            bodies,
            flexible: vec![false; staples.len()],
            quiet: vec![0; staples.len()],
            wire_stiffness: (ei, gj),
            lengths: (d, arm),
            since_check: 0,
            to_flexible: 0,
            to_rigid: 0,
            kinetic_energy_dropped: residual.kinetic_energy_lost,
            deflection: Vec::new(),
            reference: Vec::new(),
            moments: Vec::new(),
        }
    }

    /// Number of flexible staples now.
    pub fn flexible_count(&self) -> usize {
        self.flexible.iter().filter(|&&f| f).count()
    }

    /// The first half of a check: each staple's deflection under `force`, `torque` (N, N·m
    /// per sphere) and, for the flexible ones, the deflection their bonds' elastic energy
    /// `bond_energy(k)` (J) stands for ([`stored_deflection`]).
    pub fn assess(
        &mut self,
        staples: &Staples,
        p: &Particles,
        (force, torque): (&[Vector3<f64>], &[Vector3<f64>]),
        bond_energy: impl Fn(usize) -> f64 + Sync,
    ) {
        if self.params.criterion == Criterion::LoadChange {
            return self.assess_change(staples, p, (force, torque), bond_energy);
        }
        let (ei, gj) = self.wire_stiffness;
        let arm = self.lengths.1;
        let flexible = &self.flexible;
        (0..staples.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|k| {
                let r = staples.spheres(k);
                let load = load_deflection(
                    &p.position[r.clone()],
                    (&p.mass[r.clone()], &p.inertia[r.clone()]),
                    (&force[r.clone()], &torque[r]),
                    (ei, gj),
                    arm,
                );
                let stored = if flexible[k] {
                    stored_deflection(bond_energy(k), ei, arm)
                } else {
                    0.0
                };
                (load, stored)
            })
            .collect_into_vec(&mut self.deflection);
    }

    /// The second half of a check: the switches the last [`Adaptive::assess`] calls for
    /// (bodies refrozen, spheres placed). Returns the switches made.
    pub fn switch(&mut self, staples: &Staples, p: &mut Particles) -> usize {
        if self.params.criterion == Criterion::LoadChange {
            return self.switch_on_change(staples, p);
        }
        let d = self.lengths.0;
        let (up, down) = (self.params.flexible_above * d, self.params.rigid_below * d);
        let mut switches = 0;
        for k in 0..staples.len() {
            let (load, stored) = self.deflection[k];
            if self.flexible[k] {
                // Quiet: nothing outside bends it, and it has sprung back (a staple frozen
                // bent would keep that bend until it turned flexible again).
                let quiet = load < down && stored < down;
                self.quiet[k] = if quiet { self.quiet[k] + 1 } else { 0 };
                if self.quiet[k] >= self.params.quiet_checks {
                    self.freeze(staples, p, k);
                    switches += 1;
                }
            } else if load > up {
                self.release(staples, p, k);
                switches += 1;
            }
        }
        switches
    }

    /// Turns flexible staple `k` rigid: its body refit to its spheres as they are, the kinetic
    /// energy that drops counted.
    fn freeze(&mut self, staples: &Staples, p: &mut Particles, k: usize) {
        self.kinetic_energy_dropped += self.bodies.refreeze(staples, p, k);
        self.flexible[k] = false;
        self.quiet[k] = 0;
        self.to_rigid += 1;
    }

    /// Turns rigid staple `k` flexible: its spheres are placed from its body (velocities,
    /// spins and orientations included: the stepper leaves those behind), and the bonds take
    /// over there.
    fn release(&mut self, staples: &Staples, p: &mut Particles, k: usize) {
        self.bodies.place_staple(p, k, staples.spheres(k));
        self.flexible[k] = true;
        self.quiet[k] = 0;
        self.to_flexible += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thresholds_are_checked() {
        assert!(AdaptiveParams::default().validate().is_ok());
        let bad = AdaptiveParams {
            rigid_below: 0.1,
            flexible_above: 0.05,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().contains("rigid_below"));
        let bad = AdaptiveParams {
            check_every: 0,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
    }
}
