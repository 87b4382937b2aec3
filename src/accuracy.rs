//! Run time against error for the time-step knob, on a deterministic observable: two hooked
//! staples pulled apart by opposite loads (five staple weights each, gravity off), the gap
//! between their centres of mass against time. Every time-step fraction runs to the same
//! simulated time; the errors are the final gap's and the largest gap difference along the way
//! from a fine reference run, relative to the reference's gap growth.

use crate::ModelParams;
use crate::Stepper;
use crate::geometry::StapleGeometry;
use crate::rigid::StapleModel;
use crate::scene::hooked_pair::{com_gap, pulled_apart_with};
use std::time::Instant;

/// Simulated time of every run, s (100,000 steps at the default step).
pub const DURATION_S: f64 = 0.068;

/// Gap samples per run.
pub const SAMPLES: usize = 100;

/// One run of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct KnobRun {
    /// Staple model of the run.
    pub model: StapleModel,
    /// Time-step fraction of the critical step (of the model: rigid staples' is the contacts').
    pub fraction: f64,
    /// Time step, s.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall time, s.
    pub seconds: f64,
    /// Centre-of-mass gap growth at each sample, m.
    pub gap: Vec<f64>,
}

/// Runs the hooked pair with `model` staples at `fraction` × that model's critical step to
/// [`DURATION_S`].
pub fn hooked_pull(model: StapleModel, fraction: f64) -> anyhow::Result<KnobRun> {
    let params = ModelParams {
        time_step_fraction: fraction,
        ..Default::default()
    };
    hooked_pull_with(model, params, StapleGeometry::default())
}

/// Runs the hooked pair with `model` staples, model parameters `params` (their
/// `time_step_fraction` included) and staple geometry `geometry`.
pub fn hooked_pull_with(
    model: StapleModel,
    params: ModelParams,
    geometry: StapleGeometry,
) -> anyhow::Result<KnobRun> {
    let mut w = pulled_apart_with(-3e-3, params, geometry)?;
    w.set_staple_model(model);
    run_pair(w, model, params.time_step_fraction)
}

/// Runs the hooked pair with adaptive staples ([`crate::adaptive`]) switching as `adaptive`
/// says, on the multi-rate step of `substeps` bond sub-steps with mean-motion contacts, the
/// paper's model otherwise (0.25 of the flexible critical step).
pub fn hooked_pull_adaptive(
    adaptive: crate::adaptive::AdaptiveParams,
    substeps: u32,
) -> anyhow::Result<KnobRun> {
    let params = ModelParams {
        multi_rate_mean_contacts: true,
        ..Default::default()
    };
    let mut w = pulled_apart_with(-3e-3, params, StapleGeometry::default())?;
    w.make_adaptive(adaptive, substeps)
        .map_err(anyhow::Error::msg)?;
    run_pair(w, StapleModel::Flexible, params.time_step_fraction)
}

/// Steps the hooked pair `w` to [`DURATION_S`], sampling its gap.
fn run_pair(mut w: crate::World, model: StapleModel, fraction: f64) -> anyhow::Result<KnobRun> {
    let g0 = com_gap(&w);
    let mut s = Stepper::new(&w);
    let t = Instant::now();
    let mut gap = Vec::with_capacity(SAMPLES);
    for k in 1..=SAMPLES {
        let target = DURATION_S * k as f64 / SAMPLES as f64;
        let n = ((target - w.time) / w.dt).round().max(0.0) as u64;
        s.run(&mut w, n);
        if let Some(f) = s.take_failure() {
            anyhow::bail!("fraction {fraction}: {f}");
        }
        gap.push(com_gap(&w) - g0);
    }
    Ok(KnobRun {
        model,
        fraction,
        dt: w.dt,
        steps: w.step,
        seconds: t.elapsed().as_secs_f64(),
        gap,
    })
}

/// |final gap − reference final gap| relative to the reference's final gap (the pair has
/// hooked and stopped by then: this converges with the step, unlike the path through the
/// sliding and catching, which is sensitive to every contact event).
pub fn final_error(run: &KnobRun, reference: &KnobRun) -> f64 {
    let (a, b) = (
        run.gap.last().copied().unwrap_or(0.0),
        reference.gap.last().copied().unwrap_or(0.0),
    );
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// One result of the study against `reference`: the CSV fields
/// `dt_s,steps,wall_s,final_gap_error,path_error,outcome`, the plot point (wall s, log10 final
/// error; none for a failed run) and a line for the terminal.
pub fn row(
    run: &anyhow::Result<KnobRun>,
    reference: &KnobRun,
) -> (String, Option<(f64, f64)>, String) {
    match run {
        Ok(k) => {
            let (e, p) = (final_error(k, reference), relative_error(k, reference));
            (
                format!("{:e},{},{:.4},{e:e},{p:e},stable", k.dt, k.steps, k.seconds),
                Some((k.seconds, e.max(1e-16).log10())),
                format!(
                    "dt {:.3e} s, {} steps, {:.3} s wall, final error {e:.3e}, path error {p:.3e}",
                    k.dt, k.steps, k.seconds
                ),
            )
        }
        Err(e) => (",,,,,failed".into(), None, format!("failed: {e}")),
    }
}

/// Largest |gap − reference gap| relative to the reference's largest |gap|.
pub fn relative_error(run: &KnobRun, reference: &KnobRun) -> f64 {
    let scale = reference.gap.iter().fold(0.0f64, |m, g| m.max(g.abs()));
    run.gap
        .iter()
        .zip(&reference.gap)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale.max(f64::MIN_POSITIVE)
}
