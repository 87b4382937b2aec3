//! The `tangle` command line.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tangle::analysis::entanglement::NetKind;
use tangle::bench::{BenchScene, bench_world, time_steps};
use tangle::output::{write_series_csv, write_state_csv};
use tangle::rigid::StapleModel;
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
        /// Run only this job (`<chain>/<stage>`, see `tangle jobs`) if its inputs are complete;
        /// what a SLURM task runs. No analysis afterwards.
        #[arg(long, value_name = "JOB")]
        only: Option<String>,
    },
    /// Lists the pipeline's job ids (`<chain>/<stage>`), in run order.
    Jobs {
        /// Pipeline file (TOML).
        pipeline: Option<PathBuf>,
    },
    /// Writes (and with --submit, submits) the pipeline as SLURM job arrays.
    Slurm {
        /// Pipeline file (TOML).
        pipeline: Option<PathBuf>,
        /// Output folder the tasks write to (default: `runs/<pipeline name>/`, made absolute).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder for submit.sh, task.sbatch and the manifests (default: `<out>/slurm`).
        #[arg(long)]
        dir: Option<PathBuf>,
        /// Partition.
        #[arg(long)]
        partition: Option<String>,
        /// Account.
        #[arg(long)]
        account: Option<String>,
        /// Time limits per stage, e.g. `pluviation=1:00:00,vibration=2-00:00:00,pull=4:00:00`
        /// (default: estimated from the scene; vibration requeues itself at its limit).
        #[arg(long, value_name = "STAGE=TIME,...")]
        time_per_stage: Option<String>,
        /// Memory per task, e.g. 2G (default: estimated from the sphere count).
        #[arg(long)]
        mem: Option<String>,
        /// CPUs per task (default 2).
        #[arg(long)]
        cpus_per_task: Option<u32>,
        /// Seconds before the time limit at which SLURM sends SIGTERM (default 300).
        #[arg(long)]
        signal_margin: Option<u32>,
        /// Extra argument for every sbatch call (repeatable), e.g. --sbatch-arg=--qos=long.
        #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
        sbatch_args: Vec<String>,
        /// The cluster's MaxArraySize (arrays hold indices 0..MaxArraySize-1).
        #[arg(long, default_value_t = 1001)]
        max_array_size: usize,
        /// Most tasks of one array running at once (`--array=...%N`).
        #[arg(long)]
        max_running: Option<usize>,
        /// Job name shared by every job of the sweep (default `tangle-<pipeline name>`).
        #[arg(long)]
        name: Option<String>,
        /// Submit now (runs submit.sh) and print the job ids.
        #[arg(long, conflicts_with = "dry_run")]
        submit: bool,
        /// Print submit.sh and write nothing.
        #[arg(long)]
        dry_run: bool,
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
        /// Nets of the `mean_T` column and the figures (both are tabled in summary.md).
        #[arg(long, value_enum, default_value_t = NetKind::HalfU)]
        nets: NetKind,
        /// Absolute floor of a strength value, in staple weights m·g.
        #[arg(long, default_value_t = tangle::analysis::peaks::FLOOR_STAPLE_WEIGHTS)]
        floor_weights: f64,
    },
    /// Force peaks of one curve (CSV with `extension_ratio,force_N`): a line per peak, then
    /// `peaks: K`.
    Peaks {
        /// The curve (e.g. runs/small/pull.csv).
        curve: PathBuf,
        /// Relative drop that confirms a peak, and relative rise that re-arms one.
        #[arg(long, default_value_t = tangle::analysis::peaks::DEFAULT_DROP)]
        drop: f64,
        /// Floor as a fraction of the curve's largest force.
        #[arg(long, default_value_t = tangle::analysis::peaks::DEFAULT_FLOOR_FRACTION)]
        floor_fraction: f64,
        /// Absolute floor, N.
        #[arg(long, default_value_t = 0.0)]
        floor_n: f64,
    },
    /// Mean entanglement ⟨T⟩ of one stored state; prints `mean T: X` last.
    Entangle {
        /// The state (HDF5).
        state: PathBuf,
        /// Which nets count.
        #[arg(long, value_enum, default_value_t = NetKind::HalfU)]
        nets: NetKind,
        /// Count one-way engagement instead of the paper's reciprocal one.
        #[arg(long)]
        one_way: bool,
    },
    /// Writes every state of a run folder as text OVITO reads (LAMMPS dump or extended XYZ).
    Export {
        /// The run folder (e.g. runs/quick).
        dir: PathBuf,
        /// Format.
        #[arg(long, value_enum, default_value_t = tangle::view::export::Format::LammpsDump)]
        format: tangle::view::export::Format,
        /// Output folder (default: `<dir>/export/<format>`).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Writes XDMF sidecars beside every state and renders PNG snapshots (Python with vtk).
    Render {
        /// The run folder (e.g. runs/quick).
        dir: PathBuf,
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
    /// Writes a benchmark scene for LAMMPS (`data.lmp`, `params.json`; run by
    /// reference/lammps/run_bench.sh): the same spheres, bonds, laws and time step.
    LammpsScene {
        /// Scene to write.
        #[arg(long, value_enum, default_value_t = BenchScene::Pluviation)]
        scene: BenchScene,
        /// Number of staples (54 spheres each).
        #[arg(long, default_value_t = 100)]
        staples: usize,
        /// Random seed of the placement.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run time against error for the time-step fraction on the hooked-pair pull-out (a
    /// deterministic observable): writes a table (CSV) and a plot (PNG, SVG).
    Accuracy {
        /// Time-step fractions of the critical step to measure.
        #[arg(long, value_delimiter = ',', default_value = "0.1,0.25,0.5,0.75,0.9")]
        fractions: Vec<f64>,
        /// Fraction of the reference run.
        #[arg(long, default_value_t = 0.025)]
        reference: f64,
        /// Output folder.
        #[arg(long, default_value = "runs/accuracy")]
        out: PathBuf,
        /// Knob to vary: the time step (both staple models), the stiffness scaling E·l²/(m·g),
        /// or the sphere spacing along the wire (flexible staples at 0.25 of critical).
        #[arg(long, value_enum, default_value_t = Knob::TimeStep)]
        knob: Knob,
        /// Knob values for `stiffness` (ratios) or `spacing` (sphere spacings, m).
        #[arg(long, value_delimiter = ',')]
        values: Vec<f64>,
    },
    /// Rigid against flexible staples over seeds: packing fraction, ⟨T⟩ after the vibration,
    /// pull strengths (⟨ln F_s⟩), with 95 % confidence intervals, and each stage's wall time.
    Models {
        #[command(flatten)]
        study: StudyArgs,
    },
    /// One speed knob over seeds: packing fraction, ⟨T⟩ after the vibration and pull strengths
    /// (⟨ln F_s⟩) with 95 % confidence intervals, each value against the first, and each
    /// stage's wall time (the pipeline's own staple models and settings otherwise).
    Seeds {
        /// Knob to vary: the time-step fraction of each stage's critical step, the stiffness
        /// scaling E·l²/(m·g), or the sphere spacing along the wire.
        #[arg(long, value_enum, default_value_t = Knob::TimeStep)]
        knob: Knob,
        /// Knob values, the reference first (default: time step 0.125,0.25,0.5; stiffness
        /// 1e8,3e7,1e7; spacing 0.375e-3,0.45e-3,0.55e-3).
        #[arg(long, value_delimiter = ',')]
        values: Vec<f64>,
        #[command(flatten)]
        study: StudyArgs,
    },
    /// Sweeps the time step over fractions of the critical step on a small bed, each for a long
    /// run with the engine's watch on, and prints where it stays stable and where it fails.
    Stability {
        /// Scene to run.
        #[arg(long, value_enum, default_value_t = BenchScene::Pluviation)]
        scene: BenchScene,
        /// Number of staples.
        #[arg(long, default_value_t = 5)]
        staples: usize,
        /// Steps per fraction.
        #[arg(long, default_value_t = 1_000_000)]
        steps: u64,
        /// Fractions of the critical step.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.1,0.25,0.5,0.75,1.0,1.25,1.5,2.0"
        )]
        fractions: Vec<f64>,
        /// Staple model (rigid: fractions of the contact-only critical step).
        #[arg(long, value_enum, default_value_t = StapleModel::Flexible)]
        model: StapleModel,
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
        /// Staple model to step (rigid: one body per staple, the contact-limited time step).
        #[arg(long, value_enum, default_value_t = StapleModel::Flexible)]
        model: StapleModel,
        /// Start from this stored state (e.g. a settled pluviation.h5) instead of the loose
        /// column; `--staples` and `--seed` are then ignored.
        #[arg(long)]
        state: Option<PathBuf>,
        /// Neighbour-list skin, m (default: the scene's, a quarter sphere diameter).
        #[arg(long)]
        skin: Option<f64>,
    },
}

