//! Writes that fail and files that are damaged lose nothing: a write over the file-size limit
//! stops the stage naming the file and the cause and leaves the last checkpoint as it was; a
//! damaged newest checkpoint falls back to the one before; a state damaged inside its data is
//! caught by its checksum, set aside, and recomputed by the stage that produces it.

use crate::common::*;
use crate::midway::{CHAIN, checkpoint, modified, reference, run_until};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};
use tangle::checkpoint::previous_checkpoint;

/// Runs `tangle run PIPELINE --out OUT` with the file-size limit at `kib` KiB (`ulimit -f`).
fn run_limited(pipeline: &Path, out: &Path, kib: u64) -> Output {
    std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -f {kib} && exec \"$0\" run \"$1\" --out \"$2\""
        ))
        .arg(env!("CARGO_BIN_EXE_tangle"))
        .arg(pipeline)
        .arg(out)
        .env("TANGLE_PYTHON", "/bin/false")
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Temporary files left under `dir`.
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.to_string_lossy().ends_with(".tmp") {
            v.push(p);
        }
    }
    v
}

/// Overwrites `len` bytes of `path` from `at` with a pattern.
fn damage(path: &Path, at: usize, len: usize) {
    let mut bytes = std::fs::read(path).unwrap();
    for b in &mut bytes[at..at + len] {
        *b ^= 0x5a;
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_pull_write_over_the_file_size_limit_stops_it_naming_the_file_and_keeps_its_checkpoint() {
    let pipeline = input("good/tiny_pull.toml");
    let a = reference("limit-a");
    let b = temp_dir("limit-b");
    let mut child = run_until(&pipeline, &b, &checkpoint(&b), None).expect("the pull started");
    child.kill().unwrap();
    child.wait().unwrap();
    let ck = [checkpoint(&b), previous_checkpoint(&checkpoint(&b))];
    let saved: Vec<Option<Vec<u8>>> = ck.iter().map(|p| std::fs::read(p).ok()).collect();
    assert!(
        saved.iter().any(Option::is_some),
        "a checkpoint to continue from"
    );

    // 50 KiB: every state of this bed is larger, so the pull's next write fails.
    let o = run_limited(&pipeline, &b, 50);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("pull_N000000_") && t.contains("File too large") && t.contains("ulimit -f"),
        "names the file and the cause:\n{t}"
    );
    assert!(t.contains("from checkpoint at u/L"), "it had resumed:\n{t}");
    let after: Vec<Option<Vec<u8>>> = ck.iter().map(|p| std::fs::read(p).ok()).collect();
    assert!(after == saved, "the checkpoints are as they were");
    assert_eq!(leftovers(&b.join(CHAIN)), Vec::<PathBuf>::new());

    // Without the limit the same command continues from it and ends as an uninterrupted run.
    let o = run_states(&pipeline, &b);
    assert!(o.status.success(), "{}", text(&o));
    assert_same_files(&a, &b, "");
}

#[test]
fn a_vibration_whose_state_cannot_be_written_stops_at_that_cycle() {
    let pipeline = input("good/tiny.toml");
    let out = temp_dir("limit-vibration");
    let o = tangle()
        .args(["run", "--only", "theta090.0_seed1/pluviation", "--out"])
        .arg(&out)
        .arg(&pipeline)
        .env("TANGLE_PYTHON", "/bin/false")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let o = run_limited(&pipeline, &out, 50);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("vibration_N000000.h5") && t.contains("File too large"),
        "{t}"
    );
    assert!(t.contains("stopped there, at cycle 0 of 2"), "{t}");
    assert!(t.contains("pull_N0: skipped"), "{t}");
    let chain = out.join(CHAIN);
    assert!(tangle::checkpoint::read_state(&chain.join("pluviation.h5")).is_ok());
    assert!(!chain.join("vibration_N000000.h5").exists());
    assert_eq!(leftovers(&chain), Vec::<PathBuf>::new());
}

