//! `tools/job_queue.sh`: lanes take jobs from the front, a failed job comes round again at
//! most three times, a stopped one goes back to the front and ends its lane. The tangle it
//! runs is a stand-in (the queue runs whatever binary lies beside it), so this checks the queue
//! alone; the jobs themselves are the pipeline's, tested elsewhere.

use std::path::Path;
use std::process::Command;

/// Runs one lane over `queue`, returns its exit code.
fn lane(queue: &Path, log: &Path) -> i32 {
    Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tools/job_queue.sh"))
        .arg(queue)
        .arg(log)
        .env("JOB_QUEUE_RETRY_S", "0")
        .status()
        .expect("bash runs")
        .code()
        .unwrap_or(-1)
}

#[test]
fn a_lane_runs_the_queue_in_order_retries_failures_and_stops_on_a_signal() {
    let dir = std::env::temp_dir().join(format!("tangle-queue-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The stand-in: records each job it is given; jobs named fail* fail, stop* are stopped
    // (exit 3, as tangle on SIGTERM).
    let fake = dir.join("tangle-queue");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\necho \"${{@: -1}}\" >> {}\ncase \"${{@: -1}}\" in fail*) exit 1;; stop*) exit 3;; esac\n",
            dir.join("ran").display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
    let queue = dir.join("queue.txt");
    let out = dir.join("out");
    let line = |job: &str| format!("pipelines/quick.toml {} {job}\n", out.display());
    std::fs::write(
        &queue,
        ["a/one", "fail_x", "a/two", "stop_y", "a/three"]
            .map(line)
            .concat(),
    )
    .unwrap();
    let log = dir.join("lane.log");
    let ran = || std::fs::read_to_string(dir.join("ran")).unwrap_or_default();

    // The stop ends the lane and puts its job back in front.
    assert_eq!(lane(&queue, &log), 3);
    assert_eq!(ran(), "a/one\nfail_x\na/two\nstop_y\n");
    let left = std::fs::read_to_string(&queue).unwrap();
    assert_eq!(left, ["stop_y", "a/three", "fail_x"].map(line).concat());

    // Once the stop is out of the way, the lane works to the end, the failure twice more.
    std::fs::write(&queue, left.replacen("stop_y", "a/four", 1)).unwrap();
    assert_eq!(lane(&queue, &log), 0);
    assert_eq!(
        ran(),
        "a/one\nfail_x\na/two\nstop_y\na/four\na/three\nfail_x\nfail_x\n"
    );
    assert_eq!(std::fs::read_to_string(&queue).unwrap(), "");
    let log = std::fs::read_to_string(&log).unwrap();
    assert!(log.contains("gave up on pipelines/quick.toml"), "{log}");
    assert!(log.contains("queue empty"), "{log}");
    let _ = std::fs::remove_dir_all(&dir);
}
