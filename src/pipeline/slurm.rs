//! SLURM export: the pipeline's DAG as job arrays chained by SLURM's own dependencies.
//!
//! One array per stage over the (θ, seed) chains — pluviation, vibration, one per pull N — in
//! the same chain order, so array index i is chain i everywhere and `aftercorr` makes task i wait
//! only for its own predecessor. Arrays longer than the cluster's `MaxArraySize` are split into the
//! same chunks for every stage, so chunks pair up. Every dependent job carries
//! `--kill-on-invalid-dep=yes`: a failed task cancels its own descendants and nothing else. All
//! jobs of a sweep share one job name, so `scancel -n NAME` stops the sweep.
//!
//! Each task runs `tangle run PIPELINE --out OUT --only JOB`: the same stage code, files and
//! validity checks as a local run. Tasks ask for `--signal=B:TERM@margin` and `--requeue`; on
//! SIGTERM the batch script forwards the signal, tangle saves a checkpoint and exits with
//! [`crate::interrupt::EXIT_INTERRUPTED`], and the script requeues the task, which resumes.

use super::job::{JobGraph, StageKey};
use super::spec::PipelineSpec;
use crate::Model;
use crate::scene::file::SceneFile;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Sphere-steps per second assumed for one task of flexible staples when estimating time
/// limits: about half of what `make bench` measures on two cores, for slower or shared nodes.
pub const ASSUMED_SPHERE_STEPS_PER_SECOND: f64 = 5e6;

/// The same for rigid staples, which skip the bonds: on the vibrating 1,000-staple bed a rigid
/// sphere-step costs 1/2.9 of a flexible one (`tangle bench speed --state … --model rigid` and
/// `--model flexible`, `docs/accuracy/rigid_speed_1000.txt`), so 2.9 × the flexible assumption.
pub const ASSUMED_RIGID_SPHERE_STEPS_PER_SECOND: f64 = 2.9 * ASSUMED_SPHERE_STEPS_PER_SECOND;

/// Estimated time limits are this many times the assumed run time, plus [`TIME_FLOOR_S`].
pub const TIME_SAFETY: f64 = 2.0;

/// Added to every estimated time limit (start-up, file writes, analysis), s.
pub const TIME_FLOOR_S: f64 = 600.0;

/// Longest time limit asked for by default (a common partition maximum); longer stages rely on
/// the checkpoint and requeue at each limit, s.
pub const TIME_CAP_S: f64 = 2.0 * 86400.0;

pub use super::spec::SlurmResources;

/// What `tangle slurm` was asked for on its command line (each overrides the pipeline file).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    /// Where the scripts go (default `<out>/slurm`).
    pub dir: Option<PathBuf>,
    /// Overrides of the pipeline file's `[slurm]` table.
    pub resources: SlurmResources,
    /// Extra `sbatch` arguments passed to every job.
    pub sbatch_args: Vec<String>,
    /// The cluster's `MaxArraySize` (arrays hold indices 0..MaxArraySize−1).
    pub max_array_size: usize,
    /// Most tasks of one array running at once (`%N`), if set.
    pub max_running: Option<usize>,
    /// Job name shared by every job of the sweep (default `tangle-<pipeline name>`).
    pub name: Option<String>,
    /// The `tangle` binary the tasks run (default: this one).
    pub tangle: PathBuf,
}

/// One stage's array: its manifest of job ids (line i = array index i) and its resources.
#[derive(Debug, Clone, PartialEq)]
pub struct StageArray {
    /// Stage name: `pluviation`, `vibration` or `pull_N<n>`.
    pub stage: String,
    /// Stage it waits for, index by index.
    pub after: Option<String>,
    /// The job ids, chain order.
    pub jobs: Vec<String>,
    /// Time limit, SLURM syntax.
    pub time: String,
}

/// The generated files, in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmExport {
    /// Folder they belong in.
    pub dir: PathBuf,
    /// `submit.sh`.
    pub submit: String,
    /// `task.sbatch`, the one template every array task runs.
    pub template: String,
    /// `manifests/<stage>.txt`.
    pub manifests: Vec<(String, String)>,
    /// The stages in submission order.
    pub arrays: Vec<StageArray>,
}

/// A SLURM time limit from seconds, rounded up to whole minutes: `D-HH:MM:00`.
pub fn slurm_time(seconds: f64) -> String {
    let minutes = (seconds / 60.0).ceil().max(1.0) as u64;
    format!(
        "{}-{:02}:{:02}:00",
        minutes / 1440,
        (minutes / 60) % 24,
        minutes % 60
    )
}

