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
//! alone passes half a wire diameter for most staples (`make bench-pull`), which is what a
//! criterion on the change of load since freezing would avoid.
//!
//! Switching is the exact switch of [`crate::rigid`]: going flexible keeps every sphere's state
//! as its body placed it and the bonds resume from the deformation they had; going rigid
//! replaces the spheres' velocities by the rigid fit (momentum and angular momentum kept) and
//! reports the kinetic energy that dropped.

use crate::particles::{Particles, Staples};
use crate::rigid::RigidBodies;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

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
    /// Per staple, the last check's deflections under its loads and from its bonds' stored
    /// energy (flexible staples; 0 for rigid ones), m (scratch, reused).
    pub deflection: Vec<(f64, f64)>,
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
                    self.kinetic_energy_dropped += self.bodies.refreeze(staples, p, k);
                    self.flexible[k] = false;
                    self.quiet[k] = 0;
                    self.to_rigid += 1;
                    switches += 1;
                }
            } else if load > up {
                // Its spheres are placed from its body (velocities, spins and orientations
                // included: the stepper leaves those behind), and the bonds take over there.
                self.bodies.place_staple(p, k, staples.spheres(k));
                self.flexible[k] = true;
                self.quiet[k] = 0;
                self.to_flexible += 1;
                switches += 1;
            }
        }
        switches
    }
}

/// The tip deflection (m) of a cantilever of length `arm` (m) and bending stiffness `ei`
/// (N·m²) that holds elastic energy `energy` (J): U = 3·EI·δ²/(2·arm³). It puts a staple's
/// stored bond energy on the scale of the load criterion.
pub fn stored_deflection(energy: f64, ei: f64, arm: f64) -> f64 {
    (2.0 * energy.max(0.0) * arm.powi(3) / (3.0 * ei)).sqrt()
}

