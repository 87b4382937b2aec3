//! The `tangle` command line.

mod bench;
mod bench_knobs;
mod bench_pull;
mod cli;

use clap::Parser;
use cli::{Cli, Command};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tangle::scene::file::SceneFile;

/// An error caused by the user's input (exit code 2) rather than a failure (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// A run that stopped on request after saving its checkpoints (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Interrupted(String);

/// A single job that cannot start yet (exit code 4): its input is not done, or it is held.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct NotReady(String);

fn main() {
    let cli = Cli::parse();
    let code = match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("tangle: error: {e:#}");
            if e.downcast_ref::<BadInput>().is_some() {
                2
            } else if e.downcast_ref::<Interrupted>().is_some() {
                tangle::interrupt::EXIT_INTERRUPTED
            } else if e.downcast_ref::<NotReady>().is_some() {
                tangle::pipeline::EXIT_NOT_READY
            } else {
                1
            }
        }
    };
    std::process::exit(code);
}

/// The default pipeline, built into the binary.
const QUICK_PIPELINE: &str = include_str!("../../../pipelines/quick.toml");

/// Turns SIGTERM and SIGINT into a stop request; a watcher exits with code 3 as soon as no stage
/// is still saving a checkpoint (stages without one are abandoned: their outputs are atomic).
fn stop_on_signals() -> anyhow::Result<()> {
    tangle::interrupt::install()?;
    std::thread::spawn(|| {
        while !tangle::interrupt::requested() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        eprintln!("tangle: stop requested; saving checkpoints before exiting");
        loop {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if !tangle::interrupt::checkpointing() {
                // Give the runner a moment to report and exit by itself (a stage may start
                // saving in that moment: then wait for it).
                std::thread::sleep(std::time::Duration::from_millis(500));
                if tangle::interrupt::checkpointing() {
                    continue;
                }
                eprintln!("tangle: stopped on request; run the same command again to resume");
                tangle::pipeline::lock::release_all();
                std::process::exit(tangle::interrupt::EXIT_INTERRUPTED);
            }
        }
    });
    Ok(())
}

/// Analysis, then the viewer files: XDMF sidecars beside every state, and PNG snapshots in
/// `<dir>/analysis/figures/snapshots/` when a Python with vtk is at hand. Returns summary.md.
fn analyze_and_view(
    dir: &Path,
    options: &tangle::analysis::report::AnalysisOptions,
) -> anyhow::Result<PathBuf> {
    let summary = tangle::analysis::report::analyze_options(dir, options)?;
    let sidecars = tangle::view::write_run_views(dir, options.reciprocal)?;
    println!("views: {} XDMF sidecars beside the states", sidecars.len());
    render_snapshots(dir);
    Ok(summary)
}

fn render_snapshots(dir: &Path) {
    let out = dir.join("analysis/figures/snapshots");
    match tangle::view::render::render_run(dir, &out) {
        Ok(files) => println!("snapshots: {} PNG in {}", files.len(), out.display()),
        Err(e) => eprintln!("tangle: snapshots skipped: {e}"),
    }
}

/// The pipeline file's text (the embedded quick.toml without a path).
fn pipeline_text(path: &Option<PathBuf>) -> anyhow::Result<String> {
    match path {
        Some(p) => Ok(std::fs::read_to_string(p)
            .map_err(|e| BadInput(format!("{}: cannot read: {e}", p.display())))?),
        None => Ok(QUICK_PIPELINE.to_string()),
    }
}

/// Parses `--time-per-stage` into the resources it overrides.
fn parse_stage_times(
    text: &str,
    r: &mut tangle::pipeline::slurm::SlurmResources,
) -> Result<(), BadInput> {
    for item in text.split(',').filter(|s| !s.is_empty()) {
        let (stage, time) = item.split_once('=').ok_or_else(|| {
            BadInput(format!(
                "--time-per-stage: `{item}` is not STAGE=TIME (e.g. vibration=2-00:00:00)"
            ))
        })?;
        let slot = match stage.trim() {
            "pluviation" => &mut r.time_pluviation,
            "vibration" => &mut r.time_vibration,
            "pull" => &mut r.time_pull,
            other => {
                return Err(BadInput(format!(
                    "--time-per-stage: unknown stage `{other}` (allowed: pluviation, vibration, pull)"
                )));
            }
        };
        *slot = Some(time.trim().to_string());
    }
    Ok(())
}

fn load_pipeline(path: &Option<PathBuf>) -> anyhow::Result<tangle::pipeline::PipelineSpec> {
    match path {
        Some(p) => {
            Ok(tangle::pipeline::PipelineSpec::load(p).map_err(|e| BadInput(e.to_string()))?)
        }
        None => {
            let mut spec = tangle::pipeline::PipelineSpec::parse(QUICK_PIPELINE)
                .map_err(|e| BadInput(format!("embedded quick.toml: {e}")))?;
            if spec.name.is_empty() {
                spec.name = "quick".into();
            }
            spec.normalise()
                .map_err(|e| BadInput(format!("embedded quick.toml: {e}")))?;
            Ok(spec)
        }
    }
}