/// Seconds of `sphere_steps` at the assumed rate of `model`, with the safety factor and floor.
fn seconds(sphere_steps: f64, model: crate::rigid::StapleModel) -> f64 {
    let rate = match model {
        crate::rigid::StapleModel::Rigid => ASSUMED_RIGID_SPHERE_STEPS_PER_SECOND,
        crate::rigid::StapleModel::Flexible => ASSUMED_SPHERE_STEPS_PER_SECOND,
    };
    TIME_SAFETY * sphere_steps / rate + TIME_FLOOR_S
}

/// Estimated seconds of (pluviation, vibration, pull) for one chain of `scene`, and its spheres.
fn chain_seconds(scene: &SceneFile, cycles: u64) -> Result<([f64; 3], f64), String> {
    let staple = scene.pluviation.staple;
    let model = Model::new(scene.model, staple).map_err(|e| e.to_string())?;
    let shape = staple.build().map_err(|e| e.to_string())?;
    // Each stage at its staple model's step (rigid staples: the contact limit alone) and its
    // model's rate per sphere-step.
    let dt_for = |m: crate::rigid::StapleModel| {
        crate::timestep::dt_for(&model, std::slice::from_ref(&shape), m)
    };
    let staples = scene.pluviation.staples.max(scene.pluviation.initial.len());
    let spheres = (staples * shape.sphere_count()) as f64;
    let pluviation = scene.pluviation.settling.max_time / dt_for(scene.pluviation.staple_model);
    let vibration =
        (cycles as f64 + 1.0) / (scene.vibration.frequency * dt_for(scene.vibration.staple_model));
    let p = &scene.pull;
    let separation = scene.pluviation.container.length - 2.0 * p.inset;
    let speed = p.speed_for(scene.model.gravity, staple.crown_length);
    let pull = (2.0 * p.relax.max_time
        + p.insert_time
        + p.max_extension_ratio * separation / (2.0 * speed))
        / dt_for(p.staple_model);
    Ok((
        [
            seconds(spheres * pluviation, scene.pluviation.staple_model),
            seconds(spheres * vibration, scene.vibration.staple_model),
            seconds(spheres * pull, p.staple_model),
        ],
        spheres,
    ))
}

/// Estimated (pluviation, vibration, pull) time limits and memory for `spec`'s chains: the
/// largest over its grid points (an axis may change the staple count, a stage's model or the
/// pull's length), capped.
pub fn estimate(spec: &PipelineSpec) -> Result<(String, String, String, String), String> {
    let mut worst = ([0.0f64; 3], 0.0f64);
    for point in spec.grid_points() {
        let (t, spheres) = chain_seconds(&spec.scene_at(&point)?, spec.vibration.cycles)?;
        for (w, t) in worst.0.iter_mut().zip(t) {
            *w = w.max(t);
        }
        worst.1 = worst.1.max(spheres);
    }
    let limit = |s: f64| slurm_time(s.min(TIME_CAP_S));
    let mem_mb = 512.0 + 8.0 * worst.1 / 1024.0;
    Ok((
        limit(worst.0[0]),
        limit(worst.0[1]),
        limit(worst.0[2]),
        format!("{}M", mem_mb.ceil() as u64),
    ))
}

