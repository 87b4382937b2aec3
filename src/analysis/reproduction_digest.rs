//! Digests: what the reproduction report measured on each chain's states, kept beside the
//! report (`docs/reproduction/digests/<pipeline name>/<chain>.json`) and committed with it.
//!
//! The reproduction's runs take days of this machine and live outside the repository; a later
//! session may find a fresh machine without them. Runs are deterministic (same configuration
//! and seed, bit-identical states), so what was measured on a state stays true of the state
//! any rerun would make: the report keeps every job's measurement, tagged with the
//! configuration hash of the states it came from, and uses it where the states are gone. States
//! on disk win over a digest (the analysis is rerun on them); a digest item whose hash is not
//! the job's under the pipeline as it is now, or that an older analysis wrote, is dropped.

use super::reproduction::{ChainData, Measured, RunData, measure_chain};
use super::reproduction_digest_upgrade::{PEAKS_OVER_WHOLE_RECORD, upgrade_from_v1};
use crate::pipeline::job::Chain;
use crate::pipeline::spec::PipelineSpec;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of what a digest holds: bump it when the measurement of
/// [`super::reproduction::measure_chain`] changes, so that digests of the old one are not mixed
/// with new measurements (or bring them up to it, `super::reproduction_digest_upgrade`).
/// Version 2: a pull's peaks and largest force from its second sample on.
pub const DIGEST_VERSION: u32 = 2;

/// One run of the reproduction: its pipeline and the folder its states are in.
#[derive(Debug, Clone)]
pub struct Source {
    /// The pipeline file.
    pub pipeline: PathBuf,
    /// The pipeline as loaded.
    pub spec: PipelineSpec,
    /// The run folder.
    pub dir: PathBuf,
}

impl Source {
    /// Parses `PIPELINE[=RUN_FOLDER]`; the run folder defaults to `<runs>/<pipeline name>`, where
    /// `tangle run PIPELINE --out <runs>/<name>` (and `make reproduce`) put it.
    pub fn parse(arg: &str, runs: &Path) -> anyhow::Result<Self> {
        let (file, dir) = match arg.split_once('=') {
            Some((f, d)) => (PathBuf::from(f), Some(PathBuf::from(d))),
            None => (PathBuf::from(arg), None),
        };
        let spec = PipelineSpec::load(&file).map_err(|e| {
            anyhow::anyhow!("{e} (the reproduction takes pipeline files, e.g. pipelines/reproduce.toml, optionally `=RUN_FOLDER`)")
        })?;
        let dir = dir.unwrap_or_else(|| runs.join(&spec.name));
        Ok(Self {
            pipeline: file,
            spec,
            dir,
        })
    }
}

/// A run as the report sees it, and where its measurements came from.
#[derive(Debug, Clone, Default)]
pub struct Gathered {
    /// The measurements.
    pub run: RunData,
    /// Jobs measured on states in the run folder.
    pub from_states: usize,
    /// Jobs taken from digests (their states are not in the run folder).
    pub from_digests: usize,
    /// States and digest items skipped because another configuration or analysis made them.
    pub stale: Vec<String>,
    /// How far the run is, by kind of job.
    pub progress: Vec<super::reproduction_progress::KindProgress>,
}

/// A chain's digest file.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Digest {
    /// [`DIGEST_VERSION`] of the analysis that wrote it.
    version: u32,
    /// The chain's configuration, as its states store it (for the reader; the hashes decide).
    config: serde_json::Value,
    /// The measurements.
    data: ChainData,
}

/// The digest file of chain `name` of pipeline `pipeline` under `digests`.
pub fn digest_path(digests: &Path, pipeline: &str, name: &str) -> PathBuf {
    digests.join(pipeline).join(format!("{name}.json"))
}

/// The digest of `chain` at `path`, brought up to [`DIGEST_VERSION`] where it is older.
fn load(path: &Path, chain: &Chain, stale: &mut Vec<String>) -> anyhow::Result<Option<ChainData>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => anyhow::bail!("{}: {e}", path.display()),
    };
    let mut d: Digest = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: not a reproduction digest ({e}); restore it with `git checkout -- {}`, or delete it to drop what it kept",
            path.display(),
            path.display()
        )
    })?;
    if d.version == PEAKS_OVER_WHOLE_RECORD {
        upgrade_from_v1(&mut d.data, chain, stale);
        d.version = DIGEST_VERSION;
    }
    if d.version != DIGEST_VERSION {
        stale.push(format!(
            "{} (digest version {}, this analysis writes {DIGEST_VERSION})",
            path.display(),
            d.version
        ));
        return Ok(None);
    }
    Ok(Some(d.data))
}

