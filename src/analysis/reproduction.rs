//! What the reproduction report (`tangle reproduce`, `docs/reproduction.md`) reads from the run
//! folders: per pull, per vibration history and per unconfined vibration, the seed-level values
//! the claims of [`super::claims`] are judged on. Everything is measured on the stored states;
//! nothing is taken from an earlier analysis.

use super::entanglement::NetKind;
use super::force_chains::chain_members;
use super::neck::neck_of_world;
use super::options::AnalysisOptions;
use super::report::{CHAIN_FRACTION, log_moments, mean_t_both, peak_rule, series};
use super::tables::files;
use super::tracking::EntanglementTrack;
use crate::checkpoint::{StateFile, read_state};
use crate::stage::unconfined::{footprint_area, spread_radius};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One finished pull and the snapshots of its run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PullData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Vibration cycles N before the pull.
    pub cycles: u64,
    /// Strength values F_s (peaks of the paper's rule), N.
    #[serde(with = "super::json_float")]
    pub strengths: Vec<f64>,
    /// u/L of each strength value.
    #[serde(with = "super::json_float")]
    pub strength_at: Vec<f64>,
    /// E·l², N (the paper's force scale).
    #[serde(with = "super::json_float")]
    pub el2: f64,
    /// u/L of each force sample.
    #[serde(with = "super::json_float")]
    pub ratio: Vec<f64>,
    /// Bundle force at each sample, N.
    #[serde(with = "super::json_float")]
    pub force: Vec<f64>,
    /// The pull's entanglement record (half-U nets, every 0.05 u/L).
    pub track: EntanglementTrack,
    /// ⟨T⟩ [half-U, per-leg] at each snapshot, by u/L (u/L = 0: the bed at rest before the pull).
    #[serde(with = "super::json_float")]
    pub snapshots: Vec<(f64, [f64; 2])>,
    /// The neck at each snapshot after the rods moved, by u/L: [load ratio, depth] of
    /// [`super::neck::Neck`] (NaN where a snapshot has none; empty in digests before it).
    #[serde(default, with = "super::json_float")]
    pub neck: Vec<(f64, [f64; 2])>,
    /// Fraction of the staples in the force chain carrying 75 % of the tension at the largest
    /// force (NaN without that record).
    #[serde(with = "super::json_float")]
    pub chain_fraction: f64,
    /// The largest force of the pull, N.
    #[serde(with = "super::json_float")]
    pub max_force: f64,
    /// Speed of each rod set, m/s.
    #[serde(with = "super::json_float")]
    pub speed: f64,
}

impl PullData {
    /// ⟨ln F_s⟩ over this pull's strength values, F in N (NaN without any).
    pub fn mean_ln(&self) -> f64 {
        if self.strengths.is_empty() {
            f64::NAN
        } else {
            log_moments(&self.strengths).0
        }
    }

    /// ⟨ln F_s⟩ over the strength values found up to u/L `until` (NaN without any): pulls of
    /// different lengths compared over their common part.
    pub fn mean_ln_until(&self, until: f64) -> f64 {
        let v: Vec<f64> = self
            .strengths
            .iter()
            .zip(&self.strength_at)
            .filter(|(_, u)| **u <= until + 1e-9)
            .map(|(f, _)| *f)
            .collect();
        if v.is_empty() {
            f64::NAN
        } else {
            log_moments(&v).0
        }
    }

    /// The number of strength values (peaks) up to u/L = `until`.
    pub fn peaks_until(&self, until: f64) -> f64 {
        self.strength_at
            .iter()
            .filter(|u| **u <= until + 1e-9)
            .count() as f64
    }

    /// Mean of the pull's tracked ⟨T⟩ (half-U) over u/L in [0, `until`] (NaN without a record).
    pub fn mean_tracked_t_until(&self, until: f64) -> f64 {
        self.mean_tracked_t_between(0.0, until + 1e-9)
    }

