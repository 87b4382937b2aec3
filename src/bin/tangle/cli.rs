//! The command line's words: commands, their arguments and their help.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use tangle::analysis::entanglement::NetKind;
use tangle::bench::BenchScene;
use tangle::rigid::StapleModel;

#[derive(Parser)]
#[command(name = "tangle", version, about = "DEM engine for entangled staples")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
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
        /// Leave out the jobs that the reproduction digests under DIR (e.g.
        /// docs/reproduction/digests, written by `tangle reproduce`) have measured, unless a job
        /// that runs needs their states: a grid of days goes on from another machine. With
        /// `--only`, the same: a job the digests hold runs only if a job still to run needs its
        /// states, and a vibration only as far as the largest N still needed.
        #[arg(long, value_name = "DIR")]
        digests: Option<PathBuf>,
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
    /// Compares two run folders of one grid state by state, paired by (θ, seed, N): bed
    /// height, packing, contacts, ⟨T⟩ (both nets) and the pulls' strengths, with 95 % intervals
    /// of the per-seed differences; writes compare.csv and compare.md.
    Compare {
        /// The reference run folder (e.g. ../runs/paired100_flexible).
        reference: PathBuf,
        /// The run folder compared with it (e.g. ../runs/paired100_rigid).
        other: PathBuf,
        /// Name of the reference in the tables.
        #[arg(long, default_value = "reference")]
        reference_label: String,
        /// Name of the other run in the tables.
        #[arg(long, default_value = "other")]
        other_label: String,
        /// Output folder (default: `<other>/compare`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Count one-way engagement instead of the paper's reciprocal one.
        #[arg(long)]
        one_way: bool,
    },
    /// The reproduction report: the paper's nine claims judged on a run of
    /// `pipelines/reproduce.toml`, with the checks of the pull and the finite-size check; writes
    /// the Markdown report and, in the folder of its stem, its figures, CSV tables and the digests
    /// that keep each job's measurement once its states are gone.
    Reproduce {
        /// The reproduction grid: `PIPELINE[=RUN_FOLDER]` (the run folder defaults to
        /// `<runs>/<pipeline name>`), e.g. pipelines/reproduce.toml.
        main: String,
        /// The same beds pulled another way, `PIPELINE[=RUN_FOLDER]`: at other speeds (the
        /// quasi-static check) or with adaptive staples.
        #[arg(long = "check", visible_alias = "speed", value_name = "PIPELINE")]
        checks: Vec<String>,
        /// Other bundle sizes (the finite-size check), `PIPELINE[=RUN_FOLDER]`.
        #[arg(long = "size", value_name = "PIPELINE")]
        sizes: Vec<String>,
        /// Folder of the run folders.
        #[arg(long, default_value = "../runs")]
        runs: PathBuf,
        /// The report (its figures, tables and digests go to the folder of the same stem).
        #[arg(long, default_value = "docs/reproduction.md")]
        out: PathBuf,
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
pub enum BenchCommand {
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
    /// Times a short stretch of a pull on a settled bundle; the last lines are `wall s per
    /// unit u/L: X` and `steps per unit u/L: Y`.
    Pull(PullArgs),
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
        /// Also print the wall time of each phase of the step (motion, neighbours, bonds,
        /// pairs, gather, reactions, body loads, watch); the clock itself costs a little.
        #[arg(long)]
        phases: bool,
        /// How rigid staples' forces are evaluated: `segments` (the default: a segment broad
        /// phase, loads summed from the contacts) or `spheres` (every sphere placed and
        /// gathered each step, the reference it is timed against).
        #[arg(long, value_enum, default_value_t = tangle::step::RigidPath::Segments)]
        rigid_path: tangle::step::RigidPath,
        /// Flexible staples: also print the bytes and flops per sphere-step of each pass, this
        /// machine's memory bandwidth (a STREAM triad, out of cache and in cache) and how far
        /// the measured step is from the time those bytes take at that bandwidth.
        #[arg(long)]
        roofline: bool,
    },
}