fn run_scene(file: &Path, out: Option<PathBuf>) -> anyhow::Result<()> {
    let scene = SceneFile::load(file).map_err(|e| BadInput(e.to_string()))?;
    let stem = file
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let out = out.unwrap_or_else(|| Path::new("runs").join(stem));
    std::fs::create_dir_all(&out)?;
    let model = tangle::Model::new(scene.model, scene.pluviation.staple)
        .map_err(|e| BadInput(e.to_string()))?;

    let mut world = scene
        .pluviation
        .build(model)
        .map_err(|e| BadInput(e.to_string()))?;
    println!(
        "pluviation: {} staples, {} spheres, dt {:.3e} s ...",
        world.staples.len(),
        world.particles.len(),
        world.dt
    );
    tangle::scene::run::run_scene(&scene, &mut world, &out)?;
    println!("outputs in {}", out.display());
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run {
            pipeline,
            out,
            jobs,
            only,
            digests,
        } => {
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            let jobs = jobs.unwrap_or_else(|| {
                (std::thread::available_parallelism().map_or(1, |n| n.get()) / 2).max(1)
            });
            stop_on_signals()?;
            let t = Instant::now();
            let measured = match &digests {
                Some(d) => {
                    let (m, stale) =
                        tangle::analysis::reproduction_digest::measured_jobs(&spec, &out, d)
                            .map_err(|e| BadInput(e.to_string()))?;
                    for s in stale {
                        eprintln!("not counted as measured: {s}");
                    }
                    m
                }
                None => Default::default(),
            };
            if let Some(id) = only {
                return match tangle::pipeline::run_only_measured(&spec, &out, &id, &measured) {
                    Ok(n) => {
                        if n > 0 {
                            println!("done: {id} in {:.1} s", t.elapsed().as_secs_f64());
                        }
                        Ok(())
                    }
                    Err(tangle::pipeline::RunError::BadInput(m)) => Err(BadInput(m).into()),
                    Err(tangle::pipeline::RunError::Interrupted(m)) => Err(Interrupted(m).into()),
                    Err(tangle::pipeline::RunError::NotReady(m)) => Err(NotReady(m).into()),
                    Err(e) => Err(e.into()),
                };
            }
            match tangle::pipeline::run_measured(&spec, &out, jobs, &measured) {
                Ok(0) if out.join("analysis/summary.md").exists() => {}
                // A fresh machine with every job in the digests has no states to analyse.
                Ok(0) if !measured.is_empty() => {}
                Ok(n) => {
                    if n > 0 {
                        println!(
                            "done: {n} stages in {:.1} s; results in {}",
                            t.elapsed().as_secs_f64(),
                            out.display()
                        );
                    }
                    let summary = analyze_and_view(&out, &Default::default())?;
                    println!("analysis: {}", summary.display());
                }
                Err(tangle::pipeline::RunError::BadInput(m)) => return Err(BadInput(m).into()),
                Err(tangle::pipeline::RunError::Interrupted(m)) => {
                    return Err(Interrupted(m).into());
                }
                Err(e) => return Err(e.into()),
            }
        }
        Command::Jobs { pipeline } => {
            print_lines(tangle::pipeline::job_ids(&load_pipeline(&pipeline)?))?;
        }
        Command::Slurm {
            pipeline,
            out,
            dir,
            partition,
            account,
            time_per_stage,
            mem,
            cpus_per_task,
            signal_margin,
            sbatch_args,
            max_array_size,
            max_running,
            name,
            submit,
            dry_run,
        } => {
            use tangle::pipeline::slurm;
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            let out = std::path::absolute(&out)?;
            let mut resources = slurm::SlurmResources {
                partition,
                account,
                mem,
                cpus_per_task,
                signal_margin_s: signal_margin,
                ..Default::default()
            };
            if let Some(t) = time_per_stage {
                parse_stage_times(&t, &mut resources)?;
            }
            let opts = slurm::SlurmOptions {
                dir,
                resources,
                sbatch_args,
                max_array_size,
                max_running,
                name,
                tangle: std::env::current_exe()?,
            };
            let export = slurm::export(&spec, &out, &opts).map_err(BadInput)?;
            if dry_run {
                print!("{}", export.submit);
                return Ok(());
            }
            let copy = slurm::pipeline_copy(&spec, &pipeline_text(&pipeline)?);
            slurm::write(&export, &copy)
                .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", export.dir.display()))?;
            let submit_sh = export.dir.join("submit.sh");
            for a in &export.arrays {
                println!(
                    "{:<12} {} tasks, time limit {}{}",
                    a.stage,
                    a.jobs.len(),
                    a.time,
                    a.after
                        .as_ref()
                        .map_or(String::new(), |p| format!(", each after its own {p} task"))
                );
            }
            if submit {
                let status = std::process::Command::new("bash")
                    .arg(&submit_sh)
                    .status()?;
                if !status.success() {
                    anyhow::bail!("{} failed ({status})", submit_sh.display());
                }
                println!("job ids: {}", export.dir.join("jobids.txt").display());
                print!(
                    "{}",
                    std::fs::read_to_string(export.dir.join("jobids.txt"))?
                );
            } else {
                println!(
                    "wrote {}; submit with: bash {}",
                    export.dir.display(),
                    submit_sh.display()
                );
            }
        }
        Command::Status { pipeline, out } => {
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            let head = format!("pipeline `{}` in {}", spec.name, out.display());
            let lines = tangle::pipeline::status(&spec, &out);
            print_lines(std::iter::once(head).chain(lines.into_iter().map(|l| format!("  {l}"))))?;
        }
        Command::Scene { file, out } => run_scene(&file, out)?,
        Command::Export { dir, format, out } => {
            if !dir.is_dir() {
                return Err(BadInput(format!("{}: no such run folder", dir.display())).into());
            }
            let out = out.unwrap_or_else(|| dir.join("export").join(format.extension()));
            let files = tangle::view::export_run(&dir, &out, format, true)?;
            println!("{} states written to {}", files.len(), out.display());
        }
        Command::Render { dir } => {
            if !dir.is_dir() {
                return Err(BadInput(format!("{}: no such run folder", dir.display())).into());
            }
            let sidecars = tangle::view::write_run_views(&dir, true)?;
            println!("views: {} XDMF sidecars beside the states", sidecars.len());
            let out = dir.join("analysis/figures/snapshots");
            let files = tangle::view::render::render_run(&dir, &out)?;
            for f in &files {
                println!("{}", f.display());
            }
        }
        Command::Peaks {
            curve,
            drop,
            floor_fraction,
            floor_n,
        } => {
            let rule = tangle::analysis::peaks::PeakRule {
                drop,
                floor_fraction,
                floor_force: floor_n,
            };
            let report = tangle::analysis::commands::peaks_report(&curve, &rule)
                .map_err(|e| BadInput(e.to_string()))?;
            print!("{report}");
        }
        Command::Entangle {
            state,
            nets,
            one_way,
        } => {
            let report = tangle::analysis::commands::entangle_report(&state, nets, !one_way)
                .map_err(|e| BadInput(e.to_string()))?;
            print!("{report}");
        }
        Command::Reproduce {
            main,
            checks,
            sizes,
            runs,
            out,
        } => {
            use tangle::analysis::reproduction_digest::Source;
            let source = |a: &String| Source::parse(a, &runs).map_err(|e| BadInput(e.to_string()));
            let inputs = tangle::analysis::reproduction_report::ReportInputs {
                main: source(&main)?,
                checks: checks.iter().map(source).collect::<Result<_, _>>()?,
                sizes: sizes.iter().map(source).collect::<Result<_, _>>()?,
            };
            let verdicts = tangle::analysis::reproduction_report::write_report(&inputs, &out)?;
            for (n, v) in verdicts {
                println!("claim {n}: {}", v.text());
            }
            println!("wrote {}", out.display());
        }
        Command::Compare {
            reference,
            other,
            reference_label,
            other_label,
            out,
            one_way,
        } => {
            for d in [&reference, &other] {
                if !d.is_dir() {
                    return Err(BadInput(format!("{}: no such run folder", d.display())).into());
                }
            }
            let out = out.unwrap_or_else(|| other.join("compare"));
            let options = tangle::analysis::report::AnalysisOptions {
                reciprocal: !one_way,
                ..Default::default()
            };
            let md = tangle::analysis::compare::compare_runs(
                [(&reference, &reference_label), (&other, &other_label)],
                &out,
                &options,
            )?;
            println!("{md}");
            println!("wrote {}/compare.csv and compare.md", out.display());
        }
        Command::Analyze {
            dir,
            one_way,
            nets,
            floor_weights,
        } => {
            if !dir.is_dir() {
                return Err(BadInput(format!("{}: no such run folder", dir.display())).into());
            }
            if !(floor_weights.is_finite() && floor_weights >= 0.0) {
                return Err(BadInput(format!(
                    "--floor-weights = {floor_weights} must be a number >= 0"
                ))
                .into());
            }
            let options = tangle::analysis::report::AnalysisOptions {
                reciprocal: !one_way,
                nets,
                floor_weights,
                ..Default::default()
            };
            let summary = analyze_and_view(&dir, &options)?;
            println!("{}", std::fs::read_to_string(&summary)?);
            println!("analysis: {}", summary.display());
        }
        Command::Bench { which } => bench::bench(which)?,
    }
    Ok(())
}

/// Prints `lines` to stdout; a reader that stops early (`tangle status | head`) ends the output
/// quietly instead of with a panic on the broken pipe.
fn print_lines(lines: impl IntoIterator<Item = String>) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for line in lines {
        match writeln!(out, "{line}") {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
            r => r?,
        }
    }
    match out.flush() {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}