/// Writes through a temporary file and a rename, so that a kill leaves the old digest or the
/// new one, never half of one.
fn save(path: &Path, chain: &Chain, data: &ChainData) -> anyhow::Result<()> {
    if let Some(p) = path.parent() {
        std::fs::create_dir_all(p)?;
    }
    let d = Digest {
        version: DIGEST_VERSION,
        config: serde_json::from_str(&chain.config_json())?,
        data: data.clone(),
    };
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, serde_json::to_string(&d)? + "\n")
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| anyhow::anyhow!("{}: the digest could not be written: {e}", path.display()))
}

/// Where each job's measurement came from.
#[derive(Debug, Default)]
struct Tally {
    states: usize,
    digests: usize,
}

/// `state` if there is one, else the digest's item if the current configuration made it; the
/// state keeps the digest's wall time when its own clock is gone (linked or copied states).
fn pick<T>(
    state: Option<Measured<T>>,
    digest: Option<Measured<T>>,
    hash: &str,
    what: &str,
    tally: &mut Tally,
    stale: &mut Vec<String>,
) -> Option<Measured<T>> {
    let digest = digest.filter(|d| {
        let ok = d.hash == hash;
        if !ok {
            stale.push(format!("{what} (digest of configuration {})", d.hash));
        }
        ok
    });
    match (state, digest) {
        (Some(mut s), d) => {
            tally.states += 1;
            if s.wall_s == 0.0
                && let Some(d) = d
            {
                s.wall_s = d.wall_s;
            }
            Some(s)
        }
        (None, Some(d)) => {
            tally.digests += 1;
            Some(d)
        }
        (None, None) => None,
    }
}

/// The more advanced of two records of one job that grows (the vibration's kept states, the
/// unconfined states): a run in progress on this machine may not yet have reached what an
/// earlier machine stored.
fn pick_longer<T>(
    state: Option<Measured<T>>,
    digest: Option<Measured<T>>,
    hash: &str,
    what: &str,
    len: impl Fn(&T) -> usize,
    tally: &mut Tally,
    stale: &mut Vec<String>,
) -> Option<Measured<T>> {
    match (state, digest) {
        (Some(s), Some(d)) if d.hash == hash && len(&d.data) > len(&s.data) => {
            tally.digests += 1;
            Some(d)
        }
        (s, d) => pick(s, d, hash, what, tally, stale),
    }
}

/// For each N of `chain`, its item (a pull, a bed at rest) measured from the states, or else
/// from the digest (`pick`); `of` are (from the states, from the digest).
fn by_cycles<T>(
    chain: &Chain,
    of: (Vec<Measured<T>>, Vec<Measured<T>>),
    cycles: impl Fn(&T) -> u64,
    what: impl Fn(u64) -> String,
    tally: &mut Tally,
    stale: &mut Vec<String>,
) -> Vec<Measured<T>> {
    let (mut from_states, mut from_digest) = of;
    let take = |v: &mut Vec<Measured<T>>, n| {
        v.iter()
            .position(|m| cycles(&m.data) == n)
            .map(|k| v.remove(k))
    };
    let mut kept = Vec::new();
    for &n in &chain.cycles {
        let (s, d) = (take(&mut from_states, n), take(&mut from_digest, n));
        kept.extend(pick(s, d, &chain.pull_hash(), &what(n), tally, stale));
    }
    kept
}

fn merge(
    chain: &Chain,
    states: ChainData,
    digest: ChainData,
    tally: &mut Tally,
    stale: &mut Vec<String>,
) -> ChainData {
    let name = chain.name();
    let pulls = by_cycles(
        chain,
        (states.pulls, digest.pulls),
        |p| p.cycles,
        |n| format!("{name}/pull_N{n}"),
        tally,
        stale,
    );
    // Not counted: the tally is of jobs, and a rest is the first minutes of a pull.
    let rests = by_cycles(
        chain,
        (states.rests, digest.rests),
        |r| r.cycles,
        |n| format!("{name}/pull_N{n} at rest"),
        &mut Tally::default(),
        stale,
    );
    ChainData {
        chain: name.clone(),
        bed: pick(
            states.bed,
            digest.bed,
            &chain.pluviation_hash(),
            &format!("{name}/pluviation"),
            tally,
            stale,
        ),
        vibration: pick_longer(
            states.vibration,
            digest.vibration,
            &chain.vibration_hash(),
            &format!("{name}/vibration"),
            |v| v.kept.len(),
            tally,
            stale,
        ),
        pulls,
        unconfined: pick_longer(
            states.unconfined,
            digest.unconfined,
            &chain.unconfined_hash(),
            &format!("{name}/unconfined"),
            |u| u.points.len(),
            tally,
            stale,
        ),
        rests,
    }
}

