//! Guarantee 1: a run killed with SIGKILL at random points and resumed ends bit-identical to an
//! uninterrupted run; a second run after completion does nothing.

use crate::common::*;
use std::time::Duration;

#[test]
fn sigkilled_and_resumed_run_is_bit_identical() {
    let pipeline = input("good/tiny.toml");
    let a = temp_dir("resume-a");
    let t = std::time::Instant::now();
    let out = run(&pipeline, &a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let full = t.elapsed().as_secs_f64();

    let b = temp_dir("resume-b");
    // Kill points spread over the uninterrupted run time (deterministic pseudo-random fractions).
    let mut kills = 0;
    for frac in [0.23, 0.47, 0.71] {
        let mut child = tangle()
            .arg("run")
            .arg(&pipeline)
            .arg("--out")
            .arg(&b)
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_secs_f64(frac * full));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
    }
    let out = run(&pipeline, &b);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("uninterrupted run {full:.1} s; killed {kills} times");
    assert!(kills >= 2, "the kills must interrupt the run");

    assert_same_files(&a, &b, "");

    let again = run(&pipeline, &b);
    assert!(again.status.success());
    assert!(String::from_utf8_lossy(&again.stdout).contains("nothing to do"));
}
