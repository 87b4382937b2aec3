//! Strength values of a force–extension curve: local peaks followed by a drop (paper: 10 %).
//!
//! The rule, with drop fraction δ and force floor F₀ ([`PeakRule`]):
//! - *Armed*, the candidate peak is the highest force since arming (only a strictly higher
//!   value replaces it, so a plateau counts once). When the force falls below (1 − δ) × the
//!   candidate, the candidate is one strength value if it is at least F₀, and the detector is
//!   disarmed, whatever the candidate's size.
//! - *Disarmed*, the trough follows the force down. The detector re-arms only once the force
//!   has risen from the trough by δ × max(trough, F₀): by the same relative amount that makes a
//!   drop, and never by less than δ·F₀, so noise on a slow decline or on a tail near zero
//!   (where a relative rise is no rise at all) never starts a new peak.
//! - F₀ = max(`floor_fraction` × the curve's maximum, `floor_force`): nothing below it is a
//!   strength value (after failure the rods drag through loose staples, and those tiny teeth
//!   would pull ⟨ln F_s⟩ down by units and inflate σ).
//!
//! A rise at the end without a drop is not a peak. The minimum of a peak is the lowest force
//! between it and the next peak (or the end). The samples should be the mean force over each
//! sampling interval, as the pull records them ([`crate::stage::PullRecord::force`]), not
//! instantaneous values. A pull's first sample is an instant (no interval before it): the
//! pull's curves go through [`PeakRule::find_in_pull`] and [`pull_max_force`], which start at
//! its second.

/// One detected peak and the minimum that follows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Sample index of the peak.
    pub index: usize,
    /// Peak force, N.
    pub force: f64,
    /// Lowest force after the drop, before the next peak starts, N.
    pub minimum: f64,
}

/// Parameters of peak detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakRule {
    /// Relative drop δ that confirms a peak, and the relative rise that re-arms (paper: 0.1).
    pub drop: f64,
    /// Floor as a fraction of the curve's largest force.
    pub floor_fraction: f64,
    /// Absolute floor, N (the analysis uses a few staple weights).
    pub floor_force: f64,
}

/// Default drop δ (the paper's 10 %).
pub const DEFAULT_DROP: f64 = 0.1;

/// Default floor fraction of the curve's maximum.
pub const DEFAULT_FLOOR_FRACTION: f64 = 0.05;

/// Staple weights m·g in the analysis' default absolute floor: below two staple weights the
/// rods are dragging a loose staple or two along the floor (friction μ·m·g each), not pulling
/// a bundle apart (a 16-staple θ = 20° bundle before vibration stays below it throughout).
pub const FLOOR_STAPLE_WEIGHTS: f64 = 2.0;

impl Default for PeakRule {
    fn default() -> Self {
        Self {
            drop: DEFAULT_DROP,
            floor_fraction: DEFAULT_FLOOR_FRACTION,
            floor_force: 0.0,
        }
    }
}

impl PeakRule {
    /// The paper's 10 % rule with the default floor fraction and an absolute floor of
    /// [`FLOOR_STAPLE_WEIGHTS`] times `staple_weight` (N).
    pub fn with_staple_weight(staple_weight: f64) -> Self {
        Self {
            floor_force: FLOOR_STAPLE_WEIGHTS * staple_weight,
            ..Self::default()
        }
    }

    /// The floor F₀ for a curve `force`, N.
    pub fn floor(&self, force: &[f64]) -> f64 {
        let max = force
            .iter()
            .copied()
            .filter(|f| f.is_finite())
            .fold(0.0, f64::max);
        (self.floor_fraction * max).max(self.floor_force)
    }

    /// The peaks of `force` under this rule.
    pub fn find(&self, force: &[f64]) -> Vec<Peak> {
        let floor = self.floor(force);
        let mut found: Vec<(usize, f64)> = Vec::new();
        // Non-finite samples are skipped (every comparison with NaN is false).
        let Some(start) = force.iter().position(|f| f.is_finite()) else {
            return Vec::new();
        };
        let first = force[start];
        let mut armed = true;
        let mut cand = (start, first);
        let mut trough = first;
        for (k, &f) in force.iter().enumerate().skip(start + 1) {
            if armed {
                if f > cand.1 {
                    cand = (k, f);
                } else if f < (1.0 - self.drop) * cand.1 {
                    if cand.1 >= floor && cand.1 > 0.0 {
                        found.push(cand);
                    }
                    armed = false;
                    trough = f;
                }
            } else if f < trough {
                trough = f;
            } else if f - trough >= self.drop * trough.max(floor) && f > trough {
                armed = true;
                cand = (k, f);
            }
        }
        found
            .iter()
            .enumerate()
            .map(|(n, &(index, value))| {
                let end = found.get(n + 1).map_or(force.len(), |p| p.0);
                let minimum = force[index + 1..end]
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min);
                Peak {
                    index,
                    force: value,
                    minimum,
                }
            })
            .collect()
    }
}

