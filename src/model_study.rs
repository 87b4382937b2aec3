//! Configurations compared on the statistical observables of the protocol: the packing
//! fraction after pluviation, ⟨T⟩ after N cycles, and the strengths of the pull (⟨ln F_s⟩),
//! each over several seeds with 95 % confidence intervals, and the wall time of every stage.
//! Trajectories of a granular bed diverge, so configurations are compared as distributions
//! over seeds, never run against run. Two studies use it: rigid against flexible staples
//! (`tangle bench models`, issue 7) and the speed knobs of issue 6 (`tangle bench seeds`:
//! time-step fraction, stiffness scaling, sphere spacing).

use crate::Model;
use crate::World;
use crate::analysis::entanglement::mean_entanglement;
use crate::analysis::peaks::{PeakRule, pull_max_force};
use crate::analysis::report::PEAK_DROP;
use crate::pipeline::spec::PipelineSpec;
use crate::rigid::StapleModel;
use crate::stage::chain::{self, ChainSink};
use crate::stage::{
    PluviationRecord, PullRecord, Record, Series, Stage, StageContext, VibrationRecord,
};
use statrs::distribution::{ContinuousCDF, StudentsT};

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
    /// Largest |axial bond strain| of the chain's flexible stages (0 if none was flexible).
    pub max_bond_strain: f64,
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
    let mut world = pluviation.build(Model::new(spec.model, pluviation.staple)?)?;
    let vibration = crate::stage::Vibration {
        cycles,
        staple_model: models[1],
        ..spec.vibration
    };
    let mut pull = spec.pull.clone();
    pull.staple_model = models[2];
    pull.snapshots.clear();
    let mut sink = AfterVibration { mean_t: f64::NAN };
    let stages: [&dyn Stage; 3] = [&pluviation, &vibration, &pull];
    let done = chain::run_chain(&mut world, &stages, &mut sink)?;
    let packing = PluviationRecord::from_series(&done[0].record).packing_fraction;
    let force = PullRecord::from_series(&done[2].record).force;
    Ok(ChainResult {
        models,
        seed,
        packing_fraction: packing,
        mean_t: sink.mean_t,
        strengths: PeakRule {
            drop: PEAK_DROP,
            ..PeakRule::default()
        }
        .find_in_pull(&force)
        .iter()
        .map(|p| p.force)
        .collect(),
        peak_force: pull_max_force(&force),
        wall_s: [done[0].wall_s, done[1].wall_s, done[2].wall_s],
        steps: [done[0].steps, done[1].steps, done[2].steps],
        max_bond_strain: world.max_bond_strain,
    })
}

/// Takes ⟨T⟩ (reciprocal) of the bed as the vibration leaves it.
struct AfterVibration {
    mean_t: f64,
}

impl ChainSink for AfterVibration {
    fn context(&mut self, _stage: &dyn Stage) -> StageContext<'_> {
        StageContext::default()
    }

    fn finished(
        &mut self,
        stage: &dyn Stage,
        world: &World,
        _: &Series,
        _: f64,
    ) -> Result<(), String> {
        if stage.name() == VibrationRecord::GROUP {
            self.mean_t = mean_entanglement(world, true);
        }
        Ok(())
    }
}

/// One configuration of a study: a pipeline with its knobs set, and the stage models.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// Name in tables and CSV rows.
    pub label: String,
    /// Pluviation, vibration and pull settings (and the model parameters).
    pub spec: PipelineSpec,
    /// Staple model of each stage.
    pub models: StageModels,
    /// How rigid stages evaluate their forces.
    pub rigid_path: crate::step::RigidPath,
}

/// Header of [`csv_row`]'s table after its first column (the configuration's label).
pub const CSV_COLUMNS: &str = "seed,packing_fraction,mean_T,peaks,mean_ln_strength,peak_force_N,wall_pluviation_s,wall_vibration_s,wall_pull_s,steps_pluviation,steps_vibration,steps_pull,max_bond_strain\n";

/// One CSV row (with newline) of chain `r` of configuration `label`.
pub fn csv_row(label: &str, r: &ChainResult) -> String {
    format!(
        "{label},{},{:.6},{:.6},{},{:.6},{:.6e},{:.3},{:.3},{:.3},{},{},{},{:.4e}\n",
        r.seed,
        r.packing_fraction,
        r.mean_t,
        r.strengths.len(),
        r.mean_ln_strength(),
        r.peak_force,
        r.wall_s[0],
        r.wall_s[1],
        r.wall_s[2],
        r.steps[0],
        r.steps[1],
        r.steps[2],
        r.max_bond_strain
    )
}

