//! Guarantee 2: SIGTERM (SLURM's time-limit warning, `scancel`) or Ctrl-C during a vibration
//! makes tangle save a checkpoint where it stands, mid-cycle included, and exit with code 3; the
//! rerun resumes from it and ends bit-identical to an uninterrupted run.

use crate::common::*;
use std::time::Duration;

#[test]
fn sigterm_saves_a_checkpoint_and_the_resumed_run_is_bit_identical() {
    let pipeline = input("good/tiny_long.toml");
    let a = temp_dir("term-a");
    let out = run(&pipeline, &a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let b = temp_dir("term-b");
    let child = tangle()
        .arg("run")
        .arg(&pipeline)
        .arg("--out")
        .arg(&b)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The vibration checkpoints after each cycle; stop it a fifth of a cycle after the first
    // one (mid-cycle, five cycles before its end). A fixed delay from the vibration's start
    // was outrun once the kernel got faster.
    let chain = b.join("theta090.0_seed1");
    wait_for_file(
        &chain.join("vibration_checkpoint.h5"),
        "vibration never checkpointed",
    );
    std::thread::sleep(Duration::from_millis(80));
    let pid = child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(3),
        "exit code 3 on SIGTERM\n{stdout}\n{stderr}"
    );
    let ck = chain.join("vibration_checkpoint.h5");
    assert!(ck.exists(), "a checkpoint is saved\n{stdout}");
    let saved = tangle::checkpoint::read_state(&ck).unwrap();
    let cycle = saved
        .series
        .iter()
        .find(|s| s.group == "vibration")
        .and_then(|s| s.column("cycle").map(|c| c.last().copied()))
        .flatten()
        .unwrap();
    println!(
        "stopped at cycle {cycle:.3} (t = {:.5} s)",
        saved.world.time
    );
    assert!(
        !chain.join("vibration_N000006.h5").exists(),
        "the stop came before the vibration ended"
    );
    assert!(
        !b.join("theta090.0_seed2/vibration_N000000.h5").exists(),
        "no new stage starts after the stop (seed 2's vibration comes next)"
    );

    let again = run(&pipeline, &b);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(
        String::from_utf8_lossy(&again.stdout).contains("vibration_checkpoint.h5"),
        "the rerun resumes from the checkpoint"
    );
    assert_same_files(&a, &b, "");
}
