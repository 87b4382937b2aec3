//! Digests that an older analysis wrote, brought up to this one where what they kept allows.
//!
//! Version 1 found a pull's strength values and its largest force over the whole force record;
//! version 2 starts at the second sample ([`super::peaks::PeakRule::find_in_pull`]), since the
//! first is an instant, not an interval mean. A digest keeps each pull's curve sample for
//! sample up to [`super::reproduction::CURVE_POINTS`] samples (the reproduction's pulls have
//! 321), so both are found again from it, with the reproduction's rule (the default analysis,
//! its floor in staple weights of the chain's configuration): the measurement of a pull whose
//! states are gone survives the change. A pull whose curve was thinned cannot be, and is
//! dropped as stale.

use super::options::AnalysisOptions;
use super::peaks::{PeakRule, pull_max_force};
use super::report::peak_rule_for_weight;
use super::reproduction::{ChainData, PullData};
use crate::pipeline::job::Chain;

/// The digest version whose pulls [`upgrade_from_v1`] brings up to the current one.
pub const PEAKS_OVER_WHOLE_RECORD: u32 = 1;

/// The weight m·g of one staple of `chain`, N (as `World::staple_weight` of its states).
fn staple_weight(chain: &Chain) -> f64 {
    chain.pluviation.staple.wire_mass(chain.model.density) * chain.model.gravity
}

/// Whether the digest's curve of `p` is every sample the pull recorded (not thinned): a
/// thinned curve keeps every k-th sample, k ≥ 2, so its second sample lies k sample steps on.
fn curve_is_whole(p: &PullData, sample_every: f64) -> bool {
    p.ratio.len() == p.force.len() && (p.ratio.len() < 2 || p.ratio[1] < 1.5 * sample_every)
}

/// Strength values, their u/L and the largest force of `p` found again from its curve.
fn rederive(p: &mut PullData, rule: &PeakRule) {
    let peaks = rule.find_in_pull(&p.force);
    p.strengths = peaks.iter().map(|k| k.force).collect();
    p.strength_at = peaks.iter().map(|k| p.ratio[k.index]).collect();
    p.max_force = pull_max_force(&p.force);
}

/// Brings the pulls of a version-1 digest of `chain` up to the current version; those it
/// cannot (thinned curves) are dropped and named in `stale`. Every other item is unchanged.
pub fn upgrade_from_v1(data: &mut ChainData, chain: &Chain, stale: &mut Vec<String>) {
    let rule = peak_rule_for_weight(&AnalysisOptions::default(), staple_weight(chain));
    let name = chain.name();
    data.pulls.retain_mut(|m| {
        let whole = curve_is_whole(&m.data, chain.pull.sample_every);
        if whole {
            rederive(&mut m.data, &rule);
        } else {
            stale.push(format!(
                "{name}/pull_N{} (digest version {PEAKS_OVER_WHOLE_RECORD}, its curve thinned: rerun the pull to measure it again)",
                m.data.cycles
            ));
        }
        whole
    });
}

#[cfg(test)]
mod tests {
    use super::super::reproduction::Measured;
    use super::super::reproduction_digest::tests::chain;
    use super::*;

    fn pull(ratio: Vec<f64>, force: Vec<f64>) -> Measured<PullData> {
        Measured {
            hash: "h".into(),
            wall_s: 1.0,
            data: PullData {
                // As version 1 measured it: the instant at u/L = 0 was a peak and the maximum.
                strengths: vec![force[0]],
                strength_at: vec![0.0],
                max_force: force[0],
                ratio,
                force,
                ..PullData::default()
            },
        }
    }

    #[test]
    fn a_whole_curve_is_measured_again_from_its_second_sample() {
        let c = chain();
        let se = c.pull.sample_every;
        let w = staple_weight(&c);
        // Forces in staple weights: a rattle of 300 at the first sample, then two teeth.
        let force: Vec<f64> = [300.0, 4.0, 10.0, 5.0, 4.5, 11.0, 6.0]
            .iter()
            .map(|f| f * w)
            .collect();
        let ratio: Vec<f64> = (0..force.len()).map(|k| k as f64 * se).collect();
        let mut data = ChainData {
            pulls: vec![pull(ratio, force)],
            ..ChainData::default()
        };
        let mut stale = Vec::new();
        upgrade_from_v1(&mut data, &c, &mut stale);
        assert!(stale.is_empty(), "{stale:?}");
        let p = &data.pulls[0].data;
        assert_eq!(p.strengths, vec![10.0 * w, 11.0 * w]);
        assert_eq!(p.strength_at, vec![2.0 * se, 5.0 * se]);
        assert_eq!(p.max_force, 11.0 * w);
        assert_eq!(data.pulls[0].hash, "h");
    }

    #[test]
    fn a_thinned_curve_is_dropped_as_stale() {
        let c = chain();
        let se = c.pull.sample_every;
        let ratio: Vec<f64> = (0..5).map(|k| 3.0 * k as f64 * se).collect();
        let mut data = ChainData {
            pulls: vec![pull(ratio, vec![1.0, 0.5, 0.9, 0.4, 0.3])],
            ..ChainData::default()
        };
        let mut stale = Vec::new();
        upgrade_from_v1(&mut data, &c, &mut stale);
        assert!(data.pulls.is_empty());
        assert_eq!(stale.len(), 1);
        assert!(stale[0].contains("thinned"), "{stale:?}");
    }
}