/// Measures the run of `src` from its states where they are and from the digests under
/// `digests` where they are not, and rewrites each chain's digest with the result.
pub fn gather(src: &Source, digests: &Path) -> anyhow::Result<Gathered> {
    let mut stale = Vec::new();
    let mut tally = Tally::default();
    let mut chains = Vec::new();
    let expanded = Chain::expand(&src.spec, &src.dir);
    for chain in &expanded {
        let states = if chain.dir.is_dir() {
            let mut data = measure_chain(chain, &mut stale)?;
            data.rests = super::reproduction_rest::measure_rests(chain, &mut stale)?;
            data
        } else {
            ChainData::default()
        };
        let path = digest_path(digests, &src.spec.name, &chain.name());
        let digest = load(&path, chain, &mut stale)?.unwrap_or_default();
        let merged = merge(chain, states, digest, &mut tally, &mut stale);
        let any = merged.bed.is_some()
            || merged.vibration.is_some()
            || merged.unconfined.is_some()
            || !merged.pulls.is_empty()
            || !merged.rests.is_empty();
        if any {
            save(&path, chain, &merged)?;
        }
        chains.push(merged);
    }
    Ok(Gathered {
        run: super::reproduction_rest::with_rests_of_pulls(RunData::from_chains(&src.dir, &chains)),
        from_states: tally.states,
        from_digests: tally.digests,
        stale,
        progress: super::reproduction_progress::progress(&expanded, &chains),
    })
}

/// The ids (`<chain>/<stage>`) of the jobs of `spec` (run folder `out`) that the digests under
/// `digests` hold for the pipeline as it is now: a vibration or unconfined vibration only with
/// every state it keeps. Also names the digest items of another configuration or version.
pub fn measured_jobs(
    spec: &PipelineSpec,
    out: &Path,
    digests: &Path,
) -> anyhow::Result<(std::collections::BTreeSet<String>, Vec<String>)> {
    let mut ids = std::collections::BTreeSet::new();
    let mut stale = Vec::new();
    for c in Chain::expand(spec, out) {
        let name = c.name();
        let Some(d) = load(&digest_path(digests, &spec.name, &name), &c, &mut stale)? else {
            continue;
        };
        let mut add = |ok: bool, hash: &str, want: &str, stage: String| {
            if hash != want {
                stale.push(format!("{name}/{stage} (digest of configuration {hash})"));
            } else if ok {
                ids.insert(format!("{name}/{stage}"));
            }
        };
        if let Some(b) = &d.bed {
            add(true, &b.hash, &c.pluviation_hash(), "pluviation".into());
        }
        if let Some(v) = &d.vibration {
            let whole = c.cycles.iter().all(|n| v.data.kept.contains(n));
            add(whole, &v.hash, &c.vibration_hash(), "vibration".into());
        }
        for p in &d.pulls {
            let stage = format!("pull_N{}", p.data.cycles);
            add(
                c.cycles.contains(&p.data.cycles),
                &p.hash,
                &c.pull_hash(),
                stage,
            );
        }
        if let (Some(u), Some(spec_u)) = (&d.unconfined, &c.unconfined) {
            let whole = spec_u
                .keep
                .iter()
                .all(|k| u.data.points.iter().any(|p| p.cycles == *k));
            add(whole, &u.hash, &c.unconfined_hash(), "unconfined".into());
        }
    }
    Ok((ids, stale))
}

#[cfg(test)]
pub(super) mod tests {
    use super::super::reproduction::{BedData, PullData, RestData, VibrationData};
    use super::*;

    /// The first chain of the embedded quick pipeline (run folder nowhere).
    pub(in crate::analysis) fn chain() -> Chain {
        let mut spec = PipelineSpec::parse(include_str!("../../pipelines/quick.toml")).unwrap();
        spec.normalise().unwrap();
        Chain::expand(&spec, Path::new("/nonexistent"))
            .into_iter()
            .next()
            .unwrap()
    }

