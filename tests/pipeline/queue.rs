//! `tools/job_queue.sh`: lanes take jobs from the front, a failed job comes round again at
//! most three times, a stopped one goes back to the front and ends its lane, one not ready
//! yet comes round second in line without counting a try, and one whose lane was killed goes
//! back to the front when a lane starts. The tangle it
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

#[test]
fn a_job_whose_lane_was_killed_goes_back_in_front_when_a_lane_starts() {
    let dir = std::env::temp_dir().join(format!("tangle-queue-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The stand-in hangs on its first job until the marker file exists.
    let marker = dir.join("marker");
    let fake = dir.join("tangle-queue");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\necho \"${{@: -1}}\" >> {}\n[ -e {} ] || exec sleep 600\n",
            dir.join("ran").display(),
            marker.display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
    let queue = dir.join("queue.txt");
    let out = dir.join("out");
    let line = |job: &str| format!("pipelines/quick.toml {} {job}\n", out.display());
    std::fs::write(&queue, ["a/one", "a/two"].map(line).concat()).unwrap();
    let log = dir.join("lane.log");
    let ran = || std::fs::read_to_string(dir.join("ran")).unwrap_or_default();

    let mut first = Command::new("bash")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tools/job_queue.sh"))
        .arg(&queue)
        .arg(&log)
        .spawn()
        .expect("bash runs");
    let t0 = std::time::Instant::now();
    while ran().is_empty() {
        assert!(
            t0.elapsed().as_secs() < 60,
            "the lane never started its job"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // As at a session's end: the lane and its job die without a word.
    Command::new("pkill")
        .args(["-KILL", "-P", &first.id().to_string()])
        .status()
        .unwrap();
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(std::fs::read_to_string(&queue).unwrap(), line("a/two"));

    std::fs::write(&marker, "").unwrap();
    assert_eq!(lane(&queue, &log), 0);
    assert_eq!(ran(), "a/one\na/one\na/two\n");
    assert_eq!(std::fs::read_to_string(&queue).unwrap(), "");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_job_that_is_not_ready_keeps_its_place_and_counts_no_try() {
    let dir = std::env::temp_dir().join(format!("tangle-queue-wait-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The stand-in: wait* jobs are not ready (exit 4) their first 4 times.
    let fake = dir.join("tangle-queue");
    let ran = dir.join("ran");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/bash\necho \"${{@: -1}}\" >> {r}\ncase \"${{@: -1}}\" in wait*) [ $(grep -c wait {r}) -le 4 ] && exit 4;; esac\nexit 0\n",
            r = ran.display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
    let queue = dir.join("queue.txt");
    let out = dir.join("out");
    let line = |job: &str| format!("pipelines/quick.toml {} {job}\n", out.display());
    std::fs::write(
        &queue,
        [
            "wait_x", "a/one", "a/two", "a/three", "a/four", "a/five", "a/six",
        ]
        .map(line)
        .concat(),
    )
    .unwrap();
    assert_eq!(lane(&queue, &dir.join("lane.log")), 0);
    // Each time it comes round second in line; three failures would have dropped it.
    assert_eq!(
        std::fs::read_to_string(&ran).unwrap(),
        "wait_x\na/one\nwait_x\na/two\nwait_x\na/three\nwait_x\na/four\nwait_x\na/five\na/six\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