/// What a study over seeds runs: `bench models` (rigid_vs_flexible.csv, .md) and `bench seeds`
/// (seeds_<knob>.csv, .md, .png, .svg).
#[derive(Debug, clap::Args)]
struct StudyArgs {
    /// Pipeline whose pluviation, vibration and pull settings are used.
    #[arg(long, default_value = "pipelines/quick.toml")]
    pipeline: PathBuf,
    /// Crown–leg angle, degrees.
    #[arg(long, default_value_t = 90.0)]
    theta: f64,
    /// Realisation seeds.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    seeds: Vec<u64>,
    /// Vibration cycles before the pull.
    #[arg(long, default_value_t = 2)]
    cycles: u64,
    /// Output folder.
    #[arg(long, default_value = "runs/accuracy")]
    out: PathBuf,
}

/// A knob of the accuracy study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Knob {
    /// Fraction of the critical time step.
    TimeStep,
    /// Stiffness scaling E·l²/(m·g).
    Stiffness,
    /// Sphere spacing along the wire.
    Spacing,
}

/// An error caused by the user's input (exit code 2) rather than a failure (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct BadInput(String);

/// A run that stopped on request after saving its checkpoints (exit code 3).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Interrupted(String);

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
            } else {
                1
            }
        }
    };
    std::process::exit(code);
}

