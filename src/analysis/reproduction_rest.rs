//! ⟨T⟩ of the bed at rest after N cycles — let settle, rods in, side walls just removed: the
//! pull's u/L = 0 snapshot — measured whether or not that pull has finished. The snapshot is
//! written 2–3 minutes into a 100-staple pull from N = 0 and 5–12 minutes into one from a
//! vibrated bed (which settles longer; three jobs on two cores), so the paper's ⟨T⟩ against N
//! (claims 4 and 5, Fig. 10c) costs the vibrations and minutes a bed, not 45 minutes a pull.

use super::options::AnalysisOptions;
use super::report::mean_t_both;
use super::reproduction::{Measured, RestData, RunData};
use crate::checkpoint::{read_meta, read_state};
use crate::pipeline::job::Chain;

/// The rest snapshots of `chain` stored by its current pull configuration, by N; snapshots of
/// another configuration are named in `stale`.
pub fn measure_rests(
    chain: &Chain,
    stale: &mut Vec<String>,
) -> anyhow::Result<Vec<Measured<RestData>>> {
    let o = &AnalysisOptions::default();
    let hash = chain.pull_hash();
    let mut v = Vec::new();
    for &n in &chain.cycles {
        let f = chain.pull_snapshot_file(n, 0.0);
        if !f.is_file() {
            continue;
        }
        if read_meta(&f).map(|m| m.config_hash).ok().as_deref() != Some(hash.as_str()) {
            stale.push(f.display().to_string());
            continue;
        }
        let s = read_state(&f)?;
        v.push(Measured {
            hash: hash.clone(),
            // The snapshot's cost is the pull's first minutes, counted with the pull.
            wall_s: 0.0,
            data: RestData {
                theta: s.meta.theta_deg,
                seed: s.meta.seed,
                cycles: n,
                t: mean_t_both(&s, o),
            },
        });
    }
    Ok(v)
}

/// `run` with the rests of its pulls added where it has none of its own ([`with_pull_rests`]).
pub fn with_rests_of_pulls(mut run: RunData) -> RunData {
    run.rests = with_pull_rests(std::mem::take(&mut run.rests), &run.pulls);
    run
}

/// The rest values of a run: those measured, and for a pull whose digest predates them, its own
/// u/L = 0 snapshot (each (θ, seed, N) once).
pub fn with_pull_rests(
    mut rests: Vec<RestData>,
    pulls: &[super::reproduction::PullData],
) -> Vec<RestData> {
    for p in pulls {
        let known = rests
            .iter()
            .any(|r| r.theta == p.theta && r.seed == p.seed && r.cycles == p.cycles);
        if let (false, Some(t)) = (known, p.t_at(0.0)) {
            rests.push(RestData {
                theta: p.theta,
                seed: p.seed,
                cycles: p.cycles,
                t,
            });
        }
    }
    rests
}

/// Per-seed ⟨T⟩ at rest (the pull's u/L = 0 snapshot) of angle θ after N cycles, net `k`
/// (0: half-U, 1: per-leg), by seed.
pub(super) fn t_rest(run: &RunData, theta: f64, n: u64, k: usize) -> Vec<(u64, f64)> {
    let mut v: Vec<(u64, f64)> = run
        .rests
        .iter()
        .filter(|r| r.theta == theta && r.cycles == n)
        .map(|r| (r.seed, r.t[k]))
        .collect();
    v.sort_by_key(|r| r.0);
    v
}

/// The N with ⟨T⟩ at rest of at least 2 seeds of each angle (finished pulls or not; one seed
/// has no interval to judge by), ascending.
pub(super) fn rest_cycles(run: &RunData) -> Vec<u64> {
    run.rest_cycles_of(90.0)
        .into_iter()
        .filter(|&n| {
            [20.0, 90.0]
                .iter()
                .all(|&th| t_rest(run, th, n, 0).len() >= 2)
        })
        .collect()
}

/// The table of the rests (`rests.csv`): one row per chain and N, by θ, seed and N.
pub fn rests_csv(rests: &[RestData]) -> String {
    let mut rows = rests.to_vec();
    rows.sort_by(|a, b| {
        (a.theta.total_cmp(&b.theta))
            .then(a.seed.cmp(&b.seed))
            .then(a.cycles.cmp(&b.cycles))
    });
    let mut s = String::from("theta_deg,seed,cycles,mean_T_rest_half_u,mean_T_rest_per_leg\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{:.4},{:.4}\n",
            r.theta, r.seed, r.cycles, r.t[0], r.t[1]
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::super::reproduction::PullData;
    use super::*;

    #[test]
    fn a_pull_fills_in_only_the_rests_not_measured() {
        let measured = RestData {
            theta: 90.0,
            seed: 1,
            cycles: 100,
            t: [2.0, 3.0],
        };
        let pull = |seed, t0| PullData {
            theta: 90.0,
            seed,
            cycles: 100,
            snapshots: vec![(0.0, [t0, t0]), (0.4, [9.0, 9.0])],
            ..PullData::default()
        };
        let r = with_pull_rests(vec![measured], &[pull(1, 5.0), pull(2, 4.0)]);
        assert_eq!(r.len(), 2);
        assert_eq!(r[0], measured, "the measured rest is kept");
        assert_eq!((r[1].seed, r[1].t), (2, [4.0, 4.0]));
        // A pull without its u/L = 0 snapshot adds nothing.
        let bare = PullData {
            snapshots: vec![(0.4, [9.0, 9.0])],
            ..pull(3, 0.0)
        };
        assert_eq!(with_pull_rests(Vec::new(), &[bare]).len(), 0);
        let table = rests_csv(&r);
        assert_eq!(
            table.lines().nth(2),
            Some("90,2,100,4.0000,4.0000"),
            "{table}"
        );
    }
}
