//! How far a reproduction run is: per kind of job, how many the pipeline has, how many are
//! measured (states or digests), their wall time, and what the rest would take at the pace of
//! the finished ones. The grid takes days, spread over many sessions and machines, so the
//! report says what is left and what it costs.

use super::reproduction::ChainData;
use crate::pipeline::job::Chain;
use std::fmt::Write as _;

/// One kind of job of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct KindProgress {
    /// The stage (`pluviation`, `vibration`, `pull θ = 20°`, `unconfined`).
    pub kind: String,
    /// Jobs of this kind in the pipeline.
    pub total: usize,
    /// Jobs finished and measured.
    pub done: usize,
    /// Wall seconds of the finished ones.
    pub wall_s: f64,
    /// Wall seconds the unfinished ones would take at the finished ones' pace (NaN: none
    /// finished to judge by; 0: none left).
    pub remaining_s: f64,
}

/// The progress of the run of `chains`, whose measurements are `data` (same order).
pub fn progress(chains: &[Chain], data: &[ChainData]) -> Vec<KindProgress> {
    let mut out = Vec::new();
    let pair = || chains.iter().zip(data);
    // Pluviations: one per chain, alike in cost.
    let beds: Vec<f64> = data
        .iter()
        .filter_map(|d| d.bed.as_ref().map(|b| b.wall_s))
        .collect();
    out.push(at_mean_pace("pluviation", chains.len(), &beds));
    // Vibrations: their cost is in cycles, and an unfinished one has its stored cycles done.
    let (mut done, mut wall, mut cycles, mut left) = (0, 0.0, 0u64, 0u64);
    for (c, d) in pair() {
        let target = c.cycles.iter().copied().max().unwrap_or(0);
        let kept = d
            .vibration
            .as_ref()
            .map_or(0, |v| v.data.kept.iter().copied().max().unwrap_or(0));
        let whole = d
            .vibration
            .as_ref()
            .is_some_and(|v| c.cycles.iter().all(|n| v.data.kept.contains(n)));
        if whole {
            done += 1;
            wall += d.vibration.as_ref().map_or(0.0, |v| v.wall_s);
            cycles += target;
        } else {
            left += target - kept.min(target);
        }
    }
    out.push(KindProgress {
        kind: "vibration".into(),
        total: chains.len(),
        done,
        wall_s: wall,
        remaining_s: pace(left as f64, wall, cycles as f64),
    });
    // Pulls, by angle (θ = 90° pulls run slower).
    let mut thetas: Vec<f64> = chains.iter().map(|c| c.theta_deg).collect();
    thetas.sort_by(f64::total_cmp);
    thetas.dedup();
    for th in thetas {
        let mine = || pair().filter(|(c, _)| c.theta_deg == th);
        let total = mine().map(|(c, _)| c.cycles.len()).sum();
        let walls: Vec<f64> = mine()
            .flat_map(|(_, d)| d.pulls.iter().map(|p| p.wall_s))
            .collect();
        out.push(at_mean_pace(&format!("pull θ = {th}°"), total, &walls));
    }
    let unconfined = chains.iter().filter(|c| c.unconfined.is_some()).count();
    if unconfined > 0 {
        let walls: Vec<f64> = data
            .iter()
            .filter_map(|d| d.unconfined.as_ref().map(|u| u.wall_s))
            .collect();
        out.push(at_mean_pace("unconfined", unconfined, &walls));
    }
    out
}

/// `total` jobs of which those with wall seconds `walls` are done.
fn at_mean_pace(kind: &str, total: usize, walls: &[f64]) -> KindProgress {
    // fold from +0: an empty f64 sum is −0, which prints as "-0.0".
    let wall = walls.iter().fold(0.0, |a, w| a + w);
    let done = walls.len().min(total);
    KindProgress {
        kind: kind.into(),
        total,
        done,
        wall_s: wall,
        remaining_s: pace((total - done) as f64, wall, done as f64),
    }
}

/// Seconds for `left` units at the pace of `wall` seconds for `done` units.
fn pace(left: f64, wall: f64, done: f64) -> f64 {
    if left == 0.0 {
        0.0
    } else if done > 0.0 && wall > 0.0 {
        left * wall / done
    } else {
        f64::NAN
    }
}

