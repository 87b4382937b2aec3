//! Letting a bed come to rest: the kinetic-energy criterion shared by the stages.
//!
//! A bed is at rest once the mean kinetic energy per staple (translational + rotational over its
//! spheres) stays below `fraction`·m·g·d — m the staple mass, d the sphere diameter: the energy of
//! lifting a staple by that fraction of one wire thickness — at `checks` consecutive checks
//! `check_interval` steps apart. A pluviation is not called settled before its highest sphere
//! could have fallen to the bottom (sqrt(2h/g)): staples released at rest are calm at first.

use crate::{Stepper, World};
use serde::{Deserialize, Serialize};

/// Settling criterion and time limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settling {
    /// Threshold as a fraction of m·g·d per staple.
    pub fraction: f64,
    /// Steps between checks.
    pub check_interval: u64,
    /// Consecutive checks below the threshold needed.
    pub checks: u32,
    /// Simulated-time limit of this settling phase, s.
    pub max_time: f64,
}

impl Default for Settling {
    fn default() -> Self {
        Self {
            fraction: 1e-3,
            check_interval: 2000,
            checks: 5,
            max_time: 2.0,
        }
    }
}

/// The settling history and its outcome.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SettleRecord {
    /// Check times, s.
    pub time: Vec<f64>,
    /// Mean kinetic energy per staple at each check, J.
    pub kinetic_per_staple: Vec<f64>,
    /// Bed height at each check, m.
    pub bed_height: Vec<f64>,
    /// Threshold used, J.
    pub threshold: f64,
    /// True if the criterion was met before the time limit.
    pub settled: bool,
    /// The numerical failure that stopped it, if any.
    #[serde(skip)]
    pub failure: Option<crate::watch::Failure>,
}

/// Height below which 95 % of the spheres' tops lie, m (robust to a few staples perched high).
pub fn bed_height(world: &World) -> f64 {
    let p = &world.particles;
    if p.is_empty() {
        return 0.0;
    }
    let mut tops: Vec<f64> = (0..p.len())
        .map(|i| p.position[i].z + p.radius[i])
        .collect();
    tops.sort_by(f64::total_cmp);
    tops[((tops.len() - 1) as f64 * 0.95).round() as usize]
}

/// Mean kinetic energy (translational + rotational) per staple, J.
pub fn kinetic_per_staple(world: &World) -> f64 {
    crate::energy::kinetic_energy(world) / world.staples.len().max(1) as f64
}

impl Settling {
    /// Steps `world` until it is at rest or `max_time` has passed since the call.
    pub fn run(&self, world: &mut World, stepper: &mut Stepper) -> SettleRecord {
        self.run_at_least(world, stepper, 0.0)
    }

    /// [`Settling::run`], but never calling the bed settled before `min_time` (s) has passed: a
    /// bed that starts at rest in mid-air is calm for a few checks before it has fallen.
    pub fn run_at_least(
        &self,
        world: &mut World,
        stepper: &mut Stepper,
        min_time: f64,
    ) -> SettleRecord {
        let mut rec = SettleRecord::default();
        let start = world.time;
        self.run_resumable(world, stepper, min_time, start, &mut rec, |_, _| true);
        rec
    }

    /// The threshold of the criterion in `world`, J per staple.
    pub fn threshold(&self, world: &World) -> f64 {
        let staple_mass = if world.staples.is_empty() {
            0.0
        } else {
            world.particles.mass[world.staples.spheres(0)].iter().sum()
        };
        let d = 2.0 * world.particles.radius.first().copied().unwrap_or(0.0);
        self.fraction * staple_mass * world.model.params.gravity.max(1e-12) * d
    }

    /// Settles `world` from `start` (s, when the settling began) into `rec`, or continues a
    /// settling whose checks so far are in `rec`, calling `on_check(world, rec)` after every
    /// check that did not end it: a point it can be saved at and continued from. `on_check`
    /// returning false stops it there (returns false, `world` and `rec` consistent).
    pub fn run_resumable(
        &self,
        world: &mut World,
        stepper: &mut Stepper,
        min_time: f64,
        start: f64,
        rec: &mut SettleRecord,
        mut on_check: impl FnMut(&World, &SettleRecord) -> bool,
    ) -> bool {
        let threshold = self.threshold(world);
        rec.threshold = threshold;
        let end = start + self.max_time;
        let may_settle = |t: f64| t - start >= min_time;
        // Consecutive calm checks so far (none for a fresh start).
        let mut calm = rec
            .time
            .iter()
            .zip(&rec.kinetic_per_staple)
            .rev()
            .take_while(|(t, ke)| **ke < threshold && may_settle(**t))
            .count() as u32;
        while world.time < end {
            stepper.run(world, self.check_interval.max(1));
            if let Some(f) = stepper.take_failure() {
                rec.failure = Some(f);
                return true;
            }
            let ke = kinetic_per_staple(world);
            rec.time.push(world.time);
            rec.kinetic_per_staple.push(ke);
            rec.bed_height.push(bed_height(world));
            calm = if ke < threshold && may_settle(world.time) {
                calm + 1
            } else {
                0
            };
            if calm >= self.checks {
                rec.settled = true;
                return true;
            }
            if world.time < end && !on_check(world, rec) {
                return false;
            }
        }
        true
    }
}
