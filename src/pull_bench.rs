//! `tangle bench pull`: what a unit of u/L costs. A bundle (a stored bed, or a rigid pluviation
//! settled here) is pulled for a short stretch at the quasi-static speed and the pull proper is
//! timed from its first sample to its last, so the relaxations before it (which a real pull
//! runs once) do not enter; the time per unit u/L is that stretch's, extrapolated.

use crate::rigid::StapleModel;
use crate::scene::Container;
use crate::stage::pull::PullEvent;
use crate::stage::{Pluviation, Pull, PullRecord, Settling};
use crate::{Model, World};
use std::time::Instant;

/// Samples of the timed stretch (forces and kinetic energies).
const SAMPLES: f64 = 20.0;

/// What to pull and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PullBench {
    /// Staple model of the pull.
    pub model: StapleModel,
    /// Timed stretch of the pull proper, u/L.
    pub until: f64,
    /// Stiff modes of the pull, s: bonds' axial and shear springs × s, rotational inertia × 1/s
    /// (1: the paper's; flexible pulls only).
    pub stiff_modes: f64,
    /// Bond sub-steps per contact step (1: single-rate; flexible pulls only).
    pub bond_substeps: u32,
    /// Multi-rate contacts see the spheres' mean motion over the step (an experiment).
    pub mean_contacts: bool,
    /// Adaptive staples in the pull proper, switching as these say (flexible model, two
    /// or more bond sub-steps).
    pub adaptive: Option<crate::adaptive::AdaptiveParams>,
}

/// What one timed pull gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PullTiming {
    /// Time step of the pull, s.
    pub dt: f64,
    /// Steps per unit u/L.
    pub steps_per_unit: f64,
    /// Wall seconds per unit u/L of the pull proper.
    pub wall_per_unit: f64,
    /// Largest bundle force in the timed stretch, N.
    pub max_force: f64,
    /// Largest |axial bond strain| the pull reached.
    pub max_bond_strain: f64,
    /// Mean over the timed stretch's samples of the bundle force, N.
    pub mean_force: f64,
    /// Mean over those samples of the staples' internal kinetic energy
    /// ([`crate::energy::internal_kinetic_energy`]) per staple, J.
    pub mean_internal_kinetic: f64,
    /// Mean over those samples of the spheres' whole kinetic energy per staple, J.
    pub mean_kinetic: f64,
    /// Mean over those samples of the flexible staples (all of them but in adaptive pulls).
    pub mean_flexible: f64,
    /// Adaptive pulls: switches to flexible and to rigid, and the kinetic energy the latter
    /// dropped (J), over the whole pull.
    pub switches: Option<(u64, u64, f64)>,
    /// Adaptive pulls: median, 90th percentile and largest of the staples' deflection under
    /// their loads at the last check before the first sample, wire diameters (what the
    /// thresholds are chosen against).
    pub deflection_at_start: Option<[f64; 3]>,
}

/// A bed of `staples` paper staples of crown–leg angle `theta_deg` pluviated rigid into the
/// paper's box and settled (the pipelines' first stage), and that box.
pub fn settled_bed(
    staples: usize,
    theta_deg: f64,
    seed: u64,
) -> anyhow::Result<(World, Container)> {
    let mut stage = Pluviation {
        staples,
        seed,
        staple_model: StapleModel::Rigid,
        ..Default::default()
    };
    stage.staple.theta_deg = theta_deg;
    let mut world = stage.build(Model::paper())?;
    stage.settle(&mut world)?;
    Ok((world, stage.container))
}

