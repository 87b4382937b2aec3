//! One job of a pipeline run alone against the reproduction's digests (`tangle run --only JOB
//! --digests DIR`, what a lane of a hand-ordered grid runs on a machine without the states).

use super::job::JobGraph;
use super::measured::without_measured;
use super::runner::run_only_in;
use super::spec::PipelineSpec;
use std::collections::BTreeSet;
use std::path::Path;

/// [`super::run_only`] less the jobs in `measured` whose states no job still to run needs
/// (`tangle run --only JOB --digests DIR`): such a job is not run (returns 0, saying so), a
/// measured one whose states are needed is, and a vibration only as far as the largest N still
/// needed.
pub fn run_only_measured(
    spec: &PipelineSpec,
    out: &Path,
    id: &str,
    measured: &BTreeSet<String>,
) -> Result<usize, super::RunError> {
    let full = JobGraph::new(spec, out);
    if full.find(id).is_none() {
        return run_only_in(full, spec, out, id);
    }
    let (graph, _) = without_measured(full, measured);
    if graph.find(id).is_none() {
        println!(
            "{id}: measured already in the digests, and no job still to run needs its states; nothing to do"
        );
        return Ok(0);
    }
    run_only_in(graph, spec, out, id)
}