#[test]
fn a_damaged_newest_checkpoint_falls_back_to_the_one_before() {
    let pipeline = input("good/tiny_pull.toml");
    let a = reference("fallback-a");
    let b = temp_dir("fallback-b");
    let ck = checkpoint(&b);
    let prev = previous_checkpoint(&ck);
    // Kill the pull once it has a checkpoint and one before it; should the kill land between
    // the two renames (only the previous left), let it go on and try again.
    let mut since = None;
    for _ in 0..5 {
        let mut child = run_until(&pipeline, &b, &ck, since).expect("the pull started");
        let t = Instant::now();
        while !(prev.exists() && ck.exists()) {
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "no second checkpoint"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        child.kill().unwrap();
        child.wait().unwrap();
        let u = |p: &Path| tangle::checkpoint::read_meta(p).map_or(f64::NAN, |m| m.extension_ratio);
        // Both, and at different u/L (a snapshot's checkpoint may share a sample's u/L).
        if u(&ck) > u(&prev) {
            break;
        }
        since = modified(&ck).or(modified(&prev));
    }
    assert!(
        ck.exists() && prev.exists(),
        "a checkpoint and the one before"
    );
    let before = tangle::checkpoint::read_meta(&prev)
        .unwrap()
        .extension_ratio;
    let newest = tangle::checkpoint::read_meta(&ck).unwrap().extension_ratio;
    assert!(
        newest > before,
        "the newest is further: {newest} > {before}"
    );
    // With only the previous one left (a kill between the renames), status still sees it.
    let away = ck.with_extension("h5.away");
    std::fs::rename(&ck, &away).unwrap();
    let status = status(&pipeline, &b);
    assert!(
        status.contains(&format!("partial: checkpoint at u/L = {before:.3}")),
        "{status}"
    );
    std::fs::rename(&away, &ck).unwrap();
    let len = std::fs::metadata(&ck).unwrap().len() as usize;
    damage(&ck, len / 3, len / 3);
    let o = run_states(&pipeline, &b);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("damaged checkpoint") && t.contains("set aside"),
        "{t}"
    );
    assert!(
        b.join(CHAIN)
            .join("pull_N000000_checkpoint.h5.corrupt")
            .exists()
    );
    assert!(
        t.contains(&format!("from checkpoint at u/L = {before:.3}")),
        "continued from the previous checkpoint (u/L = {before:.3}; newest {newest:.3}):\n{t}"
    );
    assert!(
        !ck.exists() && !prev.exists(),
        "a finished pull removes both"
    );
    assert_same_files(&a, &b, "");
}

#[test]
fn a_state_damaged_inside_its_data_is_caught_set_aside_and_recomputed() {
    let pipeline = input("good/tiny.toml");
    let out = temp_dir("damaged-data");
    assert!(run_states(&pipeline, &out).status.success());
    let reference = dump_dir(&out);
    let chain = out.join(CHAIN);
    let victim = chain.join("vibration_N000001.h5");
    // Damage the sphere positions themselves (not the metadata a quick look reads), and make
    // the pull that starts from this state run again.
    let chunk = {
        let f = hdf5::File::open(&victim).unwrap();
        let ds = f.dataset("particles/position").unwrap();
        ds.chunk_info(0).expect("a chunked, checksummed dataset")
    };
    damage(&victim, chunk.addr as usize + 8, 16);
    std::fs::remove_file(chain.join("pull_N000001.h5")).unwrap();
    let o = run_states(&pipeline, &out);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(
        t.contains("damaged input")
            && t.contains("vibration_N000001.h5")
            && t.contains("set aside"),
        "{t}"
    );
    assert!(chain.join("vibration_N000001.h5.corrupt").exists());
    assert_eq!(dump_dir(&out), reference, "recomputed bit for bit");
}

/// A small tmpfs mounted for one test and unmounted after it, whatever the outcome.
struct Mount(PathBuf);

impl Mount {
    /// Mounts a tmpfs of `size` (e.g. `600k`) at a fresh folder; None where this machine does
    /// not let the tests mount (not root, or a container without the capability).
    fn tmpfs(name: &str, size: &str) -> Option<Mount> {
        let dir = temp_dir(name);
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Mount(dir))
    }

    fn remount(&self, options: &str) {
        let s = std::process::Command::new("mount")
            .args(["-o", &format!("remount,{options}")])
            .arg(&self.0)
            .status()
            .unwrap();
        assert!(s.success(), "remount {options}");
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_stops_the_writes_naming_the_cause_and_a_rerun_with_space_completes() {
    let Some(disk) = Mount::tmpfs("full-disk", "600k") else {
        println!("skipped: this machine does not let the tests mount a tmpfs (needs root)");
        return;
    };
    let pipeline = input("good/tiny.toml");
    let a = temp_dir("full-disk-reference");
    assert!(run_states(&pipeline, &a).status.success());
    let out = disk.0.join("out");
    // 600 KiB holds about five of this bed's states, not the run's fifteen.
    let o = run_states(&pipeline, &out);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("No space left on device") && t.contains("the disk is full"),
        "{t}"
    );
    let chain = out.join(CHAIN);
    assert_eq!(
        leftovers(&chain),
        Vec::<PathBuf>::new(),
        "partial files removed"
    );
    let kept: Vec<PathBuf> = std::fs::read_dir(&chain)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "h5"))
        .collect();
    assert!(kept.len() >= 2, "some states were written: {kept:?}");
    for p in &kept {
        assert!(
            tangle::checkpoint::read_state(p).is_ok(),
            "{} reads back whole",
            p.display()
        );
    }

    // Read-only: refused at once, naming the folder's lock and the cause; nothing changes.
    disk.remount("ro");
    let o = run_states(&pipeline, &out);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.contains("tangle.lock") && t.contains("Read-only file system"),
        "{t}"
    );

    // With space again the same command completes what is missing, bit for bit.
    disk.remount("rw,size=64m");
    let o = run_states(&pipeline, &out);
    assert!(o.status.success(), "{}", text(&o));
    assert_same_files(&a, &out, CHAIN);
}