/// One terminal line on chain `r` of configuration `label`.
pub fn summary_line(label: &str, r: &ChainResult) -> String {
    format!(
        "{label} seed {}: packing {:.4}, <T> {:.3}, {} peaks, <ln F> {:.3}, wall {:.1}/{:.1}/{:.1} s, largest bond strain {:.2e}",
        r.seed,
        r.packing_fraction,
        r.mean_t,
        r.strengths.len(),
        r.mean_ln_strength(),
        r.wall_s[0],
        r.wall_s[1],
        r.wall_s[2],
        r.max_bond_strain
    )
}

/// Runs every seed of every configuration, configuration by configuration (θ = `theta_deg`,
/// `cycles` vibration cycles); `done` sees each chain as it ends. Results by configuration.
pub fn run_study(
    configs: &[StudyConfig],
    theta_deg: f64,
    seeds: &[u64],
    cycles: u64,
    mut done: impl FnMut(&StudyConfig, &ChainResult),
) -> anyhow::Result<Vec<Vec<ChainResult>>> {
    /// Puts the default rigid path back however the study ends.
    struct Restore;
    impl Drop for Restore {
        fn drop(&mut self) {
            crate::step::set_default_rigid_path(crate::step::RigidPath::default());
        }
    }
    let _restore = Restore;
    let mut all = Vec::with_capacity(configs.len());
    for c in configs {
        let mut results = Vec::with_capacity(seeds.len());
        for &seed in seeds {
            crate::step::set_default_rigid_path(c.rigid_path);
            let r = run_chain(&c.spec, theta_deg, seed, cycles, c.models)
                .map_err(|e| e.context(format!("{} seed {seed}", c.label)))?;
            done(c, &r);
            results.push(r);
        }
        all.push(results);
    }
    Ok(all)
}

/// The observables of a study's tables: name and value per chain.
type Observable = (&'static str, fn(&ChainResult) -> f64);

const OBSERVABLES: [Observable; 6] = [
    ("packing fraction after pluviation", |r| r.packing_fraction),
    ("⟨T⟩ after the vibration", |r| r.mean_t),
    ("⟨ln F_s⟩ of the pull (F in N)", |r| {
        r.mean_ln_strength()
    }),
    ("largest pull force (mN)", |r| 1e3 * r.peak_force),
    ("peaks per pull", |r| r.strengths.len() as f64),
    ("largest bond strain (%)", |r| 100.0 * r.max_bond_strain),
];

/// Markdown tables of a study: each observable's mean ± 95 % half-width per configuration,
/// every other configuration's difference from the first as two independent sets (Welch) and
/// paired by seed (every configuration runs the same seeds, so the same placements: the
/// interval of the per-seed differences, far tighter where the seeds' spread is shared), then
/// the mean wall time of each stage and the speed-up over the first.
pub fn summary_tables(labels: &[String], results: &[Vec<ChainResult>]) -> String {
    let others = &labels[1..];
    let mut md = String::from("| observable |");
    for l in labels {
        md.push_str(&format!(" {l} |"));
    }
    for l in others {
        md.push_str(&format!(" {l} − {} |", labels[0]));
    }
    for l in others {
        md.push_str(&format!(" {l} − {} paired |", labels[0]));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(3 * labels.len() - 2)));
    for (name, get) in OBSERVABLES {
        let v: Vec<Vec<f64>> = results
            .iter()
            .map(|c| c.iter().map(get).collect())
            .collect();
        md.push_str(&format!("| {name} |"));
        for x in &v {
            let (m, h) = mean_ci95(x);
            md.push_str(&format!(" {m:.4} ± {h:.4} |"));
        }
        for x in &v[1..] {
            let (d, h) = difference_ci95(x, &v[0]);
            md.push_str(&format!(" {d:+.4} ± {h:.4} |"));
        }
        for (c, x) in v.iter().enumerate().skip(1) {
            let seeds = |k: usize| results[k].iter().map(|r| r.seed).collect::<Vec<_>>();
            if seeds(c) == seeds(0) {
                let (d, h) = paired_difference_ci95(x, &v[0]);
                md.push_str(&format!(" {d:+.4} ± {h:.4} |"));
            } else {
                md.push_str(" (other seeds) |");
            }
        }
        md.push('\n');
    }
    md.push_str("\n| stage |");
    for l in labels {
        md.push_str(&format!(" {l} wall s |"));
    }
    for l in others {
        md.push_str(&format!(" speed-up {l} |"));
    }
    md.push_str(&format!("\n|---|{}\n", "---|".repeat(2 * labels.len() - 1)));
    for (k, stage) in ["pluviation", "vibration", "pull"].iter().enumerate() {
        let m: Vec<f64> = results
            .iter()
            .map(|c| mean_ci95(&c.iter().map(|r| r.wall_s[k]).collect::<Vec<_>>()).0)
            .collect();
        md.push_str(&format!("| {stage} |"));
        for x in &m {
            md.push_str(&format!(" {x:.2} |"));
        }
        for x in &m[1..] {
            md.push_str(&format!(" {:.2} |", m[0] / x));
        }
        md.push('\n');
    }
    md
}

