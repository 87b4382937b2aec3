//! The `tangle` command line.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tangle::bench::{BenchScene, bench_world, time_steps};
use tangle::output::{write_series_csv, write_state_csv};
use tangle::scene::file::SceneFile;

#[derive(Parser)]
#[command(name = "tangle", version, about = "DEM engine for entangled staples")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs or resumes a pipeline (default: the embedded pipelines/quick.toml).
    Run {
        /// Pipeline file (TOML).
        pipeline: Option<PathBuf>,
        /// Output folder (default: `runs/<pipeline name>/`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Jobs run at once (default: 1 per 2 cores; each job also uses every core for its steps).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Shows each job's stages: done, partial, pending, stale.
    Status {
        /// Pipeline file (TOML).
        pipeline: Option<PathBuf>,
        /// Output folder (default: `runs/<pipeline name>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Analyses a run folder: strengths, fits, entanglement, rates, force chains.
    Analyze {
        /// The run folder (e.g. runs/quick).
        dir: PathBuf,
        /// Count one-way engagement (j crosses i's nets) instead of the paper's reciprocal one.
        #[arg(long)]
        one_way: bool,
    },
    /// Runs a scene file's pluviation → vibration → pull and writes series and states as CSV.
    Scene {
        /// The scene file (TOML; see `tangle::scene::file`).
        file: PathBuf,
        /// Output folder (default: `runs/<file stem>/`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        which: BenchCommand,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Times the entanglement count (nets, reciprocal) of a pluviation start of N staples.
    Entanglement {
        /// Number of staples.
        #[arg(long, default_value_t = 1000)]
        staples: usize,
        /// Random seed of the placement.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Times the step loop on a benchmark scene; the last line is `sphere-steps/s: <number>`.
    Speed {
        /// Scene to run.
        #[arg(long, value_enum, default_value_t = BenchScene::Pluviation)]
        scene: BenchScene,
        /// Number of staples (54 spheres each).
        #[arg(long, default_value_t = 100)]
        staples: usize,
        /// Timed steps.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Untimed steps before timing.
        #[arg(long, default_value_t = 200)]
        warmup: u64,
        /// Random seed of the placement.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
}

/// An error caused by the user's input (exit code 2) rather than a failure (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct BadInput(String);

fn main() {
    let cli = Cli::parse();
    let code = match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("tangle: error: {e:#}");
            if e.downcast_ref::<BadInput>().is_some() {
                2
            } else {
                1
            }
        }
    };
    std::process::exit(code);
}

/// The default pipeline, built into the binary.
const QUICK_PIPELINE: &str = include_str!("../../pipelines/quick.toml");

fn load_pipeline(path: &Option<PathBuf>) -> anyhow::Result<tangle::pipeline::PipelineSpec> {
    match path {
        Some(p) => {
            Ok(tangle::pipeline::PipelineSpec::load(p).map_err(|e| BadInput(e.to_string()))?)
        }
        None => {
            let mut spec: tangle::pipeline::PipelineSpec = toml::from_str(QUICK_PIPELINE)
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

    let t = Instant::now();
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
    let pl = scene.pluviation.settle(&mut world)?;
    write_series_csv(
        &out.join("pluviation.csv"),
        &[
            ("time_s", &pl.settle.time),
            ("kinetic_per_staple_J", &pl.settle.kinetic_per_staple),
            ("bed_height_m", &pl.settle.bed_height),
        ],
    )?;
    write_state_csv(&out.join("state_pluviation.csv"), &world)?;
    println!(
        "pluviation: settled at t = {:.3} s ({} steps) in {:.1} s wall: bed height {:.2} mm, packing fraction {:.3}",
        world.time,
        pl.steps,
        t.elapsed().as_secs_f64(),
        pl.bed_height * 1e3,
        pl.packing_fraction
    );

    if scene.vibration.cycles > 0 {
        let t = Instant::now();
        let vib = scene.vibration;
        let mut rec = tangle::stage::VibrationRecord::default();
        vib.run(&mut world, &mut rec, &[], |_, _, _| {});
        write_series_csv(
            &out.join("vibration.csv"),
            &[
                ("time_s", &rec.time),
                ("cycle", &rec.cycle),
                ("container_z_m", &rec.container_z),
                ("kinetic_per_staple_J", &rec.kinetic_per_staple),
                ("bed_height_m", &rec.bed_height),
                ("top_m", &rec.top),
            ],
        )?;
        write_state_csv(&out.join("state_vibration.csv"), &world)?;
        println!(
            "vibration: {} cycles at {} Hz (Γ = {:.2}, {:.0} steps/cycle) in {:.1} s wall",
            vib.cycles,
            vib.frequency,
            rec.gamma,
            rec.steps_per_cycle,
            t.elapsed().as_secs_f64()
        );
    }

    let t = Instant::now();
    let snap_dir = out.clone();
    let mut snap_err = None;
    let rec = scene.pull.run(&mut world, |r, w| {
        if let Err(e) = write_state_csv(&snap_dir.join(format!("state_pull_u{r:.3}.csv")), w) {
            snap_err.get_or_insert(e);
        }
    });
    if let Some(e) = snap_err {
        return Err(e.into());
    }
    write_series_csv(
        &out.join("pull.csv"),
        &[
            ("time_s", &rec.time),
            ("extension_m", &rec.extension),
            ("extension_ratio", &rec.extension_ratio),
            ("force_left_N", &rec.force_left),
            ("force_right_N", &rec.force_right),
            ("force_N", &rec.force),
        ],
    )?;
    let fmax = rec.force.iter().cloned().fold(0.0, f64::max);
    println!(
        "pull: L = {:.1} mm, speed {:.2e} m/s, to u/L = {} in {:.1} s wall: peak force {:.3e} N",
        rec.separation * 1e3,
        rec.speed,
        scene.pull.max_extension_ratio,
        t.elapsed().as_secs_f64(),
        fmax
    );
    println!("outputs in {}", out.display());
    Ok(())
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run {
            pipeline,
            out,
            jobs,
        } => {
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            let jobs = jobs.unwrap_or_else(|| {
                (std::thread::available_parallelism().map_or(1, |n| n.get()) / 2).max(1)
            });
            let t = Instant::now();
            match tangle::pipeline::run(&spec, &out, jobs) {
                Ok(0) if out.join("analysis/summary.md").exists() => {}
                Ok(n) => {
                    if n > 0 {
                        println!(
                            "done: {n} stages in {:.1} s; results in {}",
                            t.elapsed().as_secs_f64(),
                            out.display()
                        );
                    }
                    let summary = tangle::analysis::report::analyze(&out)?;
                    println!("analysis: {}", summary.display());
                }
                Err(tangle::pipeline::RunError::BadInput(m)) => return Err(BadInput(m).into()),
                Err(e) => return Err(e.into()),
            }
        }
        Command::Status { pipeline, out } => {
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            println!("pipeline `{}` in {}", spec.name, out.display());
            for line in tangle::pipeline::status(&spec, &out) {
                println!("  {line}");
            }
        }
        Command::Scene { file, out } => run_scene(&file, out)?,
        Command::Analyze { dir, one_way } => {
            if !dir.is_dir() {
                return Err(BadInput(format!("{}: no such run folder", dir.display())).into());
            }
            let summary = tangle::analysis::report::analyze_with(&dir, !one_way)?;
            println!("{}", std::fs::read_to_string(&summary)?);
            println!("analysis: {}", summary.display());
        }
        Command::Bench {
            which: BenchCommand::Entanglement { staples, seed },
        } => {
            let world = bench_world(BenchScene::Pluviation, staples, seed)?;
            let t = Instant::now();
            let mean = tangle::analysis::entanglement::mean_entanglement(&world, true);
            println!(
                "{staples} staples: <T> = {mean:.3} (reciprocal), counted in {:.3} s",
                t.elapsed().as_secs_f64()
            );
        }
        Command::Bench {
            which:
                BenchCommand::Speed {
                    scene,
                    staples,
                    steps,
                    warmup,
                    seed,
                    threads,
                },
        } => {
            if let Some(t) = threads {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build_global()?;
            }
            let mut world = bench_world(scene, staples, seed)?;
            println!(
                "scene {scene:?}: {staples} staples, {} spheres, {} bonds, dt {:.4e} s, {} threads",
                world.particles.len(),
                world.bonds.len(),
                world.dt,
                rayon::current_num_threads()
            );
            let r = time_steps(&mut world, warmup, steps);
            println!(
                "{} steps in {:.3} s ({:.1} steps/s, {} neighbour rebuilds)",
                r.steps,
                r.seconds,
                r.steps as f64 / r.seconds,
                r.rebuilds
            );
            println!("sphere-steps/s: {:.4e}", r.sphere_steps_per_second());
        }
    }
    Ok(())
}
