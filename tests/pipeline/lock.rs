//! One writer per output folder: a second `tangle run` on a folder in use exits 2 naming the
//! holder and writes nothing; a lock left by a process that is gone is taken over.

use crate::common::*;
use std::time::{Duration, Instant};

#[test]
fn a_second_run_on_a_folder_in_use_exits_2_naming_the_holder() {
    let pipeline = input("good/tiny_pull.toml");
    let out = temp_dir("lock-busy");
    let mut first = tangle()
        .arg("run")
        .arg(&pipeline)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = out.join("tangle.lock");
    let t = Instant::now();
    while !lock.exists() {
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "the first run never locked"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = run(&pipeline, &out);
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("pid {}", first.id())) && err.contains("tangle.lock"),
        "names the holder: {err}"
    );
    // A SLURM-style task on one job of the same folder is refused too.
    let task = tangle()
        .arg("run")
        .arg(&pipeline)
        .arg("--out")
        .arg(&out)
        .args(["--only", "theta090.0_seed1/pull_N0"])
        .output()
        .unwrap();
    assert_eq!(
        task.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&task.stderr)
    );
    first.kill().unwrap();
    first.wait().unwrap();
}

#[test]
fn a_stale_lock_is_taken_over_with_a_message() {
    let pipeline = input("good/tiny.toml");
    let out = temp_dir("lock-stale");
    let mut gone = std::process::Command::new("true").spawn().unwrap();
    let pid = gone.id();
    gone.wait().unwrap();
    let holder = tangle::pipeline::lock::Holder {
        pid,
        ..tangle::pipeline::lock::Holder::me()
    };
    std::fs::write(
        out.join("tangle.lock"),
        serde_json::to_string(&holder).unwrap(),
    )
    .unwrap();
    let o = run(&pipeline, &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("stale lock") && stdout.contains(&format!("pid {pid}")),
        "{stdout}"
    );
    assert!(!out.join("tangle.lock").exists(), "released at the end");
}