    /// Mean of the pull's tracked ⟨T⟩ (half-U) over u/L in [`from`, `to`) (NaN without a
    /// record there).
    pub fn mean_tracked_t_between(&self, from: f64, to: f64) -> f64 {
        let v: Vec<f64> = self
            .track
            .at
            .iter()
            .zip(&self.track.mean_t)
            .filter(|(u, _)| **u >= from && **u < to)
            .map(|(_, t)| *t)
            .collect();
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    }

    /// ⟨T⟩ [half-U, per-leg] at the snapshot at u/L `u`, if there is one.
    pub fn t_at(&self, u: f64) -> Option<[f64; 2]> {
        self.snapshots
            .iter()
            .find(|(x, _)| (x - u).abs() < 1e-6)
            .map(|s| s.1)
    }

    /// The largest u/L the pull reached.
    pub fn reach(&self) -> f64 {
        self.ratio.last().copied().unwrap_or(0.0)
    }
}

/// One chain's confined vibration: its longest stored history.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct VibrationData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// The cycle counts whose states are stored.
    pub kept: Vec<u64>,
    /// The entanglement record (half-U nets, every cycle, the bed in motion at whole cycles).
    pub track: EntanglementTrack,
}

/// One unconfined vibration state.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct UnconfinedPoint {
    /// Unconfined cycles done.
    pub cycles: u64,
    /// ⟨T⟩ [half-U, per-leg].
    #[serde(with = "super::json_float")]
    pub t: [f64; 2],
    /// Footprint, m² ([`footprint_area`]).
    #[serde(with = "super::json_float")]
    pub footprint_m2: f64,
    /// Spread radius, m ([`spread_radius`]).
    #[serde(with = "super::json_float")]
    pub spread_m: f64,
}

/// One chain's unconfined vibration.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct UnconfinedData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// The confined cycles it started from.
    pub from_cycles: u64,
    /// Its stored states, by cycles.
    pub points: Vec<UnconfinedPoint>,
}

/// The bed as pluviated.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct BedData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Staples in the bed.
    pub staples: usize,
    /// Bed height H_95 over the crown length.
    #[serde(with = "super::json_float")]
    pub height_crowns: f64,
    /// Packing fraction.
    #[serde(with = "super::json_float")]
    pub packing: f64,
    /// ⟨T⟩ [half-U, per-leg].
    #[serde(with = "super::json_float")]
    pub t: [f64; 2],
}

/// ⟨T⟩ of one chain's bed at rest after `cycles` cycles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RestData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Vibration cycles N before the pull.
    pub cycles: u64,
    /// ⟨T⟩ [half-U, per-leg].
    #[serde(with = "super::json_float")]
    pub t: [f64; 2],
}

/// Everything measured in one run folder.
#[derive(Debug, Clone, Default)]
pub struct RunData {
    /// The folder.
    pub dir: PathBuf,
    /// Finished pulls.
    pub pulls: Vec<PullData>,
    /// Confined vibration histories.
    pub vibrations: Vec<VibrationData>,
    /// Unconfined vibrations.
    pub unconfined: Vec<UnconfinedData>,
    /// Pluviated beds.
    pub beds: Vec<BedData>,
    /// ⟨T⟩ at rest after N cycles, per chain and N.
    pub rests: Vec<RestData>,
    /// Wall seconds of the finished and interrupted jobs, from the chains' `clock.csv`.
    pub wall_s: f64,
    /// Pull speed of each rod set, m/s (of the first finished pull; 0 if none).
    pub pull_speed: f64,
}

impl RunData {
    /// The pulls of angle `theta` after `cycles` cycles, by seed.
    pub fn pulls_at(&self, theta: f64, cycles: u64) -> Vec<&PullData> {
        let mut v: Vec<&PullData> = self
            .pulls
            .iter()
            .filter(|p| p.theta == theta && p.cycles == cycles)
            .collect();
        v.sort_by_key(|p| p.seed);
        v
    }