/// What `tangle bench pull` pulls and how.
#[derive(Debug, clap::Args)]
pub struct PullArgs {
    /// Staples of the bundle (a rigid pluviation in the paper's box, settled first).
    #[arg(long, default_value_t = 100)]
    pub staples: usize,
    /// Crown–leg angle of the pluviated bundle, degrees.
    #[arg(long, default_value_t = 90.0)]
    pub theta: f64,
    /// Random seed of the placement.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Pull this stored bed instead (e.g. a pipeline's pluviation.h5 or vibration_N*.h5, whose
    /// box it takes); `--staples`, `--theta` and `--seed` are then ignored.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// Staple model of the pull (adaptive: rigid bodies that turn flexible under load,
    /// `src/adaptive/`, an experiment).
    #[arg(long, value_enum, default_value_t = PullModel::Flexible)]
    pub model: PullModel,
    /// Adaptive pulls: a rigid staple turns flexible above this deflection under its loads,
    /// wire diameters.
    #[arg(long, default_value_t = tangle::adaptive::AdaptiveParams::default().flexible_above)]
    pub flexible_above: f64,
    /// Adaptive pulls: a flexible staple is quiet below this deflection, wire diameters.
    #[arg(long, default_value_t = tangle::adaptive::AdaptiveParams::default().rigid_below)]
    pub rigid_below: f64,
    /// Adaptive pulls: checks in a row a staple must stay quiet before it turns rigid.
    #[arg(long, default_value_t = tangle::adaptive::AdaptiveParams::default().quiet_checks)]
    pub quiet_checks: u32,
    /// Adaptive pulls: the thresholds measure the change of a staple's loads since it was
    /// frozen (the `load_change` criterion), not the loads themselves.
    #[arg(long)]
    pub load_change: bool,
    /// Timed stretch of the pull proper, u/L.
    #[arg(long, default_value_t = 0.002)]
    pub until: f64,
    /// Stiff modes of the pull, s: bonds' axial and shear springs × s, rotational inertia × 1/s
    /// (1: the paper's).
    #[arg(long, default_value_t = 1.0)]
    pub stiff_modes: f64,
    /// Bond sub-steps per contact step of the pull (1: single-rate; flexible pulls only;
    /// default 1, and 5 for adaptive pulls, whose contact step is the rigid staples').
    #[arg(long)]
    pub bond_substeps: Option<u32>,
    /// With --bond-substeps above 1: contacts see each sphere's mean motion over the step
    /// (an experiment on the multi-rate step's bias).
    #[arg(long)]
    pub mean_contacts: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// The staple model of `tangle bench pull`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PullModel {
    /// Spheres joined by elastic bonds (the paper's model).
    Flexible,
    /// One rigid body per staple.
    Rigid,
    /// Rigid bodies that turn flexible while their loads would bend them.
    Adaptive,
}

/// What a study over seeds runs: `bench models` (models.csv, .md) and `bench seeds`
/// (seeds_<knob>.csv, .md, .png, .svg).
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// Pipeline whose pluviation, vibration and pull settings are used.
    #[arg(long, default_value = "pipelines/quick.toml")]
    pub pipeline: PathBuf,
    /// Crown–leg angle, degrees.
    #[arg(long, default_value_t = 90.0)]
    pub theta: f64,
    /// Realisation seeds.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    pub seeds: Vec<u64>,
    /// Vibration cycles before the pull.
    #[arg(long, default_value_t = 2)]
    pub cycles: u64,
    /// Output folder.
    #[arg(long, default_value = "runs/accuracy")]
    pub out: PathBuf,
}

/// A knob of the accuracy study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Knob {
    /// Fraction of the critical time step.
    TimeStep,
    /// Fraction of the rigid staples' (contact-only) critical time step alone.
    RigidTimeStep,
    /// How rigid stages evaluate forces: 0 the sphere path (the reference), 1 the segment path.
    RigidPath,
    /// Stiffness scaling E·l²/(m·g).
    Stiffness,
    /// Sphere spacing along the wire.
    Spacing,
    /// Stiff modes of the pull, s: bonds' axial and shear springs × s, spheres' rotational
    /// inertia × 1/s (`src/stiff_modes.rs`; the hooked pair takes them for its whole run).
    StiffModes,
    /// Bond sub-steps per contact step of flexible staples (`src/multi_rate.rs`; the seed
    /// study's pull, the hooked pair's whole run).
    BondSubsteps,
    /// Adaptive staples (`src/adaptive/`; the seed study's pull, the hooked pair's whole
    /// run): 0 flexible staples as before, v > 0 adaptive with `flexible_above` = v and
    /// `rigid_below` = v/2 wire diameters, five bond sub-steps and contacts on the mean motion.
    Adaptive,
}

impl Knob {
    /// Refuses values the knob cannot take (sub-step counts are whole numbers from 1).
    pub fn check_values(self, values: &[f64]) -> Result<(), crate::BadInput> {
        match values.iter().find(|v| v.fract() != 0.0 || **v < 1.0) {
            Some(v) if self == Knob::BondSubsteps => Err(crate::BadInput(format!(
                "--knob bond-substeps takes whole numbers from 1 (--values), not {v}"
            ))),
            _ => match values.iter().find(|v| !(**v >= 0.0 && v.is_finite())) {
                Some(v) if self == Knob::Adaptive => Err(crate::BadInput(format!(
                    "--knob adaptive takes 0 (no adaptive staples) or a positive deflection in wire diameters (--values), not {v}"
                ))),
                _ => Ok(()),
            },
        }
    }
}