/// Mean, variance of the mean (s²/n) and count of the finite `values`.
fn moments(values: &[f64]) -> (f64, f64, f64) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var / n, n)
}

/// Sample standard deviation of the finite `values` (NaN under two of them).
pub fn sample_sd(values: &[f64]) -> f64 {
    let (_, var_of_mean, n) = moments(values);
    if n < 2.0 {
        return f64::NAN;
    }
    (var_of_mean * n).sqrt()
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

/// Mean of the differences a[k] − b[k] of paired values (pairs where either is not finite are
/// left out) and the half-width of its 95 % interval (Student's t over the differences).
pub fn paired_difference_ci95(a: &[f64], b: &[f64]) -> (f64, f64) {
    assert_eq!(a.len(), b.len(), "paired values come in pairs");
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| x - y)
        .collect();
    mean_ci95(&d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sample_sd_is_the_n_minus_1_one_and_needs_two_values() {
        // 2, 4, 4, 4, 5, 5, 7, 9: sum of squares about the mean 5 is 32, over 7.
        let v = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0, f64::NAN];
        assert!((sample_sd(&v) - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!(sample_sd(&[3.0]).is_nan());
    }

    fn chain(seed: u64, packing: f64, wall: f64) -> ChainResult {
        ChainResult {
            models: [
                StapleModel::Rigid,
                StapleModel::Rigid,
                StapleModel::Flexible,
            ],
            seed,
            packing_fraction: packing,
            mean_t: 1.0,
            strengths: vec![1e-3, 2e-3],
            peak_force: 2e-3,
            wall_s: [wall, 2.0 * wall, 3.0 * wall],
            steps: [10, 20, 30],
            max_bond_strain: 1e-3,
        }
    }

    #[test]
    fn summary_tables_compare_every_configuration_with_the_first() {
        let labels = vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let results = vec![
            vec![chain(1, 0.10, 4.0), chain(2, 0.12, 4.0)],
            vec![chain(1, 0.20, 2.0), chain(2, 0.22, 2.0)],
            vec![chain(1, 0.10, 1.0), chain(2, 0.12, 1.0)],
        ];
        let md = summary_tables(&labels, &results);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "| observable | a | b | c | b − a | c − a | b − a paired | c − a paired |"
        );
        assert_eq!(lines[1], "|---|---|---|---|---|---|---|---|");
        // Packing: means 0.11, 0.21, 0.11; b − a = +0.1 exactly, c − a = 0; paired, every
        // seed differs by the same amount, so the paired intervals have zero width where
        // Welch's do not.
        assert!(lines[2].starts_with("| packing fraction after pluviation | 0.1100 ± "));
        assert!(lines[2].contains("| +0.1000 ± "), "{}", lines[2]);
        assert!(lines[2].contains("| +0.0000 ± "), "{}", lines[2]);
        assert!(
            lines[2].ends_with("| +0.1000 ± 0.0000 | +0.0000 ± 0.0000 |"),
            "{}",
            lines[2]
        );
        // Speed-ups of the pull: 12/6 = 2 and 12/3 = 4.
        let pull = lines.iter().find(|l| l.starts_with("| pull |")).unwrap();
        assert_eq!(*pull, "| pull | 12.00 | 6.00 | 3.00 | 2.00 | 4.00 |");
        let row = csv_row("a", &results[0][0]);
        assert_eq!(
            row.split(',').count(),
            CSV_COLUMNS.split(',').count() + 1,
            "{row}"
        );
    }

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
        // Paired: the spread the two share cancels; what is left is the spread of the
        // differences (here 0.1 ± the t interval of [0.1, 0.2, 0.0, 0.1, 0.1]).
        let u: Vec<f64> = v
            .iter()
            .zip([0.1, 0.2, 0.0, 0.1, 0.1])
            .map(|(x, e)| x + e)
            .collect();
        let (dp, hp) = paired_difference_ci95(&u, &v);
        assert!((dp - 0.1).abs() < 1e-12);
        let sd = (0.02f64 / 4.0).sqrt();
        assert!((hp - 2.7764 * sd / 5f64.sqrt()).abs() < 1e-3, "{hp}");
        assert!(hp < 0.1 * difference_ci95(&u, &v).1);
    }
}