    /// The strength values of every pull of angle `theta` after `cycles` cycles, pooled (the
    /// paper's CDFs pool its three realisations), N.
    pub fn pooled_strengths(&self, theta: f64, cycles: u64) -> Vec<f64> {
        self.pulls_at(theta, cycles)
            .iter()
            .flat_map(|p| p.strengths.iter().copied())
            .collect()
    }

    /// The distinct N of the finished pulls of angle `theta`, ascending.
    pub fn cycles_of(&self, theta: f64) -> Vec<u64> {
        distinct(self.pulls.iter().map(|p| (p.theta, p.cycles)), theta)
    }

    /// The distinct N with ⟨T⟩ at rest of angle `theta` (finished pulls or not), ascending.
    pub fn rest_cycles_of(&self, theta: f64) -> Vec<u64> {
        distinct(self.rests.iter().map(|r| (r.theta, r.cycles)), theta)
    }

    /// The distinct angles with finished pulls, ascending.
    pub fn thetas(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.pulls.iter().map(|p| p.theta).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

/// The distinct N of the (θ, N) of angle `theta`, ascending.
fn distinct(items: impl Iterator<Item = (f64, u64)>, theta: f64) -> Vec<u64> {
    let mut v: Vec<u64> = items.filter(|x| x.0 == theta).map(|x| x.1).collect();
    v.sort_unstable();
    v.dedup();
    v
}

fn track_of(s: &StateFile, group: &str, progress: &str) -> EntanglementTrack {
    series(s, group)
        .and_then(|g| {
            EntanglementTrack::from_columns(|n| g.column(n).map(<[f64]>::to_vec), progress)
        })
        .unwrap_or_default()
}

/// Samples of a force curve kept for the figures (the strengths and the largest force come
/// from the whole curve first): enough to draw it, and a digest stays small.
pub const CURVE_POINTS: usize = 2000;

/// Every k-th sample of the curve (u/L, F), k the smallest that keeps at most `max` of them,
/// and always the last (the pull's reach).
fn thinned(ratio: Vec<f64>, force: Vec<f64>, max: usize) -> (Vec<f64>, Vec<f64>) {
    let n = ratio.len().min(force.len());
    if n <= max {
        return (ratio, force);
    }
    let k = n.div_ceil(max - 1);
    let keep: Vec<usize> = (0..n)
        .step_by(k)
        .chain(((n - 1) % k != 0).then_some(n - 1))
        .collect();
    (
        keep.iter().map(|&i| ratio[i]).collect(),
        keep.iter().map(|&i| force[i]).collect(),
    )
}

fn pull_data(path: &Path, chain: &Path, o: &AnalysisOptions) -> anyhow::Result<PullData> {
    let s = read_state(path)?;
    let w = &s.world;
    let g = series(&s, "pull").ok_or_else(|| {
        anyhow::anyhow!("{}: a pull state without its force series", path.display())
    })?;
    let force = g.column("force").unwrap_or(&[]).to_vec();
    let ratio = g.column("extension_ratio").unwrap_or(&[]).to_vec();
    let peaks = peak_rule(&s, o).find_in_pull(&force);
    let strengths = peaks.iter().map(|p| p.force).collect();
    let strength_at = peaks
        .iter()
        .map(|p| ratio.get(p.index).copied().unwrap_or(f64::NAN))
        .collect();
    let chain_fraction = match g.column("tension_at_max_force") {
        Some(t) if !t.is_empty() => {
            chain_members(t, CHAIN_FRACTION)
                .iter()
                .filter(|m| **m)
                .count() as f64
                / t.len() as f64
        }
        _ => f64::NAN,
    };
    let stem = path
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let (mut snapshots, mut neck) = (Vec::new(), Vec::new());
    for f in files(chain, &format!("{stem}_u")) {
        let snap = read_state(&f)?;
        let u = snap.meta.extension_ratio;
        snapshots.push((u, mean_t_both(&snap, o)));
        if u > 0.0 {
            let n = neck_of_world(&snap.world);
            neck.push((u, n.map_or([f64::NAN; 2], |n| [n.load_ratio, n.depth])));
        }
    }
    snapshots.sort_by(|a, b| a.0.total_cmp(&b.0));
    neck.sort_by(|a, b| a.0.total_cmp(&b.0));
    let max_force = super::peaks::pull_max_force(&force);
    let (ratio, force) = thinned(ratio, force, CURVE_POINTS);
    Ok(PullData {
        theta: s.meta.theta_deg,
        seed: s.meta.seed,
        cycles: s.meta.cycles,
        strengths,
        strength_at,
        el2: w.model.youngs_modulus * w.model.reference_staple.crown_length.powi(2),
        max_force,
        speed: g
            .column("speed")
            .and_then(|v| v.first().copied())
            .unwrap_or(0.0),
        ratio,
        force,
        track: track_of(&s, "pull", "extension_ratio"),
        snapshots,
        neck,
        chain_fraction,
    })
}

fn bed_data(path: &Path, o: &AnalysisOptions) -> anyhow::Result<BedData> {
    let s = read_state(path)?;
    let c = crate::pipeline::job::stored_container(&s.meta.config).ok_or_else(|| {
        anyhow::anyhow!(
            "{}: no pluviation.container in the stored configuration",
            path.display()
        )
    })?;
    let bed = super::bed::bed_structure(&s.world, c.length * c.width);
    Ok(BedData {
        theta: s.meta.theta_deg,
        seed: s.meta.seed,
        staples: s.world.staples.len(),
        height_crowns: bed.height_m / s.world.model.reference_staple.crown_length,
        packing: bed.packing_fraction,
        t: mean_t_both(&s, o),
    })
}

/// One job's measurement, with the configuration hash of the states it was measured on (the
/// job graph's, so a changed pipeline does not reuse it) and the wall seconds the job cost.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Measured<T> {
    /// The states' `config_hash`.
    pub hash: String,
    /// Wall seconds of the job, summed over its attempts (the chain's `clock.csv`; 0 unknown).
    #[serde(with = "super::json_float")]
    pub wall_s: f64,
    /// What was measured.
    pub data: T,
}

/// Everything the report uses from one chain: what [`measure_chain`] finds in its folder, or
/// what a digest kept of it (`super::reproduction_digest`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ChainData {
    /// The chain's folder name (`theta090.0_seed1`).
    pub chain: String,
    /// The pluviated bed.
    pub bed: Option<Measured<BedData>>,
    /// The confined vibration history.
    pub vibration: Option<Measured<VibrationData>>,
    /// The finished pulls, by N.
    pub pulls: Vec<Measured<PullData>>,
    /// The unconfined vibration.
    pub unconfined: Option<Measured<UnconfinedData>>,
    /// ⟨T⟩ at rest per N (pull snapshots at u/L = 0, finished pulls or not; empty in digests
    /// before them).
    #[serde(default)]
    pub rests: Vec<Measured<RestData>>,
}

