//! One writer per output: a lock file naming its holder (pid, host, start time, command).
//!
//! `tangle run` locks its whole output folder (`<out>/tangle.lock`); a SLURM task, which runs one
//! job (`--only`), locks that job alone (`<chain>/<stage>.lock`), so the tasks of one sweep run
//! side by side while a second sweep, or a local run, on the same folder is refused. A lock whose
//! holder is gone (same host, no such process) is stale and taken over, with a message.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Who holds a lock.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Holder {
    /// Process id.
    pub pid: u32,
    /// Host name.
    pub host: String,
    /// Start time, seconds since the Unix epoch.
    pub started: u64,
    /// The command line.
    pub command: String,
    /// The SLURM job and array task (`SLURM_JOB_ID`, `SLURM_ARRAY_TASK_ID`) it ran in, if any:
    /// a requeued task, on whatever node, takes over its own earlier lock.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slurm_task: Option<String>,
}

/// This process's SLURM job and array task, if it runs in one.
fn slurm_task() -> Option<String> {
    let job = std::env::var("SLURM_JOB_ID").ok()?;
    let task = std::env::var("SLURM_ARRAY_TASK_ID").unwrap_or_default();
    Some(format!("{job}_{task}"))
}

/// The locks this process holds, so a stop that ends the process can release them.
static HELD: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Releases every lock this process holds (before `std::process::exit`, which runs no drops).
pub fn release_all() {
    for p in HELD
        .lock()
        .map(|mut h| std::mem::take(&mut *h))
        .unwrap_or_default()
    {
        if Lock::holder(&p).is_some_and(|h| h.pid == std::process::id() && h.host == host_name()) {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl Holder {
    /// This process.
    pub fn me() -> Self {
        Holder {
            pid: std::process::id(),
            host: host_name(),
            started: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
            command: std::env::args().collect::<Vec<_>>().join(" "),
            slurm_task: slurm_task(),
        }
    }

    /// Whether the holder is certainly gone: on this host with no process of its pid, or an
    /// earlier run of this very SLURM task (requeued: the lock is its own).
    pub fn is_gone(&self) -> bool {
        (self.host == host_name() && !Path::new(&format!("/proc/{}", self.pid)).exists())
            || (self.slurm_task.is_some() && self.slurm_task == slurm_task())
    }
}

impl std::fmt::Display for Holder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "pid {} on {} since {} (unix time; `{}`)",
            self.pid, self.host, self.started, self.command
        )
    }
}

/// This machine's name.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "unknown".into())
}

/// A held lock; dropping it releases it.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

/// Why a lock was not taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// Another live (or unverifiable) process holds it.
    #[error(
        "{path} is held by {holder}: another tangle is writing there; wait for it, stop it, or choose another --out (delete the lock only if that process is gone)"
    )]
    Held {
        /// The lock file.
        path: String,
        /// Its holder.
        holder: Holder,
    },
    /// The lock file could not be made or read.
    #[error("{path}: cannot lock: {message}")]
    Io {
        /// The lock file.
        path: String,
        /// The cause.
        message: String,
    },
}

