//! Jobs: one chain per grid point (θ, seed and any further axes) — pluviation, one vibration run
//! to the largest N, one pull per N — with the file names and configuration hashes that identify
//! each stage's output, and the typed job graph that the runner, SLURM and status share.

use super::spec::{GridPoint, PipelineSpec, value_label};
use crate::ModelParams;
use crate::stage::{Pluviation, Pull, Vibration};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Version of what a pull records, part of its hash: 2 made `force` the interval mean (it was
/// the force of an instant) and added the entanglement record and the tension at the maximum,
/// so pulls stored before are rerun rather than mixed with new ones. Vibration states only
/// gained columns (their record starts where a resumed run begins), so their hash stays.
pub const PULL_RECORD_VERSION: u32 = 2;

/// The resolved configuration of one (θ, seed) chain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Chain {
    /// Crown–leg angle, degrees.
    pub theta_deg: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Physical parameters.
    pub model: ModelParams,
    /// Pluviation with θ and seed applied.
    pub pluviation: Pluviation,
    /// Vibration to the largest N.
    pub vibration: Vibration,
    /// Pull parameters.
    pub pull: Pull,
    /// The N values to keep and pull.
    pub cycles: Vec<u64>,
    /// The unconfined vibration of this chain, if the pipeline has one for its θ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unconfined: Option<super::unconfined_spec::UnconfinedSpec>,
    /// Values of the grid's further axes (dotted key, value); empty without such axes.
    #[serde(
        skip_serializing_if = "Vec::is_empty",
        serialize_with = "serialize_point"
    )]
    pub point: GridPoint,
    /// Output folder of this chain.
    #[serde(skip)]
    pub dir: PathBuf,
}

/// The pluviation's box recorded in a stored configuration (a state's `config`, as
/// [`Chain::config_json`] writes it), if it has one.
pub fn stored_container(config: &str) -> Option<crate::scene::Container> {
    let v: serde_json::Value = serde_json::from_str(config).ok()?;
    serde_json::from_value(v["pluviation"]["container"].clone()).ok()
}

/// The chain folders (`theta*_seed*`) of a run folder, sorted.
pub fn chain_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("theta"))
        })
        .collect();
    v.sort();
    Ok(v)
}

/// Whether a file name in a chain folder is a final stage state: not a viewer file
/// (`*.view.h5`), a diagnostic (`failure_*`) or a transient checkpoint (`*checkpoint.h5`).
pub fn is_state_file(name: &str) -> bool {
    name.ends_with(".h5")
        && !name.ends_with(".view.h5")
        && !name.starts_with("failure_")
        && !name.ends_with("checkpoint.h5")
}

/// FNV-1a 64-bit hash as 16 hex digits (stable across platforms and versions).
pub fn fnv_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.as_bytes() {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn serialize_point<S: serde::Serializer>(point: &GridPoint, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(point.len()))?;
    for (k, v) in point {
        m.serialize_entry(k, v)?;
    }
    m.end()
}

fn json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("configuration serialises")
}

impl Chain {
    /// Expands a spec into its chains under `out`: further axes slowest (by key), then θ, then seed.
    /// The spec must have passed [`PipelineSpec::normalise`] (which checks every grid point).
    pub fn expand(spec: &PipelineSpec, out: &Path) -> Vec<Chain> {
        let mut chains = Vec::new();
        for point in spec.grid_points() {
            let scene = spec
                .scene_at(&point)
                .expect("grid points were checked when the spec was loaded");
            for &theta in &spec.grid.theta_deg {
                for &seed in &spec.grid.seeds {
                    let mut pluviation = scene.pluviation.clone();
                    pluviation.staple.theta_deg = theta;
                    pluviation.seed = seed;
                    let mut chain = Chain {
                        theta_deg: theta,
                        seed,
                        model: scene.model,
                        pluviation,
                        vibration: scene.vibration,
                        pull: scene.pull.clone(),
                        cycles: spec.grid.cycles.clone(),
                        unconfined: spec.unconfined.clone().filter(|u| u.applies_to(theta)),
                        point: point.clone(),
                        dir: PathBuf::new(),
                    };
                    chain.dir = out.join(chain.name());
                    chains.push(chain);
                }
            }
        }
        chains
    }

