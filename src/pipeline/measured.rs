//! A run that leaves out the jobs already measured elsewhere (`tangle run --digests`): the
//! reproduction's grid takes days, its states live outside the repository, and a later session
//! may find a fresh machine without them; what the report measured on them is kept in digests
//! (`crate::analysis::reproduction_digest`). A job measured there is not run again unless a job
//! that is run needs its states, and then a vibration runs only as far as the largest N still
//! needed (its states up to there are the same: a vibration's hash leaves out its length).

use super::job::{JobGraph, StageKey};
use std::collections::BTreeSet;

/// `graph` without the jobs whose ids (`<chain>/<stage>`) are in `measured` and whose states
/// no remaining job needs; returns it and how many jobs were left out.
pub fn without_measured(graph: JobGraph, measured: &BTreeSet<String>) -> (JobGraph, usize) {
    let total = graph.jobs.len();
    let mut chains = Vec::new();
    let mut stages = Vec::new();
    for mut c in graph.chains {
        let name = c.name();
        let done = |s: StageKey| measured.contains(&format!("{name}/{}", s.name()));
        let pulls: Vec<u64> = c
            .cycles
            .iter()
            .copied()
            .filter(|&n| !done(StageKey::Pull { cycles: n }))
            .collect();
        let unconfined = c.unconfined.is_some() && !done(StageKey::Unconfined);
        let vibration = !done(StageKey::Vibration) || !pulls.is_empty() || unconfined;
        let pluviation = !done(StageKey::Pluviation) || vibration;
        if !done(StageKey::Vibration) {
            // The vibration is measured itself: it keeps every N.
        } else if vibration {
            let mut keep = pulls.clone();
            if unconfined && let Some(u) = &c.unconfined {
                keep.push(u.from_cycles);
            }
            keep.sort_unstable();
            keep.dedup();
            c.vibration.cycles = *keep.last().expect("a needed vibration keeps a state");
            c.cycles = keep;
        }
        let mut list = Vec::new();
        if pluviation {
            list.push(StageKey::Pluviation);
        }
        if vibration {
            list.push(StageKey::Vibration);
        }
        list.extend(pulls.iter().map(|&n| StageKey::Pull { cycles: n }));
        if unconfined {
            list.push(StageKey::Unconfined);
        }
        chains.push(c);
        stages.push(list);
    }
    let g = JobGraph::from_stages(chains, stages);
    let left_out = total - g.jobs.len();
    (g, left_out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::spec::PipelineSpec;
    use std::path::Path;

    fn graph() -> JobGraph {
        let mut spec =
            PipelineSpec::parse("[grid]\ntheta_deg = [90.0]\ncycles = [0, 2, 5, 9]\nseeds = [1]\n")
                .unwrap();
        spec.normalise().unwrap();
        JobGraph::new(&spec, Path::new("out"))
    }

    fn ids(g: &JobGraph) -> Vec<String> {
        (0..g.jobs.len()).map(|j| g.id(j)).collect()
    }

    fn set(v: &[&str]) -> BTreeSet<String> {
        v.iter().map(|s| format!("theta090.0_seed1/{s}")).collect()
    }

    #[test]
    fn nothing_measured_leaves_the_graph_whole() {
        let (g, n) = without_measured(graph(), &BTreeSet::new());
        assert_eq!(n, 0);
        assert_eq!(ids(&g), ids(&graph()));
        assert_eq!(g.chains[0].vibration.cycles, 9);
    }

    #[test]
    fn a_measured_vibration_runs_only_as_far_as_the_pulls_left() {
        let m = set(&["pluviation", "vibration", "pull_N5", "pull_N9"]);
        let (g, n) = without_measured(graph(), &m);
        assert_eq!(n, 2);
        let expected = ["pluviation", "vibration", "pull_N0", "pull_N2"];
        let expected: Vec<String> = expected
            .iter()
            .map(|s| format!("theta090.0_seed1/{s}"))
            .collect();
        assert_eq!(ids(&g), expected);
        let c = &g.chains[0];
        assert_eq!((c.cycles.clone(), c.vibration.cycles), (vec![0, 2], 2));
        assert_eq!(c.vibration_hash(), graph().chains[0].vibration_hash());
        assert_eq!(c.pull_hash(), graph().chains[0].pull_hash());
        let pull = g.find("theta090.0_seed1/pull_N2").unwrap();
        let vib = g.find("theta090.0_seed1/vibration").unwrap();
        assert_eq!(g.jobs[pull].deps, vec![vib]);
    }

    #[test]
    fn a_chain_measured_whole_runs_nothing_and_an_unmeasured_vibration_keeps_every_n() {
        let all = set(&[
            "pluviation",
            "vibration",
            "pull_N0",
            "pull_N2",
            "pull_N5",
            "pull_N9",
        ]);
        let (g, n) = without_measured(graph(), &all);
        assert_eq!((g.jobs.len(), n), (0, 6));
        let (g, _) = without_measured(graph(), &set(&["pull_N0"]));
        assert_eq!(g.chains[0].cycles, vec![0, 2, 5, 9]);
        assert_eq!(g.jobs.len(), 5);
    }
}