/// The largest deflection (m) the loads `force`, `torque` (N, N·m) on a chain of spheres at
/// `position` (m) with masses and spin inertias `mass` (kg, kg·m²), in wire order, would cause
/// at any cut between consecutive spheres: the internal moment there, split into bending and
/// torsion about the cut's axis, as the deflection `(M_b/EI + M_t/GJ)·arm²/2` of a cantilever
/// of length `arm` (m). Each sphere's load is taken less its share of the chain's rigid
/// acceleration (the centre's and the angular one about it; centripetal terms neglected, as
/// in a quasi-static bed), so a chain in free motion carries no internal load.
pub fn load_deflection(
    position: &[Vector3<f64>],
    (mass, spin_inertia): (&[f64], &[f64]),
    (force, torque): (&[Vector3<f64>], &[Vector3<f64>]),
    (ei, gj): (f64, f64),
    arm: f64,
) -> f64 {
    let n = position.len();
    if n < 2 {
        return 0.0;
    }
    let total: f64 = mass.iter().sum();
    let centre = position
        .iter()
        .zip(mass)
        .map(|(x, m)| x * *m)
        .sum::<Vector3<f64>>()
        / total;
    let load: Vector3<f64> = force.iter().sum();
    let mut moment = Vector3::zeros();
    let mut tensor = Matrix3::zeros();
    for i in 0..n {
        let r = position[i] - centre;
        moment += r.cross(&force[i]) + torque[i];
        tensor += Matrix3::identity() * (mass[i] * r.norm_squared() + spin_inertia[i])
            - (r * r.transpose()) * mass[i];
    }
    let acceleration = load / total;
    let alpha = tensor
        .try_inverse()
        .map(|inv| inv * moment)
        .unwrap_or_else(Vector3::zeros);
    let (mut sum_f, mut sum_xf, mut sum_t) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    let mut worst = 0.0f64;
    for j in 0..n - 1 {
        let r = position[j] - centre;
        let f = force[j] - mass[j] * (acceleration + alpha.cross(&r));
        sum_f += f;
        sum_xf += r.cross(&f);
        sum_t += torque[j] - spin_inertia[j] * alpha;
        // Moment about the cut, halfway to the next sphere, of everything before it.
        let cut = 0.5 * (position[j] + position[j + 1]) - centre;
        let m = sum_xf - cut.cross(&sum_f) + sum_t;
        let axis = (position[j + 1] - position[j]).normalize();
        let twist = m.dot(&axis);
        let bend = (m - twist * axis).norm();
        worst = worst.max((bend / ei + twist.abs() / gj) * 0.5 * arm * arm);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight chain of `n` unit-spaced spheres along x, unit masses and spin inertias.
    fn chain(n: usize) -> (Vec<Vector3<f64>>, Vec<f64>, Vec<f64>) {
        let x = (0..n).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        (x, vec![1.0; n], vec![0.1; n])
    }

    #[test]
    fn a_chain_in_free_motion_carries_no_internal_load() {
        // Gravity alone (every sphere's weight) and a torque that spins the chain up: the
        // loads are the rigid acceleration's, so no cut passes any moment.
        let (x, m, i_s) = chain(9);
        let g = Vector3::new(0.0, -3.0, -9.81);
        let f: Vec<_> = m.iter().map(|m| g * *m).collect();
        let t = vec![Vector3::zeros(); 9];
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (1.0, 1.0), 1.0);
        assert!(d < 1e-12, "{d:e}");
        // Loads that spin it up about its centre as a whole (each sphere's share of one
        // angular acceleration): no cut passes a moment either.
        let alpha = Vector3::new(0.0, 0.0, 2.0);
        let c = Vector3::new(4.0, 0.0, 0.0);
        let f: Vec<_> = x
            .iter()
            .zip(&m)
            .map(|(x, m)| alpha.cross(&(x - c)) * *m)
            .collect();
        let t: Vec<_> = i_s.iter().map(|i| alpha * *i).collect();
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (1.0, 1.0), 1.0);
        assert!(d < 1e-12, "{d:e}");
    }

    #[test]
    fn three_point_bending_gives_the_beam_moment_at_the_middle() {
        // Forces F/2 up at both ends and F down in the middle of a chain of length L = 8: the
        // largest moment is F·L/4, at the cuts beside the middle sphere (half a spacing off:
        // F/2·(L/2 − 1/2)); bending only, so the deflection is M/EI·arm²/2.
        let (x, m, i_s) = chain(9);
        let big_f = 2.0e-3;
        let mut f = vec![Vector3::zeros(); 9];
        f[0].y = 0.5 * big_f;
        f[8].y = 0.5 * big_f;
        f[4].y = -big_f;
        let t = vec![Vector3::zeros(); 9];
        let (ei, gj, arm) = (3.0e-4, 2.0e-4, 0.5);
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (ei, gj), arm);
        let moment = 0.5 * big_f * 3.5;
        let expected = moment / ei * 0.5 * arm * arm;
        assert!((d - expected).abs() < 1e-12 * expected, "{d} vs {expected}");
    }

    #[test]
    fn a_twisting_couple_is_torsion_against_gj() {
        // Torques ±τ about the chain's axis at its ends: every cut carries the twist τ.
        let (x, m, i_s) = chain(5);
        let f = vec![Vector3::zeros(); 5];
        let mut t = vec![Vector3::zeros(); 5];
        t[0].x = 1e-3;
        t[4].x = -1e-3;
        let (ei, gj, arm) = (5.0, 2.0, 1.0);
        let d = load_deflection(&x, (&m, &i_s), (&f, &t), (ei, gj), arm);
        assert!((d - 1e-3 / gj * 0.5).abs() < 1e-15, "{d}");
    }

    #[test]
    fn stored_energy_maps_back_to_the_cantilever_deflection() {
        // A cantilever of stiffness 3EI/L³ bent by δ holds 3EI·δ²/(2L³).
        let (ei, arm, delta): (f64, f64, f64) = (3.9e-7, 5.78e-3, 2.0e-5);
        let energy = 3.0 * ei * delta * delta / (2.0 * arm.powi(3));
        assert!((stored_deflection(energy, ei, arm) - delta).abs() < 1e-15);
        assert_eq!(stored_deflection(-1e-30, ei, arm), 0.0);
    }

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
