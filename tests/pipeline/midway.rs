//! A pluviation or a pull stopped mid-way continues from its checkpoint: killed with SIGKILL at
//! several moments inside the stage, or stopped with SIGTERM (exit 3), the resumed run ends
//! bit-identical to an uninterrupted one.

use crate::common::*;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime};
use tangle::checkpoint::previous_checkpoint;

pub const CHAIN: &str = "theta090.0_seed1";

pub fn checkpoint(dir: &Path) -> std::path::PathBuf {
    dir.join(CHAIN).join("pull_N000000_checkpoint.h5")
}

fn pluviation_checkpoint(dir: &Path) -> std::path::PathBuf {
    dir.join(CHAIN).join("pluviation_checkpoint.h5")
}

pub fn modified(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// Starts `tangle run` on `pipeline` into `out` and waits until the pull writes a checkpoint
/// newer than `since`; returns the child, or None if the run ended first.
fn run_until_pull_checkpoint(
    pipeline: &Path,
    out: &Path,
    since: Option<SystemTime>,
) -> Option<std::process::Child> {
    run_until(pipeline, out, &checkpoint(out), since)
}

/// Starts `tangle run` and waits until `file` is written after `since`.
pub fn run_until(
    pipeline: &Path,
    out: &Path,
    file: &Path,
    since: Option<SystemTime>,
) -> Option<std::process::Child> {
    let mut child = tangle()
        .arg("run")
        .arg(pipeline)
        .arg("--out")
        .arg(out)
        .env("TANGLE_PYTHON", "/bin/false")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return None;
        }
        if modified(file).is_some_and(|m| since.is_none_or(|s| m > s)) {
            return Some(child);
        }
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "the pull never checkpointed"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

pub fn reference(name: &str) -> std::path::PathBuf {
    reference_of("good/tiny_pull.toml", name)
}

/// The uninterrupted run of `pipeline` into a fresh folder `name`.
fn reference_of(pipeline: &str, name: &str) -> std::path::PathBuf {
    let a = temp_dir(name);
    let out = run_states(&input(pipeline), &a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !checkpoint(&a).exists(),
        "a completed pull removes its checkpoint"
    );
    a
}

/// Kills `pipeline`'s pull with SIGKILL at several moments, resumes it, and checks every file
/// against an uninterrupted run; returns that run's folder.
fn killed_and_resumed(pipeline: &str, name: &str) -> std::path::PathBuf {
    let a = reference_of(pipeline, &format!("{name}-a"));
    let pipeline = input(pipeline);
    let b = temp_dir(&format!("{name}-b"));
    let mut kills = 0;
    let mut since = None;
    // Whether some run continued the pull from a checkpoint (the killed ones included).
    let mut continued = false;
    // Kill points after the pull's latest checkpoint (pseudo-random delays, s).
    for delay in [0.13, 0.41, 0.07, 0.29] {
        let Some(mut child) = run_until_pull_checkpoint(&pipeline, &b, since) else {
            break;
        };
        std::thread::sleep(Duration::from_secs_f64(delay));
        let finished = child.try_wait().unwrap().is_some();
        if !finished {
            child.kill().unwrap(); // SIGKILL
        }
        let out = child.wait_with_output().unwrap();
        continued |= String::from_utf8_lossy(&out.stdout).contains("from checkpoint at u/L");
        // The pull may end between the look and the kill, taking its checkpoints with it.
        let saved = tangle::checkpoint::read_meta(&checkpoint(&b))
            .or_else(|_| tangle::checkpoint::read_meta(&previous_checkpoint(&checkpoint(&b))));
        let saved = match saved {
            Ok(saved) if !finished => saved,
            _ => break,
        };
        kills += 1;
        since = modified(&checkpoint(&b));
        println!("killed; checkpoint at u/L = {:.3}", saved.extension_ratio);
    }
    assert!(kills >= 3, "the kills must land inside the pull ({kills})");
    let out = run_states(&pipeline, &b);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    continued |= stdout.contains("from checkpoint at u/L");
    assert!(continued, "a run continued the pull:\n{stdout}");
    assert_same_files(&a, &b, "");
    a
}

#[test]
fn a_pull_sigkilled_at_several_moments_resumes_bit_identical() {
    killed_and_resumed("good/tiny_pull.toml", "pull-kill");
}

#[test]
fn an_adaptive_pull_sigkilled_at_several_moments_resumes_bit_identical() {
    let a = killed_and_resumed("good/tiny_adaptive_pull.toml", "adaptive-kill");
    // The pull switched staples both ways, so the resumed runs crossed switches.
    let last = tangle::checkpoint::read_state(&a.join(CHAIN).join("pull_N000000_u0.400.h5"))
        .unwrap()
        .world;
    let ad = last
        .adaptive
        .expect("an adaptive pull stores its staples' state");
    println!(
        "{} switches to flexible, {} to rigid by u/L = 0.4",
        ad.to_flexible, ad.to_rigid
    );
    assert!(ad.to_flexible > 0 && ad.to_rigid > 0);
}

#[test]
fn sigterm_mid_pull_saves_a_checkpoint_exits_3_and_resumes_bit_identical() {
    let pipeline = input("good/tiny_pull.toml");
    let a = reference("pull-term-a");
    let b = temp_dir("pull-term-b");
    let child = run_until_pull_checkpoint(&pipeline, &b, None).expect("the pull started");
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(3),
        "exit 3 on SIGTERM\n{stdout}\n{stderr}"
    );
    assert!(
        stdout.contains("stop requested; checkpoint at u/L"),
        "{stdout}"
    );
    let saved = tangle::checkpoint::read_state(&checkpoint(&b)).unwrap();
    assert_eq!(saved.meta.stage, "pull_checkpoint");
    assert!(
        saved.meta.extension_ratio > 0.0 && saved.meta.extension_ratio < 0.5,
        "stopped inside the pull: u/L = {}",
        saved.meta.extension_ratio
    );
    assert!(!b.join(CHAIN).join("pull_N000000.h5").exists());

    let status = status(&pipeline, &b);
    assert!(status.contains("partial: checkpoint at u/L"), "{status}");

    let again = run_states(&pipeline, &b);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert_same_files(&a, &b, "");
}

#[test]
fn a_pluviation_sigkilled_at_several_moments_resumes_bit_identical() {
    let pipeline = input("good/tiny_pull.toml");
    let a = reference("pluviation-kill-a");
    assert!(
        !pluviation_checkpoint(&a).exists(),
        "a completed pluviation removes its checkpoint"
    );
    let b = temp_dir("pluviation-kill-b");
    let ck = pluviation_checkpoint(&b);
    let mut kills = 0;
    let mut since = None;
    for delay in [0.11, 0.37, 0.05] {
        let Some(mut child) = run_until(&pipeline, &b, &ck, since) else {
            break;
        };
        std::thread::sleep(Duration::from_secs_f64(delay));
        if child.try_wait().unwrap().is_none() && !b.join(CHAIN).join("pluviation.h5").exists() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        since = modified(&ck);
        let saved = tangle::checkpoint::read_state(&ck)
            .or_else(|_| tangle::checkpoint::read_state(&previous_checkpoint(&ck)))
            .unwrap();
        println!(
            "killed; pluviation checkpoint at t = {:.4} s",
            saved.world.time
        );
    }
    assert!(
        kills >= 2,
        "the kills must land inside the pluviation ({kills})"
    );
    let out = run_states(&pipeline, &b);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("pluviation: from its checkpoint"),
        "it continued:\n{stdout}"
    );
    assert_same_files(&a, &b, "");
}
