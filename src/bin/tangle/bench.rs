//! `tangle bench …`: timings, stability runs and the accuracy and seed studies.

use crate::BadInput;
use crate::cli::{BenchCommand, Knob, StudyArgs};
use std::time::Instant;
use tangle::bench::{BenchScene, bench_world, time_steps};
use tangle::rigid::StapleModel;

/// Runs one benchmark command.
pub fn bench(which: BenchCommand) -> anyhow::Result<()> {
    match which {
        BenchCommand::LammpsScene {
            scene,
            staples,
            seed,
            out,
        } => {
            let world = bench_world(scene, staples, seed)?;
            tangle::bench::write_lammps_scene(
                &world,
                scene,
                &tangle::scene::Container::default(),
                &out,
            )?;
            println!(
                "wrote {}/data.lmp and params.json: {} spheres, {} bonds, dt {:.4e} s",
                out.display(),
                world.particles.len(),
                world.bonds.len(),
                world.dt
            );
        }
        BenchCommand::Stability {
            scene,
            staples,
            steps,
            fractions,
            model,
        } => {
            println!(
                "{scene:?}, {staples} {model:?} staples, {steps} steps per fraction (stable = the watch never fired)"
            );
            println!(
                "{:>8} {:>11} {:>9} {:>11} {:>11} {:>11} {:>8}  outcome",
                "fraction", "dt (s)", "steps", "max KE (J)", "KE bound", "max strain", "wall s"
            );
            for f in fractions {
                let r = tangle::bench::stability_run(scene, staples, model, f, steps, 1000)?;
                let outcome = match &r.failure {
                    None => "stable".to_string(),
                    Some(e) => format!("FAILED at step {}: {}", e.step, e.cause_text),
                };
                println!(
                    "{:>8.2} {:>11.3e} {:>9} {:>11.3e} {:>11.3e} {:>11.3e} {:>8.1}  {outcome}",
                    r.fraction,
                    r.dt,
                    r.steps,
                    r.max_kinetic,
                    r.kinetic_bound,
                    r.max_bond_strain,
                    r.seconds
                );
            }
        }
        BenchCommand::Accuracy {
            knob: Knob::RigidPath,
            ..
        } => {
            return Err(BadInput(
                "--knob rigid-path is a seed-study knob (the paths agree to round-off on every step): use `tangle bench seeds --knob rigid-path`".into(),
            )
            .into());
        }
        BenchCommand::Accuracy {
            reference,
            out,
            knob:
                knob @ (Knob::Stiffness
                | Knob::Spacing
                | Knob::StiffModes
                | Knob::BondSubsteps
                | Knob::Adaptive),
            values,
            ..
        } => {
            crate::bench_knobs::knob_study(knob, &values, reference, &out)?;
        }
        BenchCommand::Accuracy {
            fractions,
            reference,
            out,
            ..
        } => {
            use tangle::accuracy::{hooked_pull, row};
            std::fs::create_dir_all(&out)?;
            let r = hooked_pull(StapleModel::Flexible, reference)?;
            println!(
                "reference: flexible, fraction {reference}, dt {:.3e} s, {} steps, {:.2} s wall, gap growth {:.3e} m",
                r.dt,
                r.steps,
                r.seconds,
                r.gap.last().unwrap_or(&0.0)
            );
            let mut csv = String::from(
                "staple_model,time_step_fraction,dt_s,steps,wall_s,final_gap_error,path_error,outcome\n",
            );
            let mut curves = Vec::new();
            // Rigid staples' critical step is the contacts' alone, so their fractions are of a
            // step ~4.7x the flexible one.
            for model in [StapleModel::Flexible, StapleModel::Rigid] {
                let name = format!("{model:?}").to_lowercase();
                let mut points = Vec::new();
                for &f in &fractions {
                    let (fields, point, text) = row(&hooked_pull(model, f), &r);
                    println!("{name} {f:.3}: {text}");
                    csv.push_str(&format!("{name},{f},{fields}\n"));
                    points.extend(point);
                }
                curves.push(tangle::analysis::figures::Curve {
                    label: format!(
                        "{model:?} staples, time_step_fraction (reference: flexible {reference})"
                    ),
                    points,
                    markers: true,
                    error: None,
                    color: None,
                });
            }
            std::fs::write(out.join("accuracy_time_step.csv"), csv)?;
            let plot = tangle::analysis::figures::Plot {
                title: "Hooked-pair pull-out: time step and staple model against error".into(),
                x_label: "wall time (s)".into(),
                y_label: "log10 relative gap error".into(),
                curves,
                y_range: None,
            };
            tangle::analysis::figures::save(&plot, &out.join("accuracy_time_step"))?;
            println!(
                "wrote {}/accuracy_time_step.csv, .png and .svg",
                out.display()
            );
        }
        BenchCommand::Models {
            study:
                StudyArgs {
                    pipeline,
                    theta,
                    seeds,
                    cycles,
                    out,
                },
        } => {
            use tangle::model_study::{
                CSV_COLUMNS, StudyConfig, csv_row, label, run_study, summary_line, summary_tables,
            };
            let spec = tangle::pipeline::spec::PipelineSpec::load(&pipeline)
                .map_err(|e| BadInput(e.to_string()))?;
            std::fs::create_dir_all(&out)?;
            let (fl, ri) = (StapleModel::Flexible, StapleModel::Rigid);
            // The paper's model, all rigid, and rigid until the pull (where staples bend).
            let configs: Vec<StudyConfig> = [[fl, fl, fl], [ri, ri, ri], [ri, ri, fl]]
                .into_iter()
                .map(|models| StudyConfig {
                    label: label(&models),
                    spec: spec.clone(),
                    models,
                    rigid_path: tangle::step::RigidPath::default(),
                })
                .collect();
            let mut csv = format!("models,{CSV_COLUMNS}");
            let results = run_study(&configs, theta, &seeds, cycles, |c, r| {
                println!("{}", summary_line(&c.label, r));
                csv.push_str(&csv_row(&c.label, r));
            })?;
            std::fs::write(out.join("models.csv"), &csv)?;
            let names: Vec<String> = configs.iter().map(|c| c.label.clone()).collect();
            let md = format!(
                "# Rigid against flexible staples\n\n`tangle bench models --pipeline {} --theta {theta} --seeds {} --cycles {cycles}`: \
                 staple models of pluviation-vibration-pull as named, {} seeds each; mean ± 95 % confidence half-width over seeds \
                 (Student's t; differences from {} by Welch).\n\n{}",
                pipeline.display(),
                join_seeds(&seeds),
                seeds.len(),
                names[0],
                summary_tables(&names, &results)
            );
            std::fs::write(out.join("models.md"), &md)?;
            println!("{md}");
            println!("wrote {}/models.csv and .md", out.display());
        }
        BenchCommand::Seeds {
            knob,
            values,
            study,
        } => seed_study(knob, &values, &study)?,
        BenchCommand::Entanglement { staples, seed } => {
            let world = bench_world(BenchScene::Pluviation, staples, seed)?;
            let t = Instant::now();
            let mean = tangle::analysis::entanglement::mean_entanglement(&world, true);
            println!(
                "{staples} staples: <T> = {mean:.3} (reciprocal), counted in {:.3} s",
                t.elapsed().as_secs_f64()
            );
        }
        BenchCommand::Pull(args) => crate::bench_pull::run(&args)?,
        BenchCommand::Speed {
            scene,
            staples,
            steps,
            warmup,
            seed,
            threads,
            model,
            state,
            skin,
            phases,
            rigid_path,
            roofline,
        } => {
            if let Some(t) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build_global()?;
            }
            let mut world = match &state {
                Some(path) => tangle::bench::bench_world_from_state(scene, path)?,
                None => bench_world(scene, staples, seed)?,
            };
            world.set_staple_model(model);
            if let Some(s) = skin {
                // The pair list grows with the cube of the skin: a skin in metres meant as
                // diameters (0.5) would list every pair of the bed and exhaust the memory.
                let d = 2.0 * world.particles.radius.iter().cloned().fold(0.0, f64::max);
                if !(s >= 0.0 && s <= 4.0 * d) {
                    return Err(BadInput(format!(
                        "--skin {s} m is outside 0 to 4 sphere diameters (0 to {:.3e} m); give it in metres, e.g. {:.3e} for half a diameter",
                        4.0 * d,
                        0.5 * d
                    ))
                    .into());
                }
                world.skin = s;
            }
            println!(
                "scene {scene:?} ({model:?} staples{}): {} staples, {} spheres, {} bonds, dt {:.4e} s, skin {:.3e} m, {} threads",
                if model == tangle::rigid::StapleModel::Rigid {
                    format!(", {rigid_path:?} path")
                } else {
                    String::new()
                },
                world.staples.len(),
                world.particles.len(),
                world.bonds.len(),
                world.dt,
                world.skin,
                rayon::current_num_threads()
            );
            let r = time_steps(&mut world, warmup, steps, phases, rigid_path);
            println!(
                "{} steps in {:.3} s ({:.1} steps/s, {} neighbour rebuilds)",
                r.steps,
                r.seconds,
                r.steps as f64 / r.seconds,
                r.rebuilds
            );
            let per_simulated_second = r.seconds / (r.steps as f64 * world.dt);
            println!(
                "wall time per simulated second: {per_simulated_second:.4e} s ({:.4e} s per 20 Hz vibration cycle)",
                per_simulated_second / 20.0
            );
            println!(
                "sphere pairs listed at the end: {} ({} with contact history)",
                r.listed_pairs.0, r.listed_pairs.1
            );
            if r.segment_lists != (0, 0) {
                println!(
                    "segment pairs listed at the end: {}, segment-list builds: {}",
                    r.segment_lists.0, r.segment_lists.1
                );
            }
            if let Some(c) = &r.phases {
                println!(
                    "phases ({:.3} s of {:.3} s): {}",
                    c.total(),
                    r.seconds,
                    c.report()
                );
            }
            if roofline {
                print_roofline(&world, &r, model);
            }
            println!("sphere-steps/s: {:.4e}", r.sphere_steps_per_second());
            if scene == BenchScene::Vibration {
                println!("wall s per cycle: {:.3}", per_simulated_second / 20.0);
            }
        }
    }
    Ok(())
}