/// Samples at the start of a pull's force record that are instants, not interval means
/// ([`crate::stage::PullRecord::force`]): one rattle of a contact there was once a pull's
/// largest force (7× the rest of the curve) and first strength value, and doubled its floor.
pub const PULL_INSTANT_SAMPLES: usize = 1;

/// The samples of a pull's force record that are interval means (all of them when the record
/// has only its first).
fn interval_samples(force: &[f64]) -> (usize, &[f64]) {
    if force.len() > PULL_INSTANT_SAMPLES {
        (PULL_INSTANT_SAMPLES, &force[PULL_INSTANT_SAMPLES..])
    } else {
        (0, force)
    }
}

impl PeakRule {
    /// The peaks of a pull's force record (floor and detection over its interval means, from
    /// the second sample on), with indices into the whole record.
    pub fn find_in_pull(&self, force: &[f64]) -> Vec<Peak> {
        let (skip, means) = interval_samples(force);
        let mut peaks = self.find(means);
        for p in &mut peaks {
            p.index += skip;
        }
        peaks
    }
}

/// The largest force of a pull's record, N, over its interval means (as the pull's own
/// `max_force_sample`); 0 for an empty record.
pub fn pull_max_force(force: &[f64]) -> f64 {
    interval_samples(force)
        .1
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

/// Peaks of `force` with relative drop `drop` and the default floor fraction (no absolute
/// floor).
pub fn find_peaks(force: &[f64], drop: f64) -> Vec<Peak> {
    PeakRule {
        drop,
        ..PeakRule::default()
    }
    .find(force)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Uniform noise in [−1, 1) from a fixed linear congruential sequence (reproducible).
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    #[test]
    fn saw_tooth_gives_each_tooth() {
        // Rises to 1, 2, 3 with 50 % drops in between, and a final rise with no drop.
        let f = [0.0, 0.5, 1.0, 0.5, 1.0, 2.0, 1.0, 2.0, 3.0, 1.5, 2.0, 2.5];
        let p = find_peaks(&f, 0.1);
        assert_eq!(
            p.iter().map(|p| p.force).collect::<Vec<_>>(),
            vec![1.0, 2.0, 3.0]
        );
        assert_eq!(p.iter().map(|p| p.index).collect::<Vec<_>>(), vec![2, 5, 8]);
        assert_eq!(
            p.iter().map(|p| p.minimum).collect::<Vec<_>>(),
            vec![0.5, 1.0, 1.5]
        );
    }

    #[test]
    fn noise_below_threshold_and_plateaus_do_not_split_a_peak() {
        let f = [0.0, 1.0, 0.95, 1.0, 1.0, 0.97, 1.02, 0.5, 0.6];
        let p = find_peaks(&f, 0.1);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].index, p[0].force, p[0].minimum), (6, 1.02, 0.5));
    }

    #[test]
    fn monotonic_curve_has_no_peak() {
        let f: Vec<f64> = (0..50).map(|k| k as f64).collect();
        assert!(find_peaks(&f, 0.1).is_empty());
    }

    #[test]
    fn threshold_is_a_parameter() {
        let f = [0.0, 1.0, 0.85, 2.0, 0.0];
        assert_eq!(find_peaks(&f, 0.1).len(), 2);
        assert_eq!(find_peaks(&f, 0.2).len(), 1);
    }

    #[test]
    fn slow_noisy_decline_is_one_peak() {
        // Rise to 1, then a 70 % decline over 2,000 samples with ±1 % noise: the old rule
        // (re-arm on any rise) found a peak at nearly every noise bump past the first drop.
        let noise = noise(2600, 7);
        let mut f: Vec<f64> = (0..=100).map(|k| k as f64 / 100.0).collect();
        f.extend((1..=2000).map(|k| 1.0 - 0.7 * k as f64 / 2000.0));
        f.extend(std::iter::repeat_n(0.3, 400));
        for (x, e) in f.iter_mut().zip(&noise) {
            *x += 0.01 * e;
        }
        let p = PeakRule::default().find(&f);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0].force - 1.0).abs() < 0.02);
    }

    #[test]
    fn five_teeth_then_a_noisy_tail_near_zero_are_five() {
        let noise = noise(3000, 11);
        let mut f = Vec::new();
        for tooth in 0..5 {
            let top = 1.0 + 0.2 * tooth as f64;
            f.extend((0..=50).map(|k| 0.3 + (top - 0.3) * k as f64 / 50.0));
            f.extend((1..=10).map(|k| top - (top - 0.3) * k as f64 / 10.0));
        }
        // Failure: the force falls to zero and the rods drag through loose staples, a tail of
        // ±2 % of the maximum around a few per mille (it even goes negative).
        f.extend((1..=20).map(|k| 0.3 - 0.3 * k as f64 / 20.0));
        let start = f.len();
        f.extend((0..2000).map(|k| 0.005 + 0.036 * noise[k]));
        let p = PeakRule::default().find(&f);
        assert_eq!(p.len(), 5, "{p:?}");
        assert!(p.iter().all(|pk| pk.index < start));
        // Without the floor, the tail's teeth would be strength values of their own.
        let no_floor = PeakRule {
            floor_fraction: 0.0,
            ..PeakRule::default()
        };
        assert!(no_floor.find(&f).len() > 5);
    }

    #[test]
    fn a_staircase_down_is_one_peak_and_a_staircase_up_none() {
        // Down: 1, 0.8, 0.64, ... each step a 20 % drop with flat treads and no rise between.
        let down: Vec<f64> = (0..8)
            .flat_map(|s| std::iter::repeat_n(0.8f64.powi(s), 10))
            .collect();
        let mut f = vec![0.0];
        f.extend(&down);
        let p = PeakRule::default().find(&f);
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p[0].force, 1.0);
        let up: Vec<f64> = (0..8)
            .flat_map(|s| std::iter::repeat_n(s as f64, 10))
            .collect();
        assert!(PeakRule::default().find(&up).is_empty());
    }

    #[test]
    fn a_single_sample_and_an_empty_curve_have_no_peak() {
        assert!(PeakRule::default().find(&[1.0]).is_empty());
        assert!(PeakRule::default().find(&[]).is_empty());
        assert!(PeakRule::default().find(&[f64::NAN, f64::NAN]).is_empty());
    }

    #[test]
    fn a_leading_non_finite_sample_does_not_blind_the_detector() {
        let p = PeakRule::default().find(&[f64::NAN, 0.0, 1.0, 0.5]);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].index, p[0].force), (2, 1.0));
    }

    #[test]
    fn the_absolute_floor_removes_small_peaks() {
        let f = [0.0, 0.5, 0.2, 2.0, 0.5];
        assert_eq!(PeakRule::default().find(&f).len(), 2);
        let rule = PeakRule::with_staple_weight(0.3);
        assert!((rule.floor(&f) - 0.6).abs() < 1e-12);
        let p = rule.find(&f);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].force, 2.0);
    }

    #[test]
    fn a_pulls_first_sample_is_neither_a_peak_nor_the_maximum_nor_the_floor() {
        // The instant at u/L = 0 rattles to 30× the curve; over the whole record it would be
        // the only peak, its floor (5 % of 30) hiding both real teeth.
        let f = [30.0, 0.4, 1.0, 0.5, 0.45, 1.1, 0.6];
        assert_eq!(PeakRule::default().find(&f).len(), 1);
        let p = PeakRule::default().find_in_pull(&f);
        assert_eq!(
            p.iter().map(|p| (p.index, p.force)).collect::<Vec<_>>(),
            vec![(2, 1.0), (5, 1.1)]
        );
        assert_eq!(pull_max_force(&f), 1.1);
        // A record of one sample keeps it.
        assert_eq!(pull_max_force(&[0.3]), 0.3);
        assert!(PeakRule::default().find_in_pull(&[]).is_empty());
    }

    #[test]
    fn re_arming_needs_a_rise_of_the_drop_fraction() {
        // After the drop to 0.5, a rise to 0.54 (8 %) does not arm; the later rise to 0.56
        // (12 %) does, and the drop from 0.9 is a second peak.
        let f = [0.0, 1.0, 0.5, 0.54, 0.5, 0.56, 0.9, 0.7];
        let p = PeakRule::default().find(&f);
        assert_eq!(
            p.iter().map(|p| p.force).collect::<Vec<_>>(),
            vec![1.0, 0.9]
        );
        let g = [0.0, 1.0, 0.5, 0.54, 0.5, 0.53, 0.4];
        assert_eq!(PeakRule::default().find(&g).len(), 1);
    }
}
