//! What the reproduction report (`tangle reproduce`, `docs/reproduction.md`) reads from the run
//! folders: per pull, per vibration history and per unconfined vibration, the seed-level values
//! the claims of [`super::claims`] are judged on. Everything is measured on the stored states;
//! nothing is taken from an earlier analysis.

use super::entanglement::NetKind;
use super::force_chains::chain_members;
use super::options::AnalysisOptions;
use super::report::{CHAIN_FRACTION, log_moments, mean_t_both, peak_rule, series};
use super::tables::files;
use super::tracking::EntanglementTrack;
use crate::checkpoint::{StateFile, read_state};
use crate::stage::unconfined::{footprint_area, spread_radius};
use std::path::{Path, PathBuf};

/// One finished pull and the snapshots of its run.
#[derive(Debug, Clone, Default)]
pub struct PullData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Vibration cycles N before the pull.
    pub cycles: u64,
    /// Strength values F_s (peaks of the paper's rule), N.
    pub strengths: Vec<f64>,
    /// u/L of each strength value.
    pub strength_at: Vec<f64>,
    /// E·l², N (the paper's force scale).
    pub el2: f64,
    /// u/L of each force sample.
    pub ratio: Vec<f64>,
    /// Bundle force at each sample, N.
    pub force: Vec<f64>,
    /// The pull's entanglement record (half-U nets, every 0.05 u/L).
    pub track: EntanglementTrack,
    /// ⟨T⟩ [half-U, per-leg] at each snapshot, by u/L (u/L = 0: the bed at rest before the pull).
    pub snapshots: Vec<(f64, [f64; 2])>,
    /// Fraction of the staples in the force chain carrying 75 % of the tension at the largest
    /// force (NaN without that record).
    pub chain_fraction: f64,
    /// The largest force of the pull, N.
    pub max_force: f64,
    /// Speed of each rod set, m/s.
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
#[derive(Debug, Clone, Default)]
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
#[derive(Debug, Clone, Copy, Default)]
pub struct UnconfinedPoint {
    /// Unconfined cycles done.
    pub cycles: u64,
    /// ⟨T⟩ [half-U, per-leg].
    pub t: [f64; 2],
    /// Footprint, m² ([`footprint_area`]).
    pub footprint_m2: f64,
    /// Spread radius, m ([`spread_radius`]).
    pub spread_m: f64,
}

/// One chain's unconfined vibration.
#[derive(Debug, Clone, Default)]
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
#[derive(Debug, Clone, Copy, Default)]
pub struct BedData {
    /// Crown–leg angle, degrees.
    pub theta: f64,
    /// Realisation seed.
    pub seed: u64,
    /// Staples in the bed.
    pub staples: usize,
    /// Bed height H_95 over the crown length.
    pub height_crowns: f64,
    /// Packing fraction.
    pub packing: f64,
    /// ⟨T⟩ [half-U, per-leg].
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
        let mut v: Vec<u64> = self
            .pulls
            .iter()
            .filter(|p| p.theta == theta)
            .map(|p| p.cycles)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The distinct angles with finished pulls, ascending.
    pub fn thetas(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.pulls.iter().map(|p| p.theta).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

fn track_of(s: &StateFile, group: &str, progress: &str) -> EntanglementTrack {
    series(s, group)
        .and_then(|g| {
            EntanglementTrack::from_columns(|n| g.column(n).map(<[f64]>::to_vec), progress)
        })
        .unwrap_or_default()
}

fn pull_data(path: &Path, chain: &Path, o: &AnalysisOptions) -> anyhow::Result<PullData> {
    let s = read_state(path)?;
    let w = &s.world;
    let g = series(&s, "pull").ok_or_else(|| {
        anyhow::anyhow!("{}: a pull state without its force series", path.display())
    })?;
    let force = g.column("force").unwrap_or(&[]).to_vec();
    let ratio = g.column("extension_ratio").unwrap_or(&[]).to_vec();
    let peaks = peak_rule(&s, o).find(&force);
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
    let mut snapshots = Vec::new();
    for f in files(chain, &format!("{stem}_u")) {
        let snap = read_state(&f)?;
        snapshots.push((snap.meta.extension_ratio, mean_t_both(&snap, o)));
    }
    snapshots.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(PullData {
        theta: s.meta.theta_deg,
        seed: s.meta.seed,
        cycles: s.meta.cycles,
        strengths,
        strength_at,
        el2: w.model.youngs_modulus * w.model.reference_staple.crown_length.powi(2),
        max_force: force.iter().copied().fold(0.0, f64::max),
        speed: g
            .column("speed")
            .and_then(|v| v.first().copied())
            .unwrap_or(0.0),
        ratio,
        force,
        track: track_of(&s, "pull", "extension_ratio"),
        snapshots,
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

/// Wall seconds summed over a chain's `clock.csv` (0 without one).
fn clock_seconds(chain: &Path) -> f64 {
    std::fs::read_to_string(chain.join("clock.csv"))
        .map(|text| {
            text.lines()
                .skip(1)
                .filter_map(|l| l.split(',').nth(2)?.parse::<f64>().ok())
                .sum()
        })
        .unwrap_or(0.0)
}

/// Measures every stored state of the run folder `dir` that the report uses (missing stages are
/// simply absent); the nets counted are both kinds, reciprocal as in the paper.
pub fn gather(dir: &Path) -> anyhow::Result<RunData> {
    let o = AnalysisOptions::default();
    debug_assert_eq!(o.nets, NetKind::HalfU);
    let chains = crate::pipeline::job::chain_dirs(dir)
        .map_err(|e| anyhow::anyhow!("{}: {e} (is it a run folder?)", dir.display()))?;
    let mut run = RunData {
        dir: dir.to_path_buf(),
        ..RunData::default()
    };
    for chain in &chains {
        run.wall_s += clock_seconds(chain);
        if let Some(p) = files(chain, "pluviation").first() {
            run.beds.push(bed_data(p, &o)?);
        }
        for f in files(chain, "pull_N") {
            let name = f
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            if !name.contains("_u") {
                run.pulls.push(pull_data(&f, chain, &o)?);
            }
        }
        let vib = files(chain, "vibration_N");
        if let Some(last) = vib.last() {
            let s = read_state(last)?;
            run.vibrations.push(VibrationData {
                theta: s.meta.theta_deg,
                seed: s.meta.seed,
                kept: vib
                    .iter()
                    .filter_map(|p| crate::checkpoint::read_meta(p).ok().map(|m| m.cycles))
                    .collect(),
                track: track_of(&s, "vibration", "cycle"),
            });
        }
        let unc = files(chain, "unconfined_K");
        if !unc.is_empty() {
            let mut data = UnconfinedData::default();
            for f in &unc {
                let s = read_state(f)?;
                data.theta = s.meta.theta_deg;
                data.seed = s.meta.seed;
                let config: serde_json::Value = serde_json::from_str(&s.meta.config)
                    .map_err(|e| anyhow::anyhow!("{}: stored configuration: {e}", f.display()))?;
                data.from_cycles = config["unconfined"]["from_cycles"].as_u64().unwrap_or(0);
                data.points.push(UnconfinedPoint {
                    cycles: s.meta.cycles,
                    t: mean_t_both(&s, &o),
                    footprint_m2: footprint_area(&s.world),
                    spread_m: spread_radius(&s.world),
                });
            }
            data.points.sort_by_key(|p| p.cycles);
            run.unconfined.push(data);
        }
    }
    run.pull_speed = run.pulls.first().map_or(0.0, |p| p.speed);
    Ok(run)
}
