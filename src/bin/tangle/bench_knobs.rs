//! `tangle bench accuracy --knob …`: the hooked-pair study of one model knob (run time against
//! the final gap's error, `tangle::accuracy`).

use crate::cli::Knob;
use std::path::Path;
use tangle::rigid::StapleModel;

/// The hooked-pair study of one model knob: each value at 0.25 of its critical step against
/// the paper's model at `reference` × critical, wall time and final-gap error, as CSV and plot.
pub fn knob_study(knob: Knob, values: &[f64], reference: f64, out: &Path) -> anyhow::Result<()> {
    use tangle::accuracy::{hooked_pull, hooked_pull_with, row};
    use tangle::geometry::StapleGeometry;
    use tangle::{ModelParams, units::PAPER_STIFFNESS_RATIO};
    let or =
        |given: &[f64], default: &[f64]| if given.is_empty() { default } else { given }.to_vec();
    let (name, values): (&str, Vec<f64>) = match knob {
        Knob::Stiffness => (
            "stiffness",
            or(values, &[1e6, 1e7, 3e7, PAPER_STIFFNESS_RATIO]),
        ),
        Knob::StiffModes => ("stiff_modes", or(values, &[1.0, 0.3, 0.1, 0.03, 0.01])),
        Knob::BondSubsteps => ("bond_substeps", or(values, &[1.0, 2.0, 3.0, 4.0, 5.0])),
        Knob::Adaptive => ("adaptive", or(values, &[0.25, 0.5, 1.0, 2.0])),
        _ => ("spacing", or(values, &[0.3e-3, 0.375e-3, 0.45e-3])),
    };
    knob.check_values(&values)?;
    std::fs::create_dir_all(out)?;
    let r = hooked_pull(StapleModel::Flexible, reference)?;
    println!(
        "reference: paper model, fraction {reference}, {} steps, {:.2} s wall",
        r.steps, r.seconds
    );
    let mut csv = format!("{name},dt_s,steps,wall_s,final_gap_error,path_error,outcome\n");
    let mut points = Vec::new();
    for &v in &values {
        let mut params = ModelParams {
            time_step_fraction: tangle::timestep::DEFAULT_SAFETY,
            ..Default::default()
        };
        let mut geometry = StapleGeometry::default();
        match knob {
            Knob::Stiffness => params.stiffness_ratio = v,
            Knob::StiffModes => {
                params.bond_axial_shear_scale = v;
                params.rotational_inertia_scale = 1.0 / v;
            }
            Knob::BondSubsteps => params.bond_substeps = v as u32,
            Knob::Adaptive => {}
            _ => geometry.spacing = v,
        }
        let run = match knob {
            Knob::Adaptive if v > 0.0 => tangle::accuracy::hooked_pull_adaptive(
                tangle::adaptive::AdaptiveParams {
                    flexible_above: v,
                    rigid_below: 0.5 * v,
                    ..Default::default()
                },
                5,
            ),
            _ => hooked_pull_with(StapleModel::Flexible, params, geometry),
        };
        let (fields, point, text) = row(&run, &r);
        println!("{name} {v:.3e}: {text}");
        csv.push_str(&format!("{v:e},{fields}\n"));
        points.extend(point);
    }
    std::fs::write(out.join(format!("accuracy_{name}.csv")), csv)?;
    let plot = tangle::analysis::figures::Plot {
        title: format!("Hooked-pair pull-out: {name} against error"),
        x_label: "wall time (s)".into(),
        y_label: "log10 relative gap error".into(),
        curves: vec![tangle::analysis::figures::Curve {
            label: format!("{name} (reference: paper model at {reference} of critical)"),
            points,
            markers: true,
            error: None,
            color: None,
        }],
        y_range: None,
    };
    tangle::analysis::figures::save(&plot, &out.join(format!("accuracy_{name}")))?;
    println!("wrote {}/accuracy_{name}.csv, .png and .svg", out.display());
    Ok(())
}