    /// The chain's folder name under the run folder: `theta090.0_seed1`, then each further
    /// axis as `_<last key part><value>`, e.g. `theta090.0_seed1_leg_length0.004`.
    pub fn name(&self) -> String {
        let mut name = format!("theta{:05.1}_seed{}", self.theta_deg, self.seed);
        for (key, v) in &self.point {
            let short = key.rsplit('.').next().unwrap_or(key);
            let value: String = value_label(v)
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || ".-+".contains(c) {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            name.push_str(&format!("_{short}{value}"));
        }
        name
    }

    /// Short label for messages.
    pub fn label(&self) -> String {
        let mut l = format!("θ={}° seed={}", self.theta_deg, self.seed);
        if !self.point.is_empty() {
            l.push(' ');
            l.push_str(&super::spec::point_label(&self.point));
        }
        l
    }

    /// The chain's full configuration as JSON (stored in every file).
    pub fn config_json(&self) -> String {
        json(self)
    }

    /// Hash of what determines the pluviation.
    pub fn pluviation_hash(&self) -> String {
        fnv_hex(&json(&(&self.model, &self.pluviation)))
    }

    /// Hash of what determines the vibration states (not the largest N: a longer run passes
    /// through the same states).
    pub fn vibration_hash(&self) -> String {
        let v = Vibration {
            cycles: 0,
            ..self.vibration
        };
        fnv_hex(&json(&(&self.model, &self.pluviation, &v)))
    }

    /// Hash of what determines a pull.
    pub fn pull_hash(&self) -> String {
        let v = Vibration {
            cycles: 0,
            ..self.vibration
        };
        fnv_hex(&json(&(
            &self.model,
            &self.pluviation,
            &v,
            &self.pull,
            PULL_RECORD_VERSION,
        )))
    }

    /// Hash of what determines the unconfined vibration's states (not its largest cycle
    /// count, nor which are kept: a longer run passes through the same states). Empty for a
    /// chain without one.
    pub fn unconfined_hash(&self) -> String {
        let Some(u) = &self.unconfined else {
            return String::new();
        };
        let v = Vibration {
            cycles: 0,
            ..self.vibration
        };
        let stage = crate::stage::Unconfined {
            cycles: 0,
            ..u.stage
        };
        fnv_hex(&json(&(
            &self.model,
            &self.pluviation,
            &v,
            u.from_cycles,
            &stage,
        )))
    }

    /// Unconfined vibration state after k of its cycles.
    pub fn unconfined_file(&self, k: u64) -> PathBuf {
        self.dir.join(format!("unconfined_K{k:06}.h5"))
    }

    /// Intermediate unconfined-vibration checkpoint (latest only).
    pub fn unconfined_checkpoint(&self) -> PathBuf {
        self.dir.join("unconfined_checkpoint.h5")
    }

    /// Pluviation output.
    pub fn pluviation_file(&self) -> PathBuf {
        self.dir.join("pluviation.h5")
    }

    /// Intermediate pluviation checkpoint (latest only).
    pub fn pluviation_checkpoint(&self) -> PathBuf {
        self.dir.join("pluviation_checkpoint.h5")
    }

    /// Vibration state at N cycles.
    pub fn vibration_file(&self, n: u64) -> PathBuf {
        self.dir.join(format!("vibration_N{n:06}.h5"))
    }

    /// Intermediate vibration checkpoint (latest only).
    pub fn vibration_checkpoint(&self) -> PathBuf {
        self.dir.join("vibration_checkpoint.h5")
    }

    /// Pull output for the state at N cycles.
    pub fn pull_file(&self, n: u64) -> PathBuf {
        self.dir.join(format!("pull_N{n:06}.h5"))
    }

    /// Intermediate checkpoint of the pull from N cycles (latest only).
    pub fn pull_checkpoint(&self, n: u64) -> PathBuf {
        self.dir.join(format!("pull_N{n:06}_checkpoint.h5"))
    }

    /// Pull snapshot at u/L.
    pub fn pull_snapshot_file(&self, n: u64, ratio: f64) -> PathBuf {
        self.dir.join(format!("pull_N{n:06}_u{ratio:.3}.h5"))
    }
}

/// One stage of a chain, typed: what a job runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StageKey {
    /// Pluviation from the chain's placement.
    Pluviation,
    /// One vibration run through every kept N.
    Vibration,
    /// The pull from the state after `cycles` vibration cycles.
    Pull {
        /// N, vibration cycles before the pull.
        cycles: u64,
    },
    /// The unconfined vibration from a vibrated state (chains with `[unconfined]` only).
    Unconfined,
}