/// Wall seconds of each job of a chain, by stage name, summed over the attempts in its
/// `clock.csv` (empty without one).
fn clock_seconds(chain: &Path) -> std::collections::BTreeMap<String, f64> {
    let mut m = std::collections::BTreeMap::new();
    if let Ok(text) = std::fs::read_to_string(chain.join("clock.csv")) {
        for l in text.lines().skip(1) {
            let mut f = l.split(',');
            if let (Some(stage), Some(w)) = (f.next(), f.nth(1).and_then(|w| w.parse::<f64>().ok()))
            {
                *m.entry(stage.to_string()).or_insert(0.0) += w;
            }
        }
    }
    m
}

/// The states among `paths` that exist and carry `hash`; the others that exist (an earlier
/// configuration's) are named in `stale`.
fn current(paths: Vec<PathBuf>, hash: &str, stale: &mut Vec<String>) -> Vec<PathBuf> {
    paths
        .into_iter()
        .filter(|p| p.is_file())
        .filter(|p| match crate::checkpoint::read_meta(p) {
            Ok(m) if m.config_hash == hash => true,
            _ => {
                stale.push(p.display().to_string());
                false
            }
        })
        .collect()
}

/// Measures the stored states of `chain` that the report uses and that its current
/// configuration made (missing stages are absent; states of another configuration are skipped
/// and their paths pushed to `stale`); the nets counted are both kinds, reciprocal as in the
/// paper.
pub fn measure_chain(
    chain: &crate::pipeline::job::Chain,
    stale: &mut Vec<String>,
) -> anyhow::Result<ChainData> {
    let o = AnalysisOptions::default();
    debug_assert_eq!(o.nets, NetKind::HalfU);
    let dir = &chain.dir;
    let clock = clock_seconds(dir);
    let wall = |stage: &str| clock.get(stage).copied().unwrap_or(0.0);
    let mut data = ChainData {
        chain: chain.name(),
        ..ChainData::default()
    };
    let hash = chain.pluviation_hash();
    if let Some(p) = current(vec![chain.pluviation_file()], &hash, stale).first() {
        data.bed = Some(Measured {
            data: bed_data(p, &o)?,
            hash,
            wall_s: wall("pluviation"),
        });
    }
    let hash = chain.pull_hash();
    for &n in &chain.cycles {
        let f = chain.pull_file(n);
        if !current(vec![f.clone()], &hash, stale).is_empty() {
            data.pulls.push(Measured {
                data: pull_data(&f, dir, &o)?,
                hash: hash.clone(),
                wall_s: wall(&format!("pull_N{n}")),
            });
        }
    }
    let hash = chain.vibration_hash();
    let vib = current(files(dir, "vibration_N"), &hash, stale);
    if let Some(last) = vib.last() {
        let s = read_state(last)?;
        data.vibration = Some(Measured {
            data: VibrationData {
                theta: s.meta.theta_deg,
                seed: s.meta.seed,
                kept: vib
                    .iter()
                    .filter_map(|p| crate::checkpoint::read_meta(p).ok().map(|m| m.cycles))
                    .collect(),
                track: track_of(&s, "vibration", "cycle"),
            },
            hash,
            wall_s: wall("vibration"),
        });
    }
    let hash = chain.unconfined_hash();
    let unc = current(files(dir, "unconfined_K"), &hash, stale);
    if !unc.is_empty() {
        let mut u = UnconfinedData::default();
        for f in &unc {
            let s = read_state(f)?;
            u.theta = s.meta.theta_deg;
            u.seed = s.meta.seed;
            let config: serde_json::Value = serde_json::from_str(&s.meta.config)
                .map_err(|e| anyhow::anyhow!("{}: stored configuration: {e}", f.display()))?;
            u.from_cycles = config["unconfined"]["from_cycles"].as_u64().unwrap_or(0);
            u.points.push(UnconfinedPoint {
                cycles: s.meta.cycles,
                t: mean_t_both(&s, &o),
                footprint_m2: footprint_area(&s.world),
                spread_m: spread_radius(&s.world),
            });
        }
        u.points.sort_by_key(|p| p.cycles);
        data.unconfined = Some(Measured {
            data: u,
            hash,
            wall_s: wall("unconfined"),
        });
    }
    Ok(data)
}

impl RunData {
    /// The run of folder `dir` made of the chains' measurements (in the chains' order).
    pub fn from_chains(dir: &Path, chains: &[ChainData]) -> Self {
        let mut run = RunData {
            dir: dir.to_path_buf(),
            ..RunData::default()
        };
        for c in chains {
            if let Some(b) = &c.bed {
                run.beds.push(b.data);
                run.wall_s += b.wall_s;
            }
            for p in &c.pulls {
                run.pulls.push(p.data.clone());
                run.wall_s += p.wall_s;
            }
            if let Some(v) = &c.vibration {
                run.vibrations.push(v.data.clone());
                run.wall_s += v.wall_s;
            }
            if let Some(u) = &c.unconfined {
                run.unconfined.push(u.data.clone());
                run.wall_s += u.wall_s;
            }
            run.rests.extend(c.rests.iter().map(|r| r.data));
        }
        run.pull_speed = run.pulls.first().map_or(0.0, |p| p.speed);
        run
    }
}
