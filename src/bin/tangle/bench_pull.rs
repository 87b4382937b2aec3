//! `tangle bench pull`: the cost of a unit of u/L (`tangle::pull_bench`).

use crate::BadInput;
use crate::cli::{PullArgs, PullModel};
use tangle::adaptive::{AdaptiveParams, Criterion};
use tangle::pull_bench::{PullBench, settled_bed, time_pull};
use tangle::rigid::StapleModel;

/// Bond sub-steps of an adaptive pull unless told: five flexible steps make the rigid
/// staples' contact step (4.7 of them, `src/timestep.rs`), where [`tangle::timestep::
/// multi_rate_dt`] caps the step.
const ADAPTIVE_SUBSTEPS: u32 = 5;

/// Runs `tangle bench pull` and prints its figures, the cost and the flexible staples last.
pub fn run(a: &PullArgs) -> anyhow::Result<()> {
    let model = match a.model {
        PullModel::Rigid => StapleModel::Rigid,
        PullModel::Flexible | PullModel::Adaptive => StapleModel::Flexible,
    };
    let adaptive = a.model == PullModel::Adaptive;
    let substeps = a
        .bond_substeps
        .unwrap_or(if adaptive { ADAPTIVE_SUBSTEPS } else { 1 });
    let params = AdaptiveParams {
        flexible_above: a.flexible_above,
        rigid_below: a.rigid_below,
        quiet_checks: a.quiet_checks,
        criterion: if a.load_change {
            Criterion::LoadChange
        } else {
            Criterion::Load
        },
        ..AdaptiveParams::default()
    };
    if !adaptive && params != AdaptiveParams::default() {
        return Err(BadInput(
            "--flexible-above, --rigid-below, --quiet-checks and --load-change set adaptive staples' switching: add --model adaptive or drop them".into(),
        )
        .into());
    }
    if adaptive {
        params.validate().map_err(|e| {
            BadInput(format!(
                "--flexible-above/--rigid-below/--quiet-checks: {e}"
            ))
        })?;
        if substeps < 2 {
            return Err(BadInput(
                "--model adaptive steps multi-rate: --bond-substeps must be 2 or more (default 5)"
                    .into(),
            )
            .into());
        }
    }
    if let Some(t) = a.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()?;
    }
    if !(a.until > 0.0 && a.until.is_finite()) {
        return Err(BadInput(format!("--until = {} must be a positive u/L", a.until)).into());
    }
    if !(a.stiff_modes > 0.0 && a.stiff_modes <= 1.0) {
        return Err(BadInput(format!(
            "--stiff-modes = {} must lie in (0, 1] (1 is the paper's wire)",
            a.stiff_modes
        ))
        .into());
    }
    if a.stiff_modes != 1.0 && model == StapleModel::Rigid {
        return Err(BadInput(
            "--stiff-modes softens bonds, which a rigid pull does not have: drop it or pull flexible".into(),
        )
        .into());
    }
    if !(1..=tangle::model::MAX_BOND_SUBSTEPS).contains(&substeps) {
        return Err(BadInput(format!(
            "--bond-substeps = {} must lie in 1 to {} (1: single-rate)",
            substeps,
            tangle::model::MAX_BOND_SUBSTEPS
        ))
        .into());
    }
    if substeps != 1 && model == StapleModel::Rigid {
        return Err(BadInput(
            "--bond-substeps sub-steps bonds, which a rigid pull does not have: drop it or pull flexible".into(),
        )
        .into());
    }
    if a.mean_contacts && substeps == 1 {
        return Err(BadInput(
            "--mean-contacts changes the multi-rate step only: add --bond-substeps 2 or more, or drop it".into(),
        )
        .into());
    }
    let t = std::time::Instant::now();
    let (world, container) = match &a.state {
        Some(path) => {
            let s = tangle::checkpoint::read_state(path)
                .map_err(|e| BadInput(format!("--state {}: {e}", path.display())))?;
            let container = tangle::pipeline::job::stored_container(&s.meta.config)
                .ok_or_else(|| {
                    BadInput(format!(
                        "--state {}: its stored configuration has no pluviation.container (a state from `tangle run`?)",
                        path.display()
                    ))
                })?;
            (s.world, container)
        }
        None => settled_bed(a.staples, a.theta, a.seed)?,
    };
    println!(
        "bed: {} spheres, ready in {:.1} s",
        world.particles.len(),
        t.elapsed().as_secs_f64()
    );
    let r = time_pull(
        world,
        container,
        &PullBench {
            model,
            until: a.until,
            stiff_modes: a.stiff_modes,
            bond_substeps: substeps,
            mean_contacts: a.mean_contacts,
            adaptive: adaptive.then_some(params),
        },
    )?;
    println!(
        "{:?} pull, stiff modes {}, bond sub-steps {}{}: dt {:.3e} s, largest force {:.3e} N and bond strain {:.2e} over u/L = {}",
        a.model,
        a.stiff_modes,
        substeps,
        if a.mean_contacts {
            " (contacts see the mean motion)"
        } else {
            ""
        },
        r.dt,
        r.max_force,
        r.max_bond_strain,
        a.until
    );
    println!(
        "mean over the timed samples: force {:.4e} N, kinetic energy per staple {:.4e} J, of it internal (the staples' deformation) {:.4e} J",
        r.mean_force, r.mean_kinetic, r.mean_internal_kinetic
    );
    if let Some([median, p90, max]) = r.deflection_at_start {
        println!(
            "adaptive: deflection under load at the start, wire diameters: median {median:.3}, 90 % {p90:.3}, largest {max:.3}"
        );
    }
    if let Some((up, down, dropped)) = r.switches {
        println!(
            "adaptive: {up} switches to flexible, {down} back to rigid (kinetic energy dropped {dropped:.3e} J)"
        );
    }
    println!("steps per unit u/L: {:.4e}", r.steps_per_unit);
    println!("wall s per unit u/L: {:.4e}", r.wall_per_unit);
    println!("mean flexible staples: {:.2}", r.mean_flexible);
    Ok(())
}