/// Quotes a word for bash.
fn sh(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,@%+".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// Builds the export of `spec` running into `out`.
pub fn export(spec: &PipelineSpec, out: &Path, opts: &SlurmOptions) -> Result<SlurmExport, String> {
    let file = spec.slurm.clone().unwrap_or_default();
    let cli = &opts.resources;
    let pick = |a: &Option<String>, b: &Option<String>| a.clone().or_else(|| b.clone());
    let (t_pluv, t_vib, t_pull, mem) = estimate(spec)?;
    let t_pluv = pick(&cli.time_pluviation, &file.time_pluviation).unwrap_or(t_pluv);
    let t_vib = pick(&cli.time_vibration, &file.time_vibration).unwrap_or(t_vib);
    let t_pull = pick(&cli.time_pull, &file.time_pull).unwrap_or(t_pull);
    let mem = pick(&cli.mem, &file.mem).unwrap_or(mem);
    let cpus = cli.cpus_per_task.or(file.cpus_per_task).unwrap_or(2).max(1);
    let margin = cli.signal_margin_s.or(file.signal_margin_s).unwrap_or(300);
    let partition = pick(&cli.partition, &file.partition);
    let account = pick(&cli.account, &file.account);
    let name = opts
        .name
        .clone()
        .unwrap_or_else(|| format!("tangle-{}", spec.name));
    let max_array = opts.max_array_size.max(1);
    let dir = opts.dir.clone().unwrap_or_else(|| out.join("slurm"));

    let graph = JobGraph::new(spec, out);
    let chains = &graph.chains;
    let mut arrays: Vec<StageArray> = Vec::new();
    for stage in graph.stages() {
        let jobs: Vec<usize> = (0..graph.jobs.len())
            .filter(|&j| graph.jobs[j].stage == stage)
            .collect();
        // Every chain has each stage, but the unconfined vibration only where its θ is named.
        debug_assert!(jobs.len() <= chains.len());
        let time = match stage {
            StageKey::Pluviation => t_pluv.clone(),
            StageKey::Vibration | StageKey::Unconfined => t_vib.clone(),
            StageKey::Pull { .. } => t_pull.clone(),
        };
        arrays.push(StageArray {
            stage: stage.name(),
            after: stage.input().map(StageKey::name),
            jobs: jobs.iter().map(|&j| graph.id(j)).collect(),
            time,
        });
    }

    let mut common = vec![
        format!("--job-name={name}"),
        format!("--cpus-per-task={cpus}"),
        format!("--mem={mem}"),
        format!("--signal=B:TERM@{margin}"),
        "--requeue".to_string(),
        // A requeued task appends to its log: the stop and the resume both stay readable.
        "--open-mode=append".to_string(),
        "--parsable".to_string(),
    ];
    if let Some(p) = &partition {
        common.push(format!("--partition={p}"));
    }
    if let Some(a) = &account {
        common.push(format!("--account={a}"));
    }
    common.extend(opts.sbatch_args.iter().cloned());
    let common = common.iter().map(|a| sh(a)).collect::<Vec<_>>().join(" ");
    let throttle = opts.max_running.map_or(String::new(), |m| format!("%{m}"));
    let chunks: Vec<(usize, usize)> = (0..chains.len())
        .step_by(max_array)
        .map(|s| (s, (s + max_array).min(chains.len())))
        .collect();

    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "#!/bin/bash");
    let _ = writeln!(
        w,
        "# Submits pipeline `{}` to SLURM: {} chains x {} stages as job arrays ({} per stage).",
        spec.name,
        chains.len(),
        arrays.len(),
        chunks.len()
    );
    let _ = writeln!(
        w,
        "# Written by `tangle slurm`; rerunning it after a partial run only redoes missing stages"
    );
    let _ = writeln!(
        w,
        "# (completed tasks find their outputs valid and exit at once). Stop the whole sweep with"
    );
    let _ = writeln!(w, "#   scancel -n {name}");
    let _ = writeln!(w, "set -euo pipefail");
    let _ = writeln!(w, "shopt -s inherit_errexit");
    let _ = writeln!(
        w,
        "HERE=\"$(cd \"$(dirname \"${{BASH_SOURCE[0]}}\")\" && pwd)\""
    );
    let _ = writeln!(
        w,
        "export TANGLE=\"${{TANGLE:-{}}}\"",
        sh(&abs(&opts.tangle).display().to_string())
    );
    let _ = writeln!(w, "export TANGLE_PIPELINE=\"$HERE/pipeline.toml\"");
    let _ = writeln!(
        w,
        "export TANGLE_OUT={}",
        sh(&abs(out).display().to_string())
    );
    let _ = writeln!(w, "mkdir -p \"$HERE/logs\"");
    let _ = writeln!(w, ": > \"$HERE/jobids.txt\"");
    let _ = writeln!(w, "submit() {{ # stage time chunk first count dependency");
    let _ = writeln!(
        w,
        "  local id; id=$(sbatch {common} --time=\"$2\" --array=0-$(($5 - 1)){throttle} \\"
    );
    let _ = writeln!(
        w,
        "    --output=\"$HERE/logs/$1-%A_%a.out\" --export=ALL,TANGLE_MANIFEST=\"$HERE/manifests/$1.txt\",TANGLE_OFFSET=$4 \\"
    );
    let _ = writeln!(
        w,
        "    ${{6:+--dependency=$6 --kill-on-invalid-dep=yes}} \\"
    );
    let _ = writeln!(
        w,
        "    \"$HERE/task.sbatch\") || {{ echo \"submit.sh: sbatch failed for $1 chunk $3\" >&2; exit 1; }}"
    );
    let _ = writeln!(w, "  id=${{id%%;*}}");
    let _ = writeln!(w, "  echo \"$1 $3 $id\" >> \"$HERE/jobids.txt\"");
    let _ = writeln!(w, "  echo \"$1 chunk $3: job array $id\" >&2");
    let _ = writeln!(w, "  echo \"$id\"");
    let _ = writeln!(w, "}}");
    for (c, (lo, hi)) in chunks.iter().enumerate() {
        let _ = writeln!(w, "# chains {lo}..{}", hi - 1);
        for a in &arrays {
            let var = format!("{}_{c}", a.stage.to_uppercase());
            let dep = a.after.as_ref().map_or(String::new(), |p| {
                format!("aftercorr:${}_{c}", p.to_uppercase())
            });
            let _ = writeln!(
                w,
                "{var}=$(submit {} {} {c} {lo} {} \"{dep}\")",
                a.stage,
                sh(&a.time),
                hi - lo,
            );
        }
    }
    let pulls: Vec<String> = chunks
        .iter()
        .enumerate()
        .flat_map(|(c, _)| {
            arrays
                .iter()
                .skip(1)
                .map(move |a| format!("${}_{c}", a.stage.to_uppercase()))
        })
        .collect();
    let _ = writeln!(
        w,
        "# Analysis of whatever completed, once every task has ended (afterany)."
    );
    let _ = writeln!(
        w,
        "ANALYSIS=$(sbatch {common} --time=1:00:00 --output=\"$HERE/logs/analysis-%j.out\" \\"
    );
    let _ = writeln!(
        w,
        "  --dependency=afterany:{} --wrap=\"\\\"$TANGLE\\\" analyze \\\"$TANGLE_OUT\\\"\")",
        pulls.join(":")
    );
    let _ = writeln!(w, "ANALYSIS=${{ANALYSIS%%;*}}");
    let _ = writeln!(w, "echo \"analysis 0 $ANALYSIS\" >> \"$HERE/jobids.txt\"");
    let _ = writeln!(
        w,
        "echo \"submitted {} stage arrays and the analysis ($ANALYSIS) as job name {name}; ids in $HERE/jobids.txt\" >&2",
        arrays.len() * chunks.len()
    );

    let template = template();
    let manifests = arrays
        .iter()
        .map(|a| (a.stage.clone(), a.jobs.join("\n") + "\n"))
        .collect();
    Ok(SlurmExport {
        dir,
        submit: s,
        template,
        manifests,
        arrays,
    })
}

