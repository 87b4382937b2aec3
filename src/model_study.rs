//! Rigid against flexible staples on the statistical observables of the protocol (issue 7):
//! the packing fraction after pluviation, ⟨T⟩ after N cycles, and the strengths of the pull
//! (⟨ln F_s⟩, σ), each over several seeds with 95 % confidence intervals, and the wall time of
//! every stage. Trajectories of a granular bed diverge, so the two models are compared as
//! distributions over seeds, never run against run.

use crate::Model;
use crate::analysis::entanglement::mean_entanglement;
use crate::analysis::peaks::find_peaks;
use crate::analysis::report::PEAK_DROP;
use crate::pipeline::spec::PipelineSpec;
use crate::rigid::StapleModel;
use crate::stage::VibrationRecord;
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::time::Instant;

/// Staple models of pluviation, vibration and pull.
pub type StageModels = [StapleModel; 3];

/// Short name of a configuration, e.g. `rigid-rigid-flexible`.
pub fn label(models: &StageModels) -> String {
    models
        .iter()
        .map(|m| format!("{m:?}").to_lowercase())
        .collect::<Vec<_>>()
        .join("-")
}

/// What one (configuration, seed) chain gave.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainResult {
    /// Staple model of each stage.
    pub models: StageModels,
    /// Realisation seed.
    pub seed: u64,
    /// Packing fraction after pluviation.
    pub packing_fraction: f64,
    /// Mean entanglement ⟨T⟩ (reciprocal) after the vibration.
    pub mean_t: f64,
    /// Strengths F_s of the pull's force peaks (> 10 % drop), N.
    pub strengths: Vec<f64>,
    /// Largest pull force, N.
    pub peak_force: f64,
    /// Wall time of pluviation, vibration and pull, s.
    pub wall_s: [f64; 3],
    /// Steps of pluviation, vibration and pull.
    pub steps: [u64; 3],
}

impl ChainResult {
    /// ⟨ln F_s⟩ over this chain's peaks (NaN without peaks).
    pub fn mean_ln_strength(&self) -> f64 {
        let logs: Vec<f64> = self
            .strengths
            .iter()
            .filter(|f| **f > 0.0)
            .map(|f| f.ln())
            .collect();
        logs.iter().sum::<f64>() / logs.len() as f64
    }
}

/// Runs the spec's pluviation (θ = `theta_deg`, `seed`), `cycles` vibration cycles and its
/// pull, each stage with its staple model from `models`.
pub fn run_chain(
    spec: &PipelineSpec,
    theta_deg: f64,
    seed: u64,
    cycles: u64,
    models: StageModels,
) -> anyhow::Result<ChainResult> {
    let mut pluviation = spec.pluviation.clone();
    pluviation.staple.theta_deg = theta_deg;
    pluviation.seed = seed;
    pluviation.staple_model = models[0];
    let t = Instant::now();
    let mut world = pluviation.build(Model::new(spec.model, pluviation.staple)?)?;
    let rec = pluviation.settle(&mut world)?;
    let wall_pluviation = t.elapsed().as_secs_f64();
    let steps_pluviation = world.step;

    let vibration = crate::stage::Vibration {
        cycles,
        staple_model: models[1],
        ..spec.vibration
    };
    let t = Instant::now();
    let mut vrec = VibrationRecord::default();
    vibration
        .run(&mut world, &mut vrec, &[], |_, _, _| {})
        .map_err(|f| anyhow::anyhow!("vibration: {f}"))?;
    let wall_vibration = t.elapsed().as_secs_f64();
    let steps_vibration = world.step - steps_pluviation;
    let mean_t = mean_entanglement(&world, true);

    let mut pull = spec.pull.clone();
    pull.staple_model = models[2];
    pull.snapshots.clear();
    let t = Instant::now();
    let before = world.step;
    let prec = pull.run(&mut world, |_, _| {});
    if let Some(f) = &prec.failure {
        anyhow::bail!("pull: {f}");
    }
    let wall_pull = t.elapsed().as_secs_f64();
    Ok(ChainResult {
        models,
        seed,
        packing_fraction: rec.packing_fraction,
        mean_t,
        strengths: find_peaks(&prec.force, PEAK_DROP)
            .iter()
            .map(|p| p.force)
            .collect(),
        peak_force: prec.force.iter().copied().fold(0.0, f64::max),
        wall_s: [wall_pluviation, wall_vibration, wall_pull],
        steps: [steps_pluviation, steps_vibration, world.step - before],
    })
}

/// Mean, variance of the mean (s²/n) and count of the finite `values`.
fn moments(values: &[f64]) -> (f64, f64, f64) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var / n, n)
}

/// Student's t quantile 0.975 for `dof` degrees of freedom.
fn t975(dof: f64) -> f64 {
    StudentsT::new(0.0, 1.0, dof.max(1.0))
        .expect("degrees of freedom > 0")
        .inverse_cdf(0.975)
}

/// Mean and half-width of its 95 % confidence interval (Student's t over the values).
pub fn mean_ci95(values: &[f64]) -> (f64, f64) {
    let (mean, se2, n) = moments(values);
    match n {
        0.0 => (f64::NAN, f64::NAN),
        1.0 => (mean, f64::INFINITY),
        _ => (mean, t975(n - 1.0) * se2.sqrt()),
    }
}

/// Difference of means a − b and the half-width of its 95 % interval (Welch).
pub fn difference_ci95(a: &[f64], b: &[f64]) -> (f64, f64) {
    let ((ma, sa, na), (mb, sb, nb)) = (moments(a), moments(b));
    if na < 2.0 || nb < 2.0 {
        return (ma - mb, f64::INFINITY);
    }
    let se2 = sa + sb;
    let dof = se2 * se2 / (sa * sa / (na - 1.0) + sb * sb / (nb - 1.0));
    (ma - mb, t975(dof) * se2.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_interval_matches_the_t_table() {
        // n = 5, sd = 1: half-width = t(0.975, 4) / sqrt(5) = 2.7764 / 2.2361.
        let v = [-1.2649, -0.6325, 0.0, 0.6325, 1.2649];
        let (m, h) = mean_ci95(&v);
        assert!(m.abs() < 1e-12);
        assert!((h - 2.7764 / 5f64.sqrt()).abs() < 1e-3, "{h}");
        // Equal variances and sizes: Welch's dof is 2(n − 1) = 8, t = 2.306.
        let w: Vec<f64> = v.iter().map(|x| x + 3.0).collect();
        let (d, hd) = difference_ci95(&w, &v);
        assert!((d - 3.0).abs() < 1e-12);
        assert!((hd - 2.306 * (2.0f64 / 5.0).sqrt()).abs() < 2e-3, "{hd}");
    }
}