/// The progress section of the report: one table row per (run, kind). The runs of the
/// protocol's checks start from the main run's beds (`make reproduce` links them in), so the
/// caller gives them their own rows only (pulls, and vibrations where they vibrate otherwise).
pub fn progress_section(runs: &[(String, Vec<KindProgress>)]) -> String {
    let mut s = String::from(
        "## Progress\n\nJobs finished and measured (on states or from digests) of those each pipeline has (the protocol's checks start from the main run's beds, so only their own jobs are listed: pulls, and vibrations where they vibrate another way); their wall time (one core each, the chains' `clock.csv`), and what the rest would take at the mean pace of the finished ones of the same kind (vibrations by cycles; unfinished jobs' checkpoints not counted; `?`: none finished to judge by).\n\n| pipeline | jobs | done | wall of those (h) | the rest (core-hours, estimate) |\n|---|---|---|---|---|\n",
    );
    let mut left = 0.0;
    let mut unknown = false;
    for (name, kinds) in runs {
        for k in kinds {
            let rest = if k.remaining_s.is_nan() {
                unknown = true;
                "?".into()
            } else {
                left += k.remaining_s;
                format!("{:.1}", k.remaining_s / 3600.0)
            };
            let _ = writeln!(
                s,
                "| {name} | {} | {} of {} | {:.1} | {rest} |",
                k.kind,
                k.done,
                k.total,
                k.wall_s / 3600.0
            );
        }
    }
    let _ = writeln!(
        s,
        "\nLeft in all: {:.0} core-hours{}, {:.1} days on this machine's 2 cores.\n",
        left / 3600.0,
        if unknown {
            " and the jobs marked `?`"
        } else {
            ""
        },
        left / 3600.0 / 2.0 / 24.0
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::reproduction::{Measured, PullData, VibrationData};
    use crate::pipeline::spec::PipelineSpec;

    fn chains() -> Vec<Chain> {
        let spec = PipelineSpec::parse(
            "name = \"p\"\n[grid]\ntheta_deg = [20.0, 90.0]\ncycles = [0, 10]\nseeds = [1]\n",
        )
        .expect("a pipeline");
        Chain::expand(&spec, std::path::Path::new("/nowhere"))
    }

    fn measured<T>(data: T, wall_s: f64) -> Option<Measured<T>> {
        Some(Measured {
            hash: String::new(),
            wall_s,
            data,
        })
    }

    #[test]
    fn the_rest_goes_at_the_pace_of_the_finished_jobs() {
        let c = chains();
        assert_eq!(c.len(), 2);
        let vib = |kept: Vec<u64>| VibrationData {
            kept,
            ..VibrationData::default()
        };
        let pull = |wall_s| Measured {
            hash: String::new(),
            wall_s,
            data: PullData::default(),
        };
        let d = vec![
            ChainData {
                vibration: measured(vib(vec![0, 10]), 100.0),
                pulls: vec![pull(600.0), pull(1000.0)],
                ..ChainData::default()
            },
            ChainData {
                vibration: measured(vib(vec![0]), 30.0),
                pulls: vec![pull(2000.0)],
                ..ChainData::default()
            },
        ];
        let p = progress(&c, &d);
        let by = |k: &str| p.iter().find(|x| x.kind == k).expect(k).clone();
        // No bed measured: nothing to judge the pluviations by.
        assert!(by("pluviation").remaining_s.is_nan());
        // 10 s a cycle from the finished vibration; the other has 10 cycles left.
        let v = by("vibration");
        assert_eq!((v.done, v.total), (1, 2));
        assert!((v.remaining_s - 100.0).abs() < 1e-9, "{v:?}");
        assert_eq!(by("pull θ = 20°").remaining_s, 0.0);
        let p90 = by("pull θ = 90°");
        assert_eq!((p90.done, p90.total), (1, 2));
        assert!((p90.remaining_s - 2000.0).abs() < 1e-9);
        let s = progress_section(&[("p".into(), p)]);
        assert!(
            s.contains("| p | pull θ = 90° | 1 of 2 | 0.6 | 0.6 |"),
            "{s}"
        );
        assert!(s.contains("and the jobs marked `?`"), "{s}");
    }
}