/// The roofline of a timed flexible run: bytes and flops per sphere-step and pass, the triad
/// bandwidth out of cache (three 256 MiB arrays) and in cache (three 2 MiB arrays: in cache
/// where the last-level cache holds 6 MiB, a memory figure where it does not), and the
/// measured time per sphere-step against the time its bytes take at each.
fn print_roofline(
    world: &tangle::World,
    r: &tangle::bench::SpeedResult,
    model: tangle::rigid::StapleModel,
) {
    if model != tangle::rigid::StapleModel::Flexible {
        println!("roofline: flexible staples only");
        return;
    }
    let passes = tangle::roofline::flexible_step_traffic(world, r.listed_pairs.0, r.listed_pairs.1);
    println!("roofline of the flexible step, per sphere-step:");
    for p in &passes {
        println!(
            "  {:<14} {:7.1} B {:7.1} flops ({})",
            p.pass, p.bytes, p.flops, p.flops_source
        );
    }
    let bytes: f64 = passes.iter().map(|p| p.bytes).sum();
    let flops: f64 = passes.iter().map(|p| p.flops).sum();
    println!("  {:<14} {bytes:7.1} B {flops:7.1} flops", "total");
    let dram = tangle::roofline::triad_bandwidth(256 << 20, 5);
    let cache = tangle::roofline::triad_bandwidth(2 << 20, 50);
    let threads = rayon::current_num_threads();
    println!(
        "memory bandwidth (STREAM triad, {threads} threads): {dram:.1} GB/s out of cache, {cache:.1} GB/s in cache"
    );
    let measured = 1e9 / r.sphere_steps_per_second();
    let (floor_dram, floor_cache) = (bytes / dram, bytes / cache);
    println!(
        "measured {measured:.1} ns per sphere-step; its bytes take {floor_dram:.1} ns at the out-of-cache bandwidth ({:.1}x), {floor_cache:.1} ns in cache ({:.1}x); {:.2} GFLOP/s",
        measured / floor_dram,
        measured / floor_cache,
        flops / measured
    );
}

