//! The pipeline through a real SLURM (`tests/slurm/cluster.sh`, started by `make test`): results
//! bit-identical to a local run; a failed task cancels only its own descendants; a SIGTERM'd
//! vibration or pull task checkpoints mid-way, requeues itself, resumes and still ends
//! bit-identical.
//!
//! Runs when `SLURM_CONF` points at a live cluster; otherwise says it was skipped, unless
//! `TANGLE_REQUIRE_SLURM=1` (set by `make test`), where a missing cluster is a failure.

use crate::common::{assert_same_files, input, run, tangle, temp_dir};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// One slurmd per machine: the tests that use it take turns.
static CLUSTER: Mutex<()> = Mutex::new(());

fn cluster_available(test: &str) -> bool {
    let up = std::env::var_os("SLURM_CONF").is_some()
        && Command::new("sinfo")
            .args(["-h", "-o", "%T"])
            .output()
            .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !up {
        if std::env::var("TANGLE_REQUIRE_SLURM").is_ok_and(|v| v == "1") {
            panic!(
                "{test}: TANGLE_REQUIRE_SLURM=1 but no SLURM cluster answers (SLURM_CONF = {:?}); start one with tests/slurm/cluster.sh start DIR",
                std::env::var_os("SLURM_CONF")
            );
        }
        println!("{test}: skipped: no SLURM cluster (set SLURM_CONF; `make test` starts one)");
    }
    up
}

/// The local run every SLURM run is compared with (computed once).
fn local_reference() -> &'static PathBuf {
    static REF: OnceLock<PathBuf> = OnceLock::new();
    REF.get_or_init(|| {
        let a = temp_dir("slurm-local");
        let out = run(&input("good/tiny_long.toml"), &a);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        a
    })
}

/// `tangle slurm --submit` of `tiny_long` into `out`; returns (stage, job id) in submission order.
fn submit(out: &Path, name: &str) -> Vec<(String, String)> {
    submit_pipeline("good/tiny_long.toml", out, name)
}

/// `tangle slurm --submit` of the test input `pipeline` into `out`.
fn submit_pipeline(pipeline: &str, out: &Path, name: &str) -> Vec<(String, String)> {
    let o = tangle()
        .arg("slurm")
        .arg(input(pipeline))
        .arg("--out")
        .arg(out)
        .args(["--cpus-per-task", "1", "--name", name, "--submit"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "tangle slurm --submit: {}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read_to_string(out.join("slurm/jobids.txt"))
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f[0].to_string(), f[2].to_string())
        })
        .collect()
}

/// `squeue` states of every task of `ids`: "7_0" → "COMPLETED".
fn states(ids: &[(String, String)]) -> BTreeMap<String, (String, String)> {
    let list: Vec<&str> = ids.iter().map(|(_, id)| id.as_str()).collect();
    let o = Command::new("squeue")
        .args(["-h", "-t", "all", "-j", &list.join(","), "-o", "%i %T %r"])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() >= 3).then(|| (f[0].to_string(), (f[1].to_string(), f[2].to_string())))
        })
        .collect()
}