    fn item<T>(hash: &str, wall_s: f64, data: T) -> Option<Measured<T>> {
        Some(Measured {
            hash: hash.into(),
            wall_s,
            data,
        })
    }

    fn pull(c: &Chain, n: u64, max_force: f64) -> Measured<PullData> {
        Measured {
            hash: c.pull_hash(),
            wall_s: 5.0,
            data: PullData {
                cycles: n,
                max_force,
                strengths: vec![1e-3, f64::NAN],
                ..PullData::default()
            },
        }
    }

    fn rest(c: &Chain, n: u64, t: f64) -> Measured<RestData> {
        Measured {
            hash: c.pull_hash(),
            wall_s: 0.0,
            data: RestData {
                cycles: n,
                t: [t, t],
                ..RestData::default()
            },
        }
    }

    #[test]
    fn states_win_digests_fill_in_and_other_configurations_are_dropped() {
        let c = chain();
        let (first, last) = (c.cycles[0], *c.cycles.last().unwrap());
        let bed = |h| BedData {
            height_crowns: h,
            ..BedData::default()
        };
        let vib = |k: Vec<u64>| VibrationData {
            kept: k,
            ..VibrationData::default()
        };
        let states = ChainData {
            bed: item(&c.pluviation_hash(), 0.0, bed(0.2)),
            vibration: item(&c.vibration_hash(), 9.0, vib(vec![0])),
            pulls: vec![pull(&c, first, 2.0)],
            rests: vec![rest(&c, first, 2.0)],
            ..ChainData::default()
        };
        let digest = ChainData {
            bed: item(&c.pluviation_hash(), 7.0, bed(0.3)),
            vibration: item(&c.vibration_hash(), 8.0, vib(vec![0, last])),
            pulls: vec![pull(&c, first, 1.0), pull(&c, last, 3.0)],
            unconfined: item("another configuration", 1.0, Default::default()),
            rests: vec![rest(&c, first, 1.0), rest(&c, last, 3.0)],
            ..ChainData::default()
        };
        let (mut tally, mut stale) = (Tally::default(), Vec::new());
        let m = merge(&c, states, digest, &mut tally, &mut stale);
        let b = m.bed.unwrap();
        assert_eq!(b.data.height_crowns, 0.2, "the state wins");
        assert_eq!(
            b.wall_s, 7.0,
            "and keeps the digest's clock when it has none"
        );
        assert_eq!(
            m.vibration.unwrap().data.kept,
            vec![0, last],
            "the longer history"
        );
        let forces: Vec<f64> = m.pulls.iter().map(|p| p.data.max_force).collect();
        assert_eq!(forces, vec![2.0, 3.0]);
        let rests: Vec<f64> = m.rests.iter().map(|r| r.data.t[0]).collect();
        assert_eq!(
            rests,
            vec![2.0, 3.0],
            "rests as pulls: states win, digests fill in"
        );
        assert!(m.unconfined.is_none());
        assert_eq!(stale.len(), 1, "{stale:?}");
        assert_eq!((tally.states, tally.digests), (2, 2));
    }

    #[test]
    fn a_digest_round_trips_through_its_file_and_a_damaged_one_is_named() {
        let c = chain();
        let dir = std::env::temp_dir().join(format!("tangle-digest-{}", std::process::id()));
        let path = digest_path(&dir, "quick", &c.name());
        let data = ChainData {
            chain: c.name(),
            pulls: vec![pull(&c, c.cycles[0], 2.5)],
            ..ChainData::default()
        };
        save(&path, &c, &data).unwrap();
        let mut stale = Vec::new();
        let back = load(&path, &c, &mut stale).unwrap().unwrap();
        assert_eq!(back.pulls[0].data.max_force, 2.5);
        assert!(back.pulls[0].data.strengths[1].is_nan());
        assert!(stale.is_empty());
        std::fs::write(&path, "{").unwrap();
        let e = load(&path, &c, &mut stale).unwrap_err().to_string();
        assert!(e.contains("git checkout"), "{e}");
        let text = serde_json::json!({"version": DIGEST_VERSION + 1, "config": {}, "data": {
            "chain": "x", "bed": null, "vibration": null, "pulls": [], "unconfined": null}});
        std::fs::write(&path, text.to_string()).unwrap();
        assert!(load(&path, &c, &mut stale).unwrap().is_none());
        assert_eq!(stale.len(), 1, "{stale:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