/// Pulls `world` (a bed at rest in `container`) as `bench` says and times the pull proper.
pub fn time_pull(
    mut world: World,
    container: Container,
    bench: &PullBench,
) -> anyhow::Result<PullTiming> {
    anyhow::ensure!(
        bench.until > 0.0 && bench.until.is_finite(),
        "--until = {} must be a positive u/L",
        bench.until
    );
    let soft = (bench.stiff_modes != 1.0).then_some(bench.stiff_modes);
    anyhow::ensure!(
        soft.is_none() || bench.model == StapleModel::Flexible,
        "--stiff-modes softens bonds, which a rigid pull does not have"
    );
    anyhow::ensure!(
        bench.bond_substeps == 1 || bench.model == StapleModel::Flexible,
        "--bond-substeps sub-steps bonds, which a rigid pull does not have"
    );
    if let Some(a) = &bench.adaptive {
        a.validate().map_err(anyhow::Error::msg)?;
        anyhow::ensure!(
            bench.model == StapleModel::Flexible && bench.bond_substeps >= 2,
            "adaptive staples step multi-rate from flexible ones: 2 or more bond sub-steps"
        );
    }
    anyhow::ensure!(
        (1..=crate::model::MAX_BOND_SUBSTEPS).contains(&bench.bond_substeps),
        "--bond-substeps = {} must lie in 1 to {}",
        bench.bond_substeps,
        crate::model::MAX_BOND_SUBSTEPS
    );
    let pull = Pull {
        container,
        // Short relaxations: the bed is already at rest, and they are not timed.
        relax: Settling {
            max_time: 2e-3,
            ..Settling::default()
        },
        max_extension_ratio: bench.until,
        sample_every: bench.until / SAMPLES,
        snapshots: Vec::new(),
        staple_model: bench.model,
        track_every: 0.0,
        bond_axial_shear_scale: soft,
        rotational_inertia_scale: soft.map(|s| 1.0 / s),
        bond_substeps: (bench.bond_substeps != 1).then_some(bench.bond_substeps),
        adaptive: bench.adaptive,
        ..Pull::default()
    };
    world.model.params.multi_rate_mean_contacts = bench.mean_contacts;
    let mut rec = PullRecord::default();
    let mut marks: Vec<(Instant, f64, u64)> = Vec::new();
    // Per sample: internal and whole kinetic energy per staple (a few sweeps over the spheres
    // inside the timed stretch, against thousands of steps between samples).
    let (mut internal, mut kinetic, mut flexible) = (Vec::new(), Vec::new(), Vec::new());
    let mut deflection_at_start = None;
    pull.run_resumable(&mut world, &mut rec, |event, w, r| {
        if let PullEvent::Sample(_) = event {
            let u = r.extension_ratio.last().copied().unwrap_or(0.0);
            marks.push((Instant::now(), u, w.step));
            let staples = w.staples.len().max(1) as f64;
            internal.push(crate::energy::internal_kinetic_energy(w) / staples);
            kinetic.push(w.particles.kinetic_energy() / staples);
            if let (None, Some(a)) = (&deflection_at_start, &w.adaptive) {
                deflection_at_start = deflection_quantiles(a);
            }
            flexible.push(match &w.adaptive {
                Some(a) => a.flexible_count() as f64,
                None if w.rigid.is_some() => 0.0,
                None => w.staples.len() as f64,
            });
        }
        true
    });
    if let Some(f) = rec.failure {
        anyhow::bail!("the pull failed: {f}");
    }
    let (Some(first), Some(last)) = (marks.first(), marks.last()) else {
        anyhow::bail!("the pull recorded no samples");
    };
    let span = last.1 - first.1;
    anyhow::ensure!(span > 0.0, "the timed stretch covered no extension");
    let mean = |v: &[f64]| crate::model_study::mean_ci95(v).0;
    Ok(PullTiming {
        dt: world.dt,
        steps_per_unit: (last.2 - first.2) as f64 / span,
        wall_per_unit: last.0.duration_since(first.0).as_secs_f64() / span,
        max_force: crate::analysis::peaks::pull_max_force(&rec.force),
        max_bond_strain: world.max_bond_strain,
        mean_force: mean(&rec.force),
        mean_internal_kinetic: mean(&internal),
        mean_kinetic: mean(&kinetic),
        mean_flexible: mean(&flexible),
        switches: world
            .adaptive
            .as_ref()
            .map(|a| (a.to_flexible, a.to_rigid, a.kinetic_energy_dropped)),
        deflection_at_start,
    })
}

/// Median, 90th percentile and largest load deflection of `a`'s last check, wire diameters
/// (`None` before the first check).
fn deflection_quantiles(a: &crate::adaptive::Adaptive) -> Option<[f64; 3]> {
    let mut d: Vec<f64> = a.deflection.iter().map(|x| x.0 / a.lengths.0).collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    let at = |q: f64| d[((q * (d.len() - 1) as f64).round() as usize).min(d.len() - 1)];
    Some([at(0.5), at(0.9), at(1.0)])
}