/// Waits until no task is pending or running (a requeued task waits out the test cluster's
/// 15 s credential lifetime first).
fn wait_all(ids: &[(String, String)], timeout: Duration) -> BTreeMap<String, String> {
    let t = Instant::now();
    loop {
        let s = states(ids);
        let active: Vec<_> = s
            .iter()
            .filter(|(_, (st, _))| {
                !matches!(
                    st.as_str(),
                    "COMPLETED" | "FAILED" | "CANCELLED" | "TIMEOUT" | "OUT_OF_MEMORY"
                )
            })
            .collect();
        if !s.is_empty() && active.is_empty() {
            return s.into_iter().map(|(k, v)| (k, v.0)).collect();
        }
        assert!(
            t.elapsed() < timeout,
            "SLURM jobs still active after {timeout:?}: {active:?}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

fn job(ids: &[(String, String)], stage: &str) -> String {
    ids.iter().find(|(s, _)| s == stage).unwrap().1.clone()
}

#[test]
fn slurm_run_is_bit_identical_to_a_local_run() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_available("slurm_run_is_bit_identical_to_a_local_run") {
        return;
    }
    let a = local_reference();
    let b = temp_dir("slurm-run");
    let t = Instant::now();
    let ids = submit(&b, "tangle-test-run");
    let s = wait_all(&ids, Duration::from_secs(600));
    println!(
        "SLURM run: {} tasks in {:.1} s",
        s.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(s.values().all(|st| st == "COMPLETED"), "{s:?}");
    assert_eq!(s.len(), 2 * 4 + 1, "two tasks per stage and the analysis");
    let n = assert_same_files(a, &b, "");
    assert!(n >= 2 * 4, "compared {n} files");
}

#[test]
fn a_failed_task_cancels_only_its_own_descendants() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_available("a_failed_task_cancels_only_its_own_descendants") {
        return;
    }
    let a = local_reference();
    let c = temp_dir("slurm-fail");
    // A folder where seed 2's pluviation state belongs: its task fails (bad input, exit 2).
    std::fs::create_dir_all(c.join("theta090.0_seed2/pluviation.h5")).unwrap();
    let ids = submit(&c, "tangle-test-fail");
    let s = wait_all(&ids, Duration::from_secs(600));
    println!("states with seed 2's pluviation failing: {s:?}");
    for (stage, id) in &ids {
        if stage == "analysis" {
            assert_eq!(s[id], "COMPLETED", "the analysis runs on what completed");
            continue;
        }
        let (seed1, seed2) = (&s[&format!("{id}_0")], &s[&format!("{id}_1")]);
        assert_eq!(seed1, "COMPLETED", "{stage}: seed 1 is untouched");
        let want = if stage == "pluviation" {
            "FAILED"
        } else {
            "CANCELLED"
        };
        assert_eq!(seed2, want, "{stage}: seed 2");
    }
    assert!(!c.join("theta090.0_seed2/vibration_N000000.h5").exists());
    let n = assert_same_files(a, &c, "theta090.0_seed1");
    assert!(n >= 4, "seed 1 compared {n} files");
    assert!(job(&ids, "vibration").parse::<u64>().is_ok());
}

/// Once `file` exists (and `after` more), SIGTERMs task 0 of `stage`'s array (as SLURM's
/// time-limit warning does), waits for every task to complete and returns that task's log,
/// after checking that it saved a checkpoint, requeued and ran again.
fn term_task_and_wait(
    d: &Path,
    ids: &[(String, String)],
    stage: &str,
    file: &Path,
    after: Duration,
) -> String {
    let id = job(ids, stage);
    let t = Instant::now();
    while !file.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "{} never appeared",
            file.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(after);
    let task = format!("{id}_0");
    assert!(
        Command::new("scancel")
            .args(["-s", "TERM", "-b", &task])
            .status()
            .unwrap()
            .success()
    );
    let s = wait_all(ids, Duration::from_secs(600));
    assert!(s.values().all(|st| st == "COMPLETED"), "{s:?}");
    let log_path = d.join(format!("slurm/logs/{stage}-{id}_0.out"));
    let log = std::fs::read_to_string(&log_path).unwrap();
    println!("{}:\n{log}", log_path.display());
    assert!(log.contains("checkpoint saved; requeueing"), "{log}");
    assert!(log.contains("restart 1"), "the task ran again: {log}");
    log
}

#[test]
fn sigtermed_vibration_task_requeues_resumes_and_stays_bit_identical() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_available("sigtermed_vibration_task_requeues_resumes_and_stays_bit_identical") {
        return;
    }
    let a = local_reference();
    let d = temp_dir("slurm-term");
    let ids = submit(&d, "tangle-test-term");
    // Mid-cycle, after the first of the vibration's per-cycle checkpoints.
    let first = d.join("theta090.0_seed1/vibration_checkpoint.h5");
    let log = term_task_and_wait(&d, &ids, "vibration", &first, Duration::from_millis(80));
    assert!(
        log.contains("vibration_checkpoint.h5) to 6"),
        "the requeued task resumed from the checkpoint: {log}"
    );
    assert_same_files(a, &d, "");
}

#[test]
fn sigtermed_pull_task_requeues_and_continues_the_pull_bit_identical() {
    let _one = CLUSTER.lock().unwrap_or_else(|e| e.into_inner());
    if !cluster_available("sigtermed_pull_task_requeues_and_continues_the_pull_bit_identical") {
        return;
    }
    let a = temp_dir("slurm-pull-local");
    let out = run(&input("good/tiny_pull.toml"), &a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let d = temp_dir("slurm-pull-term");
    let ids = submit_pipeline("good/tiny_pull.toml", &d, "tangle-test-pull");
    let ck = d.join("theta090.0_seed1/pull_N000000_checkpoint.h5");
    let log = term_task_and_wait(&d, &ids, "pull_N0", &ck, Duration::from_millis(300));
    assert!(log.contains("stop requested; checkpoint at u/L"), "{log}");
    assert!(
        log.contains("pull from N = 0, from checkpoint at u/L"),
        "the requeued task continued the pull: {log}"
    );
    assert_same_files(&a, &d, "");
}
