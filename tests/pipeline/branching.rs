//! Guarantee 2: the pull at N = 1 started from the checkpoint of a vibration run to N = 2 equals
//! the pull from a vibration run that stopped at N = 1.

use crate::common::*;

#[test]
fn pull_from_a_branch_equals_pull_from_a_run_that_stopped_there() {
    let text = std::fs::read_to_string(input("good/tiny.toml")).unwrap();
    let dir = temp_dir("branch");
    let long = dir.join("long.toml");
    let short = dir.join("short.toml");
    std::fs::write(&long, text.replace("cycles = [0, 1, 2]", "cycles = [1, 2]")).unwrap();
    std::fs::write(&short, text.replace("cycles = [0, 1, 2]", "cycles = [1]")).unwrap();
    for (p, out) in [(&long, "out-long"), (&short, "out-short")] {
        let o = run(p, &dir.join(out));
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let file = "theta090.0_seed1/pull_N000001.h5";
    let a = dump(&dir.join("out-long").join(file));
    let b = dump(&dir.join("out-short").join(file));
    for (name, bits) in &a {
        if name == "@config" {
            continue; // the chains' configurations differ in their N lists only
        }
        assert!(
            bits == &b[name],
            "{name} differs between branch and direct run"
        );
    }
}

/// A pull needs only the vibration state at its N: `--only …/pull_N0` runs while the vibration
/// is still on its way to N = 6, and its pull equals that of an uninterrupted whole run.
#[test]
fn a_pull_starts_as_soon_as_its_vibration_state_is_stored() {
    let pipeline = input("good/tiny_long.toml");
    let (whole, parts) = (temp_dir("branch-whole"), temp_dir("branch-parts"));
    let o = run_states(&pipeline, &whole);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let only = |job: &str| {
        let mut c = tangle();
        c.args(["run"])
            .arg(&pipeline)
            .arg("--out")
            .arg(&parts)
            .args(["--only", job]);
        c
    };
    let o = only("theta090.0_seed1/pluviation").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut vibration = only("theta090.0_seed1/vibration")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let chain = parts.join("theta090.0_seed1");
    wait_for_file(
        &chain.join("vibration_N000000.h5"),
        "vibration never started",
    );
    // The vibration job has not completed (its N = 6 state is not there yet) ...
    assert!(!chain.join("vibration_N000006.h5").exists());
    // ... nor can it run twice: a second one is not ready (exit 4), and changes nothing.
    let o = only("theta090.0_seed1/vibration").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(tangle::pipeline::EXIT_NOT_READY),
        "{err}"
    );
    assert!(err.contains("is held by"), "{err}");
    // ... and the pull from N = 0 runs anyway.
    let o = only("theta090.0_seed1/pull_N0").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(vibration.wait().unwrap().success());
    let file = "theta090.0_seed1/pull_N000000.h5";
    let (a, b) = (dump(&whole.join(file)), dump(&parts.join(file)));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bits) in &a {
        assert!(bits == &b[name], "{name} differs from the whole run's");
    }
    // A pull whose state is not stored yet still waits for its vibration: exit 4, not ready
    // (a queue tries it again later), nothing computed.
    let o = only("theta090.0_seed2/pull_N6").output().unwrap();
    assert_eq!(o.status.code(), Some(tangle::pipeline::EXIT_NOT_READY));
    assert!(String::from_utf8_lossy(&o.stderr).contains("has not completed"));
}