/// Seeds written as the command line takes them.
fn join_seeds(seeds: &[u64]) -> String {
    seeds
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// `v` as the shorter of its plain and exponent forms, both exact (1e8, not 100000000; 0.125,
/// not 1.25e-1).
fn short_number(v: f64) -> String {
    let (plain, exponent) = (v.to_string(), format!("{v:e}"));
    if exponent.len() < plain.len() {
        exponent
    } else {
        plain
    }
}

/// `tangle bench seeds`: one knob's values over seeds (see [`tangle::model_study`]), as CSV,
/// markdown tables and a plot of each value's ⟨ln F_s⟩ shift against its wall time.
fn seed_study(knob: Knob, values: &[f64], study: &StudyArgs) -> anyhow::Result<()> {
    let StudyArgs {
        pipeline,
        theta,
        seeds,
        cycles,
        out,
    } = study;
    let (theta, cycles) = (*theta, *cycles);
    let spec = tangle::pipeline::spec::PipelineSpec::load(pipeline)
        .map_err(|e| BadInput(e.to_string()))?;
    use tangle::model_study::{
        CSV_COLUMNS, StudyConfig, csv_row, difference_ci95, run_study, summary_line, summary_tables,
    };
    let (name, flag, defaults): (&str, &str, &[f64]) = match knob {
        Knob::TimeStep => ("time_step", "time-step", &[0.125, 0.25, 0.5]),
        Knob::RigidTimeStep => ("rigid_time_step", "rigid-time-step", &[0.25, 0.5, 1.0]),
        Knob::RigidPath => ("rigid_path", "rigid-path", &[0.0, 1.0]),
        Knob::Stiffness => ("stiffness", "stiffness", &[1e8, 3e7, 1e7]),
        Knob::Spacing => ("spacing", "spacing", &[0.375e-3, 0.45e-3, 0.55e-3]),
        Knob::StiffModes => ("stiff_modes", "stiff-modes", &[1.0, 0.1, 0.03]),
        Knob::BondSubsteps => ("bond_substeps", "bond-substeps", &[1.0, 4.0]),
        Knob::Adaptive => ("adaptive", "adaptive", &[0.0, 1.0]),
    };
    let values = if values.is_empty() { defaults } else { values };
    knob.check_values(values)?;
    if values.len() < 2 {
        return Err(
            BadInput("--values needs a reference and at least one other value".into()).into(),
        );
    }
    let path_of = |v: f64| {
        if v == 0.0 {
            tangle::step::RigidPath::Spheres
        } else {
            tangle::step::RigidPath::Segments
        }
    };
    if knob == Knob::RigidPath && values.iter().any(|&v| v != 0.0 && v != 1.0) {
        return Err(BadInput(
            "--knob rigid-path takes --values 0 (the sphere path) and 1 (the segment path)".into(),
        )
        .into());
    }
    let shown: Vec<String> = values
        .iter()
        .map(|&v| match knob {
            Knob::RigidPath => format!("{:?}", path_of(v)).to_lowercase(),
            _ => short_number(v),
        })
        .collect();
    let configs: Vec<StudyConfig> = values
        .iter()
        .zip(&shown)
        .map(|(&v, shown)| {
            let mut spec = spec.clone();
            match knob {
                Knob::TimeStep => spec.model.time_step_fraction = v,
                Knob::RigidTimeStep => spec.model.rigid_time_step_fraction = Some(v),
                Knob::RigidPath => {}
                Knob::Stiffness => spec.model.stiffness_ratio = v,
                Knob::Spacing => spec.pluviation.staple.spacing = v,
                Knob::StiffModes => {
                    spec.pull.bond_axial_shear_scale = Some(v);
                    spec.pull.rotational_inertia_scale = Some(1.0 / v);
                }
                Knob::BondSubsteps => spec.pull.bond_substeps = Some(v as u32),
                Knob::Adaptive if v > 0.0 => {
                    spec.pull.bond_substeps = Some(5);
                    spec.pull.adaptive = Some(tangle::adaptive::AdaptiveParams {
                        flexible_above: v,
                        rigid_below: 0.5 * v,
                        ..Default::default()
                    });
                    spec.model.multi_rate_mean_contacts = true;
                }
                Knob::Adaptive => {}
            }
            let models = [
                spec.pluviation.staple_model,
                spec.vibration.staple_model,
                spec.pull.staple_model,
            ];
            StudyConfig {
                label: format!("{name}={shown}"),
                spec,
                models,
                rigid_path: match knob {
                    Knob::RigidPath => path_of(v),
                    _ => tangle::step::RigidPath::default(),
                },
            }
        })
        .collect();
    std::fs::create_dir_all(out)?;
    let mut csv = format!("{name},{CSV_COLUMNS}");
    let results = run_study(&configs, theta, seeds, cycles, |c, r| {
        println!("{}", summary_line(&c.label, r));
        csv.push_str(&csv_row(&c.label[name.len() + 1..], r));
    })?;
    let stem = out.join(format!("seeds_{name}"));
    std::fs::write(stem.with_extension("csv"), &csv)?;
    let labels: Vec<String> = configs.iter().map(|c| c.label.clone()).collect();
    let md = format!(
        "# {name} over seeds\n\n`tangle bench seeds --knob {flag} --values {} --pipeline {} --theta {theta} --seeds {} --cycles {cycles}`: \
         staple models of pluviation-vibration-pull {}, {} seeds per value; mean ± 95 % confidence half-width over seeds \
         (Student's t; differences from {} by Welch).\n\n{}",
        values
            .iter()
            .map(|&v| short_number(v))
            .collect::<Vec<_>>()
            .join(","),
        pipeline.display(),
        join_seeds(seeds),
        tangle::model_study::label(&configs[0].models),
        seeds.len(),
        labels[0],
        summary_tables(&labels, &results)
    );
    std::fs::write(stem.with_extension("md"), &md)?;
    println!("{md}");
    // ⟨ln F_s⟩ shift of each value from the reference against its mean wall time per chain.
    let ln_f = |c: &Vec<tangle::model_study::ChainResult>| -> Vec<f64> {
        c.iter().map(|r| r.mean_ln_strength()).collect()
    };
    let wall = |c: &Vec<tangle::model_study::ChainResult>| -> f64 {
        c.iter().map(|r| r.wall_s.iter().sum::<f64>()).sum::<f64>() / c.len() as f64
    };
    let (mut points, mut error) = (Vec::new(), Vec::new());
    for c in &results {
        let (d, h) = difference_ci95(&ln_f(c), &ln_f(&results[0]));
        points.push((wall(c), d));
        error.push(if h.is_finite() { h } else { 0.0 });
    }
    let plot = tangle::analysis::figures::Plot {
        title: format!("{name} over seeds: strength shift against wall time"),
        x_label: "wall time per chain (s)".into(),
        y_label: format!("⟨ln F_s⟩ − ⟨ln F_s⟩ at {}", labels[0]),
        curves: vec![tangle::analysis::figures::Curve {
            label: format!("{name} = {} (95 % CI over seeds)", shown.join(", ")),
            points,
            markers: true,
            error: Some(error),
            color: None,
        }],
        y_range: None,
    };
    tangle::analysis::figures::save(&plot, &stem)?;
    println!("wrote {}.csv, .md, .png and .svg", stem.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::short_number;

    #[test]
    fn knob_values_print_short_and_parse_back_exactly() {
        for (v, text) in [
            (1e8, "1e8"),
            (3e7, "3e7"),
            (0.125, "0.125"),
            (0.000375, "3.75e-4"),
            (0.00045, "4.5e-4"),
            (0.5, "0.5"),
        ] {
            assert_eq!(short_number(v), text);
            assert_eq!(text.parse::<f64>().unwrap(), v);
        }
    }
}
