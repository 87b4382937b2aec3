//! `tangle bench pull`: the cost of a unit of u/L (`tangle::pull_bench`).

use crate::BadInput;
use crate::cli::PullArgs;
use tangle::pull_bench::{PullBench, settled_bed, time_pull};
use tangle::rigid::StapleModel;

/// Runs `tangle bench pull` and prints its figures, the two the issue asks for last.
pub fn run(a: &PullArgs) -> anyhow::Result<()> {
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
    if a.stiff_modes != 1.0 && a.model == StapleModel::Rigid {
        return Err(BadInput(
            "--stiff-modes softens bonds, which a rigid pull does not have: drop it or pull flexible".into(),
        )
        .into());
    }
    if !(1..=tangle::model::MAX_BOND_SUBSTEPS).contains(&a.bond_substeps) {
        return Err(BadInput(format!(
            "--bond-substeps = {} must lie in 1 to {} (1: single-rate)",
            a.bond_substeps,
            tangle::model::MAX_BOND_SUBSTEPS
        ))
        .into());
    }
    if a.bond_substeps != 1 && a.model == StapleModel::Rigid {
        return Err(BadInput(
            "--bond-substeps sub-steps bonds, which a rigid pull does not have: drop it or pull flexible".into(),
        )
        .into());
    }
    if a.mean_contacts && a.bond_substeps == 1 {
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
            model: a.model,
            until: a.until,
            stiff_modes: a.stiff_modes,
            bond_substeps: a.bond_substeps,
            mean_contacts: a.mean_contacts,
        },
    )?;
    println!(
        "{:?} pull, stiff modes {}, bond sub-steps {}{}: dt {:.3e} s, largest force {:.3e} N and bond strain {:.2e} over u/L = {}",
        a.model,
        a.stiff_modes,
        a.bond_substeps,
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
    println!("steps per unit u/L: {:.4e}", r.steps_per_unit);
    println!("wall s per unit u/L: {:.4e}", r.wall_per_unit);
    Ok(())
}