impl Lock {
    /// Takes the lock at `path`, taking over a stale one (saying so through `say`).
    pub fn acquire(path: &Path, say: &mut dyn FnMut(&str)) -> Result<Lock, LockError> {
        let io = |e: std::io::Error| LockError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        // The holder is written to a file of this thread's own and published by a hard link,
        // which fails if the lock exists: a lock is never seen empty or half-written.
        let mine = path.with_extension(format!(
            "lock.{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        ));
        let text = serde_json::to_string(&Holder::me()).expect("holder serialises");
        std::fs::File::create(&mine)
            .and_then(|mut f| f.write_all(text.as_bytes()).and_then(|_| f.sync_all()))
            .map_err(|e| {
                let _ = std::fs::remove_file(&mine);
                io(e)
            })?;
        let result = Self::take(path, &mine, say);
        let _ = std::fs::remove_file(&mine);
        result
    }

    /// [`Lock::acquire`]'s attempts to publish `mine` as the lock at `path`.
    fn take(path: &Path, mine: &Path, say: &mut dyn FnMut(&str)) -> Result<Lock, LockError> {
        let io = |e: std::io::Error| LockError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        for _ in 0..50 {
            match std::fs::hard_link(mine, path) {
                Ok(()) => {
                    HELD.lock().map(|mut h| h.push(path.to_path_buf())).ok();
                    return Ok(Lock {
                        path: path.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let Some(holder) = Self::holder(path) else {
                        // Not written by this version (a lock is published whole), or damaged.
                        std::thread::sleep(std::time::Duration::from_millis(200));
                        if Self::holder(path).is_none()
                            && path.exists()
                            && Self::remove_if(path, None)
                        {
                            say(&format!("{}: unreadable lock, taken over", path.display()));
                        }
                        continue;
                    };
                    if !holder.is_gone() {
                        return Err(LockError::Held {
                            path: path.display().to_string(),
                            holder,
                        });
                    }
                    if Self::remove_if(path, Some(&holder)) {
                        say(&format!(
                            "{}: stale lock of {holder} (that process is gone); taken over",
                            path.display()
                        ));
                    }
                }
                Err(e) => return Err(io(e)),
            }
        }
        Err(LockError::Io {
            path: path.display().to_string(),
            message: "could not take the lock (it keeps changing hands)".into(),
        })
    }

    /// Removes the lock at `path` only if it still records `stale` (None: unreadable), and says
    /// whether it did. Two runs taking over one stale lock at once must not remove each other's
    /// fresh one, so a takeover holds `<lock>.takeover` (made exclusively) while it looks again
    /// and removes: nobody else can remove the lock meanwhile, and nobody can replace it while
    /// it exists. A takeover guard left by a run killed in those microseconds expires after 10 s.
    fn remove_if(path: &Path, stale: Option<&Holder>) -> bool {
        let guard = path.with_extension("lock.takeover");
        let taken = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&guard)
            .is_ok();
        if !taken {
            let expired = std::fs::metadata(&guard)
                .and_then(|m| m.modified())
                .is_ok_and(|t| t.elapsed().is_ok_and(|a| a.as_secs() > 10));
            if expired {
                let _ = std::fs::remove_file(&guard);
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
            return false;
        }
        let removed = Self::holder(path).as_ref() == stale && std::fs::remove_file(path).is_ok();
        let _ = std::fs::remove_file(&guard);
        removed
    }

    /// The holder recorded in the lock file at `path`, if it reads.
    pub fn holder(path: &Path) -> Option<Holder> {
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
    }

    /// The live holder of the lock at `path`, if any (a stale or absent lock has none).
    pub fn live_holder(path: &Path) -> Option<Holder> {
        Self::holder(path).filter(|h| !h.is_gone())
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        if let Ok(mut h) = HELD.lock() {
            h.retain(|p| p != &self.path);
        }
        // Only our own: a lock taken over meanwhile is not ours to remove.
        if Self::holder(&self.path)
            .is_some_and(|h| h.pid == std::process::id() && h.host == host_name())
        {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_is_exclusive_and_a_stale_one_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("tangle-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tangle.lock");
        let mut said = Vec::new();
        let lock = Lock::acquire(&path, &mut |m| said.push(m.to_string())).unwrap();
        assert_eq!(Lock::holder(&path).unwrap().pid, std::process::id());
        let e = Lock::acquire(&path, &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(lock);
        assert!(!path.exists(), "dropping releases it");

        // A holder on this host whose process has ended.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = Holder {
            pid: dead,
            ..Holder::me()
        };
        std::fs::write(&path, serde_json::to_string(&stale).unwrap()).unwrap();
        assert!(Lock::live_holder(&path).is_none());
        let lock = Lock::acquire(&path, &mut |m| said.push(m.to_string())).unwrap();
        assert!(said.iter().any(|m| m.contains("stale lock")), "{said:?}");
        drop(lock);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn runs_taking_over_one_stale_lock_at_once_leave_exactly_one_holder() {
        let dir = std::env::temp_dir().join(format!("tangle-lock-race-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tangle.lock");
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = serde_json::to_string(&Holder {
            pid: dead,
            ..Holder::me()
        })
        .unwrap();
        for round in 0..20 {
            std::fs::write(&path, &stale).unwrap();
            let start = std::sync::Barrier::new(4);
            let won: Vec<Option<Lock>> = std::thread::scope(|s| {
                let hs: Vec<_> = (0..4)
                    .map(|_| {
                        s.spawn(|| {
                            start.wait();
                            Lock::acquire(&path, &mut |_| {}).ok()
                        })
                    })
                    .collect();
                hs.into_iter().map(|h| h.join().unwrap()).collect()
            });
            let holders = won.iter().filter(|l| l.is_some()).count();
            assert_eq!(
                holders, 1,
                "round {round}: {holders} runs think they hold the lock"
            );
            assert!(
                Lock::live_holder(&path).is_some(),
                "round {round}: the lock is on disk"
            );
            drop(won);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