impl StageKey {
    /// The stage part of a job id and the name of its SLURM array: `pluviation`,
    /// `vibration`, `pull_N2`.
    pub fn name(self) -> String {
        match self {
            StageKey::Pluviation => "pluviation".into(),
            StageKey::Vibration => "vibration".into(),
            StageKey::Pull { cycles } => format!("pull_N{cycles}"),
            StageKey::Unconfined => "unconfined".into(),
        }
    }

    /// The stage this one starts from, if any.
    pub fn input(self) -> Option<StageKey> {
        match self {
            StageKey::Pluviation => None,
            StageKey::Vibration => Some(StageKey::Pluviation),
            StageKey::Pull { .. } | StageKey::Unconfined => Some(StageKey::Vibration),
        }
    }
}

/// One job: a stage of a chain and the jobs it waits for.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Index of its chain in [`JobGraph::chains`].
    pub chain: usize,
    /// Its stage.
    pub stage: StageKey,
    /// Indices (in [`JobGraph::jobs`]) of the jobs whose outputs it starts from.
    pub deps: Vec<usize>,
}

/// Every job of a pipeline with its dependencies, chain by chain in grid order, stages in run
/// order: the one description that the runner, `--only`, SLURM and status read.
#[derive(Debug, Clone)]
pub struct JobGraph {
    /// The chains, in grid order.
    pub chains: Vec<Chain>,
    /// The jobs.
    pub jobs: Vec<Job>,
}

impl JobGraph {
    /// The graph of `spec`'s chains under `out`.
    pub fn new(spec: &PipelineSpec, out: &Path) -> Self {
        let chains = Chain::expand(spec, out);
        let stages = chains
            .iter()
            .map(|c| {
                let mut stages = vec![StageKey::Pluviation, StageKey::Vibration];
                stages.extend(c.cycles.iter().map(|&n| StageKey::Pull { cycles: n }));
                if c.unconfined.is_some() {
                    stages.push(StageKey::Unconfined);
                }
                stages
            })
            .collect();
        Self::from_stages(chains, stages)
    }

    /// The graph of these chains with these stages each (in run order; a stage's input stage,
    /// where it has one, must be among its chain's).
    pub fn from_stages(chains: Vec<Chain>, stages: Vec<Vec<StageKey>>) -> Self {
        let mut jobs: Vec<Job> = Vec::new();
        for (ci, list) in stages.into_iter().enumerate() {
            let first = jobs.len();
            for stage in list {
                let deps = stage
                    .input()
                    .and_then(|d| jobs[first..].iter().position(|j| j.stage == d))
                    .map(|k| vec![first + k])
                    .unwrap_or_default();
                jobs.push(Job {
                    chain: ci,
                    stage,
                    deps,
                });
            }
        }
        JobGraph { chains, jobs }
    }

    /// The id of job `j` for `tangle run --only`: `<chain folder>/<stage>`, e.g.
    /// `theta090.0_seed1/pull_N2`.
    pub fn id(&self, j: usize) -> String {
        let job = &self.jobs[j];
        format!("{}/{}", self.chains[job.chain].name(), job.stage.name())
    }

    /// The job with id `id`, if any.
    pub fn find(&self, id: &str) -> Option<usize> {
        (0..self.jobs.len()).find(|&j| self.id(j) == id)
    }

    /// The distinct stages, in run order.
    pub fn stages(&self) -> Vec<StageKey> {
        let mut v: Vec<StageKey> = Vec::new();
        for j in &self.jobs {
            if !v.contains(&j.stage) {
                v.push(j.stage);
            }
        }
        v
    }

    /// The files job `j` writes, each with the hash it must carry to count as done (the
    /// vibration's: one state per kept N).
    pub fn outputs(&self, j: usize) -> Vec<(PathBuf, String)> {
        let job = &self.jobs[j];
        let c = &self.chains[job.chain];
        match job.stage {
            StageKey::Pluviation => vec![(c.pluviation_file(), c.pluviation_hash())],
            StageKey::Vibration => c
                .cycles
                .iter()
                .map(|&n| (c.vibration_file(n), c.vibration_hash()))
                .collect(),
            StageKey::Pull { cycles } => vec![(c.pull_file(cycles), c.pull_hash())],
            StageKey::Unconfined => c.unconfined.as_ref().map_or(Vec::new(), |u| {
                u.keep
                    .iter()
                    .map(|&k| (c.unconfined_file(k), c.unconfined_hash()))
                    .collect()
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_is_stable() {
        assert_eq!(fnv_hex(""), "cbf29ce484222325");
        assert_eq!(fnv_hex("a"), "af63dc4c8601ec8c");
    }
}