/// The default pipeline, built into the binary.
const QUICK_PIPELINE: &str = include_str!("../../pipelines/quick.toml");

/// Turns SIGTERM and SIGINT into a stop request; a watcher exits with code 3 as soon as no stage
/// is still saving a checkpoint (stages without one are abandoned: their outputs are atomic).
fn stop_on_signals() -> anyhow::Result<()> {
    tangle::interrupt::install()?;
    std::thread::spawn(|| {
        while !tangle::interrupt::requested() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        eprintln!("tangle: stop requested; saving vibration checkpoints before exiting");
        loop {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if !tangle::interrupt::checkpointing() {
                // Give the runner a moment to report and exit by itself.
                std::thread::sleep(std::time::Duration::from_millis(500));
                eprintln!("tangle: stopped on request; run the same command again to resume");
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

/// Saves the state a numerical failure left (`failure_<stage>.csv`) and returns the error.
fn scene_failure(out: &Path, stage: &str, world: &tangle::World, msg: &str) -> anyhow::Error {
    let path = out.join(format!("failure_{stage}.csv"));
    match write_state_csv(&path, world) {
        Ok(()) => anyhow::anyhow!("{msg}; the failing state is in {}", path.display()),
        Err(e) => anyhow::anyhow!("{msg}; the failing state could not be saved: {e}"),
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
    let pl = match scene.pluviation.settle(&mut world) {
        Ok(pl) => pl,
        Err(e @ tangle::stage::PluviationError::Unstable(_)) => {
            return Err(scene_failure(&out, "pluviation", &world, &e.to_string()));
        }
        Err(e) => return Err(e.into()),
    };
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
        if let Err(f) = vib.run(&mut world, &mut rec, &[], |_, _, _| {}) {
            return Err(scene_failure(&out, "vibration", &world, &f.to_string()));
        }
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
    if let Some(f) = &rec.failure {
        return Err(scene_failure(&out, "pull", &world, &f.to_string()));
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
            ("force_instant_N", &rec.force_instant),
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
            only,
        } => {
            let spec = load_pipeline(&pipeline)?;
            let out = out.unwrap_or_else(|| Path::new("runs").join(&spec.name));
            let jobs = jobs.unwrap_or_else(|| {
                (std::thread::available_parallelism().map_or(1, |n| n.get()) / 2).max(1)
            });
            stop_on_signals()?;
            let t = Instant::now();
            if let Some(id) = only {
                return match tangle::pipeline::run_only(&spec, &out, &id) {
                    Ok(n) => {
                        if n > 0 {
                            println!("done: {id} in {:.1} s", t.elapsed().as_secs_f64());
                        }
                        Ok(())
                    }
                    Err(tangle::pipeline::RunError::BadInput(m)) => Err(BadInput(m).into()),
                    Err(tangle::pipeline::RunError::Interrupted(m)) => Err(Interrupted(m).into()),
                    Err(e) => Err(e.into()),
                };
            }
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
            for id in tangle::pipeline::job_ids(&load_pipeline(&pipeline)?) {
                println!("{id}");
            }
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
            println!("pipeline `{}` in {}", spec.name, out.display());
            for line in tangle::pipeline::status(&spec, &out) {
                println!("  {line}");
            }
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
        Command::Bench {
            which:
                BenchCommand::LammpsScene {
                    scene,
                    staples,
                    seed,
                    out,
                },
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
        Command::Bench {
            which:
                BenchCommand::Stability {
                    scene,
                    staples,
                    steps,
                    fractions,
                    model,
                },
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
        Command::Bench {
            which:
                BenchCommand::Accuracy {
                    reference,
                    out,
                    knob: knob @ (Knob::Stiffness | Knob::Spacing),
                    values,
                    ..
                },
        } => {
            knob_study(knob, &values, reference, &out)?;
        }
        Command::Bench {
            which:
                BenchCommand::Accuracy {
                    fractions,
                    reference,
                    out,
                    ..
                },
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
        Command::Bench {
            which:
                BenchCommand::Models {
                    study:
                        StudyArgs {
                            pipeline,
                            theta,
                            seeds,
                            cycles,
                            out,
                        },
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
                })
                .collect();
            let mut csv = format!("models,{CSV_COLUMNS}");
            let results = run_study(&configs, theta, &seeds, cycles, |c, r| {
                println!("{}", summary_line(&c.label, r));
                csv.push_str(&csv_row(&c.label, r));
            })?;
            std::fs::write(out.join("rigid_vs_flexible.csv"), &csv)?;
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
            std::fs::write(out.join("rigid_vs_flexible.md"), &md)?;
            println!("{md}");
            println!("wrote {}/rigid_vs_flexible.csv and .md", out.display());
        }
        Command::Bench {
            which:
                BenchCommand::Seeds {
                    knob,
                    values,
                    study,
                },
        } => seed_study(knob, &values, &study)?,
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
                    model,
                    state,
                    skin,
                },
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
                "scene {scene:?} ({model:?} staples): {} staples, {} spheres, {} bonds, dt {:.4e} s, skin {:.3e} m, {} threads",
                world.staples.len(),
                world.particles.len(),
                world.bonds.len(),
                world.dt,
                world.skin,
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
            let per_simulated_second = r.seconds / (r.steps as f64 * world.dt);
            println!(
                "wall time per simulated second: {per_simulated_second:.4e} s ({:.4e} s per 20 Hz vibration cycle)",
                per_simulated_second / 20.0
            );
            println!("sphere-steps/s: {:.4e}", r.sphere_steps_per_second());
        }
    }
    Ok(())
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
        Knob::Stiffness => ("stiffness", "stiffness", &[1e8, 3e7, 1e7]),
        Knob::Spacing => ("spacing", "spacing", &[0.375e-3, 0.45e-3, 0.55e-3]),
    };
    let values = if values.is_empty() { defaults } else { values };
    if values.len() < 2 {
        return Err(
            BadInput("--values needs a reference and at least one other value".into()).into(),
        );
    }
    let shown: Vec<String> = values.iter().map(|&v| short_number(v)).collect();
    let configs: Vec<StudyConfig> = values
        .iter()
        .zip(&shown)
        .map(|(&v, shown)| {
            let mut spec = spec.clone();
            match knob {
                Knob::TimeStep => spec.model.time_step_fraction = v,
                Knob::Stiffness => spec.model.stiffness_ratio = v,
                Knob::Spacing => spec.pluviation.staple.spacing = v,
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
        shown.join(","),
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

/// The hooked-pair study of one model knob: each value at 0.25 of its critical step against
/// the paper's model at `reference` × critical, wall time and final-gap error, as CSV and plot.
fn knob_study(knob: Knob, values: &[f64], reference: f64, out: &Path) -> anyhow::Result<()> {
    use tangle::accuracy::{hooked_pull, hooked_pull_with, row};
    use tangle::geometry::StapleGeometry;
    use tangle::{ModelParams, units::PAPER_STIFFNESS_RATIO};
    let (name, values): (&str, Vec<f64>) = match knob {
        Knob::Stiffness => (
            "stiffness",
            if values.is_empty() {
                vec![1e6, 1e7, 3e7, PAPER_STIFFNESS_RATIO]
            } else {
                values.to_vec()
            },
        ),
        _ => (
            "spacing",
            if values.is_empty() {
                vec![0.3e-3, 0.375e-3, 0.45e-3]
            } else {
                values.to_vec()
            },
        ),
    };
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
            _ => geometry.spacing = v,
        }
        let (fields, point, text) = row(
            &hooked_pull_with(StapleModel::Flexible, params, geometry),
            &r,
        );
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