/// The batch script every array task runs.
fn template() -> String {
    r#"#!/bin/bash
# One array task of a tangle sweep: runs the manifest's line OFFSET + SLURM_ARRAY_TASK_ID.
# On SIGTERM (the time-limit warning asked for with --signal=B:TERM@margin, preemption, or
# `scancel -s TERM -b`) the signal goes to tangle, which saves a checkpoint and exits with 3;
# the task then requeues itself and resumes from that checkpoint. A cancelled job is not
# requeued. Exit codes: 0 done, 1 failed, 2 bad input.
set -uo pipefail
line=$((TANGLE_OFFSET + SLURM_ARRAY_TASK_ID + 1))
job=$(sed -n "${line}p" "$TANGLE_MANIFEST")
if [ -z "$job" ]; then
  echo "task.sbatch: no line $line in $TANGLE_MANIFEST" >&2
  exit 2
fi
echo "tangle task $job (SLURM job ${SLURM_JOB_ID}, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname)"
# The step loop uses as many threads as it is given CPUs (results do not depend on the count).
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
"$TANGLE" run "$TANGLE_PIPELINE" --out "$TANGLE_OUT" --only "$job" --jobs 1 &
child=$!
trap 'kill -TERM "$child" 2>/dev/null' TERM INT
wait "$child"
rc=$?
# A trapped signal ends `wait` early: wait again for tangle's own exit code.
while kill -0 "$child" 2>/dev/null; do
  wait "$child"
  rc=$?
done
if [ "$rc" -eq 3 ]; then
  state=$(squeue -h -j "$SLURM_JOB_ID" -o %T 2>/dev/null || true)
  if [ "$state" = RUNNING ]; then
    echo "tangle task $job: checkpoint saved; requeueing"
    scontrol requeue "$SLURM_JOB_ID"
    exit 0
  fi
  echo "tangle task $job: stopped ($state); not requeued"
fi
exit "$rc"
"#
    .to_string()
}

/// The pipeline file's text as copied beside the scripts: verbatim, with its name written in
/// when it came from the file stem (the copy is called pipeline.toml).
pub fn pipeline_copy(spec: &PipelineSpec, text: &str) -> String {
    let named = text
        .parse::<toml::Table>()
        .is_ok_and(|t| t.contains_key("name"));
    if named {
        text.to_string()
    } else {
        format!("name = {:?}\n{text}", spec.name)
    }
}

/// Writes the export under its folder: submit.sh, task.sbatch, pipeline.toml (a copy of the
/// pipeline file, so later edits do not change a submitted sweep) and the manifests.
pub fn write(export: &SlurmExport, pipeline_copy: &str) -> std::io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let d = &export.dir;
    std::fs::create_dir_all(d.join("manifests"))?;
    std::fs::write(d.join("pipeline.toml"), pipeline_copy)?;
    for (name, text, exec) in [
        ("submit.sh", &export.submit, true),
        ("task.sbatch", &export.template, true),
    ] {
        let p = d.join(name);
        std::fs::write(&p, text)?;
        if exec {
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    for (stage, text) in &export.manifests {
        std::fs::write(d.join("manifests").join(format!("{stage}.txt")), text)?;
    }
    Ok(())
}
