//! The files of a run folder as the runner sees them: valid for this configuration, stale,
//! corrupt (set aside) or missing.

use super::job::Chain;
use crate::checkpoint::{StateMeta, read_meta};
use std::path::{Path, PathBuf};

/// What a file on disk means for its stage.
#[derive(Debug, Clone, PartialEq)]
pub enum FileStatus {
    /// Absent.
    Missing,
    /// Complete and made with this configuration.
    Valid(StateMeta),
    /// Complete but made with another configuration.
    Stale,
    /// Does not open, incomplete, or another schema version.
    Corrupt(String),
}

/// What `path` means for a stage whose outputs carry `hash`.
pub fn probe(path: &Path, hash: &str) -> FileStatus {
    if !path.exists() {
        return FileStatus::Missing;
    }
    match read_meta(path) {
        Ok(m) if m.config_hash == hash => FileStatus::Valid(m),
        Ok(_) => FileStatus::Stale,
        Err(e) => FileStatus::Corrupt(e.to_string()),
    }
}

/// Every output of a chain with the hash it must carry.
pub fn outputs(chain: &Chain) -> Vec<(PathBuf, String)> {
    let mut v = vec![
        (chain.pluviation_file(), chain.pluviation_hash()),
        (chain.pluviation_checkpoint(), chain.pluviation_hash()),
    ];
    for &n in &chain.cycles {
        v.push((chain.vibration_file(n), chain.vibration_hash()));
        v.push((chain.pull_file(n), chain.pull_hash()));
        v.push((chain.pull_checkpoint(n), chain.pull_hash()));
    }
    v.push((chain.vibration_checkpoint(), chain.vibration_hash()));
    v
}

/// Checks existing files; sets corrupt ones aside. Returns the problems found.
pub fn preflight(chains: &[Chain]) -> Vec<String> {
    let mut problems = Vec::new();
    for c in chains {
        for (path, hash) in outputs(c) {
            match probe(&path, &hash) {
                FileStatus::Stale => problems.push(format!(
                    "{}: stale (made with another configuration); move it away or choose another --out",
                    path.display()
                )),
                FileStatus::Corrupt(why) => {
                    let aside = path.with_extension("h5.corrupt");
                    let moved = std::fs::rename(&path, &aside).is_ok();
                    problems.push(format!(
                        "{why}{}",
                        if moved { format!(" — set aside as {}; rerun to recompute it", aside.display()) } else { String::new() }
                    ));
                }
                _ => {}
            }
        }
    }
    problems
}
