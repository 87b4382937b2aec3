//! The files of a run folder as the runner sees them: valid for this configuration, stale,
//! damaged (set aside, to be recomputed) or missing.

use super::job::Chain;
use crate::checkpoint::{StateFile, StateMeta, previous_checkpoint, read_meta, read_state};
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
    let checkpoint = |path: PathBuf, hash: String| checkpoints(&path).map(|p| (p, hash.clone()));
    let mut v = vec![(chain.pluviation_file(), chain.pluviation_hash())];
    v.extend(checkpoint(
        chain.pluviation_checkpoint(),
        chain.pluviation_hash(),
    ));
    for &n in &chain.cycles {
        v.push((chain.vibration_file(n), chain.vibration_hash()));
        v.push((chain.pull_file(n), chain.pull_hash()));
        v.extend(checkpoint(chain.pull_checkpoint(n), chain.pull_hash()));
    }
    v.extend(checkpoint(
        chain.vibration_checkpoint(),
        chain.vibration_hash(),
    ));
    if let Some(u) = &chain.unconfined {
        let hash = chain.unconfined_hash();
        v.extend(
            u.keep
                .iter()
                .map(|&k| (chain.unconfined_file(k), hash.clone())),
        );
        v.extend(checkpoint(chain.unconfined_checkpoint(), hash));
    }
    v
}

/// What [`preflight`] found.
#[derive(Debug, Default)]
pub struct Preflight {
    /// Files that stop the run: stale ones (another configuration), which only the user can
    /// decide about.
    pub problems: Vec<String>,
    /// Damaged files set aside: the stages that produce them run again.
    pub set_aside: Vec<String>,
}

/// Checks existing files: damaged ones (that do not open, are incomplete, fail their checksums
/// or have another schema) are set aside to be recomputed, stale ones are problems.
pub fn preflight(chains: &[Chain]) -> Preflight {
    let mut found = Preflight::default();
    for c in chains {
        for (path, hash) in outputs(c) {
            if path.exists() && !path.is_file() {
                found.problems.push(format!(
                    "{}: not a file (a folder or device where a state belongs); move it away",
                    path.display()
                ));
                continue;
            }
            match probe(&path, &hash) {
                FileStatus::Stale => found.problems.push(format!(
                    "{}: stale (made with another configuration); move it away or choose another --out",
                    path.display()
                )),
                FileStatus::Corrupt(why) => match set_aside(&path) {
                    Ok(moved) => found
                        .set_aside
                        .push(format!("damaged: {why}; {moved}; its stage runs again")),
                    Err(e) => found.problems.push(format!("damaged: {why}; {e}")),
                },
                _ => {}
            }
        }
    }
    found
}

/// Renames a damaged file to `<file>.corrupt` (kept for inspection, out of a rerun's way);
/// returns the text that says so, or why it could not be moved.
pub fn set_aside(path: &Path) -> Result<String, String> {
    // A file set aside before keeps its name: the next free `.h5.corrupt`, `.h5.corrupt.2`, …
    let aside = (1..)
        .map(|k| match k {
            1 => path.with_extension("h5.corrupt"),
            k => path.with_extension(format!("h5.corrupt.{k}")),
        })
        .find(|p| std::fs::symlink_metadata(p).is_err())
        .expect("some name is free");
    match std::fs::rename(path, &aside) {
        Ok(()) => Ok(format!("set aside as {}", aside.display())),
        Err(e) => Err(format!(
            "could not be set aside as {} ({e}); move it away by hand",
            aside.display()
        )),
    }
}

/// [`set_aside`]'s text either way.
pub fn set_aside_text(path: &Path) -> String {
    set_aside(path).unwrap_or_else(|e| e)
}

/// A stage's checkpoint files, newest first: `ck` and the one before it ([`previous_checkpoint`]).
pub fn checkpoints(ck: &Path) -> [PathBuf; 2] {
    [ck.to_path_buf(), previous_checkpoint(ck)]
}

/// The newest of a stage's checkpoints made with `hash`, by its meta data alone (for status).
pub fn newest_checkpoint(ck: &Path, hash: &str) -> Option<(PathBuf, StateMeta)> {
    checkpoints(ck)
        .into_iter()
        .find_map(|p| match probe(&p, hash) {
            FileStatus::Valid(m) => Some((p, m)),
            _ => None,
        })
}

/// The newest checkpoint of a stage that reads back whole: `ck`, or the one before it
/// ([`previous_checkpoint`]) if `ck` is missing, damaged or of another configuration. A damaged
/// one is set aside, with a line to `say`.
pub fn read_checkpoint(ck: &Path, hash: &str, say: &mut dyn FnMut(&str)) -> Option<StateFile> {
    for path in checkpoints(ck) {
        match probe(&path, hash) {
            FileStatus::Valid(_) => match read_state(&path) {
                Ok(file) => return Some(file),
                Err(e) => say(&format!(
                    "damaged checkpoint: {e}; {}",
                    set_aside_text(&path)
                )),
            },
            FileStatus::Corrupt(e) => say(&format!(
                "damaged checkpoint: {e}; {}",
                set_aside_text(&path)
            )),
            FileStatus::Missing | FileStatus::Stale => {}
        }
    }
    None
}

/// Removes a finished stage's checkpoints (the newest and the one before).
pub fn remove_checkpoints(ck: &Path) {
    for p in checkpoints(ck) {
        let _ = std::fs::remove_file(p);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setting_aside_twice_keeps_both_files() {
        let dir = std::env::temp_dir().join(format!("tangle-set-aside-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let state = dir.join("vibration_N000010.h5");
        for content in ["first", "second"] {
            std::fs::write(&state, content).unwrap();
            set_aside(&state).unwrap();
        }
        let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
        assert_eq!(read("vibration_N000010.h5.corrupt"), "first");
        assert_eq!(read("vibration_N000010.h5.corrupt.2"), "second");
        assert!(!state.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
