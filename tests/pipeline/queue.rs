//! `tools/job_queue.sh`: lanes take jobs from the front, a failed job comes round again at
//! most three times, a stopped one goes back to the front and ends its lane, one not ready yet
//! comes round second in line without counting a try, and one whose lane was killed goes back
//! to the front when a lane starts. The tangle it runs is a stand-in (the queue runs whatever
//! binary lies beside it), so this checks the queue alone; the jobs themselves are the
//! pipeline's, tested elsewhere.

use std::path::PathBuf;
use std::process::Command;

/// A queue in a folder of its own, run by a stand-in tangle that appends each job it is given
/// to `ran` and then runs `script` (bash, `$job` the job id, `$ran` that file).
struct Fixture {
    dir: PathBuf,
    queue: PathBuf,
    log: PathBuf,
}

impl Fixture {
    fn new(name: &str, script: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("tangle-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let fake = dir.join("tangle-queue");
        std::fs::write(
            &fake,
            format!(
                "#!/bin/bash\njob=\"${{@: -1}}\"\nran={}\necho \"$job\" >> \"$ran\"\n{script}\n",
                dir.join("ran").display()
            ),
        )
        .unwrap();
        Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
        let (queue, log) = (dir.join("queue.txt"), dir.join("lane.log"));
        Self { dir, queue, log }
    }

    /// The queue's line for `job`.
    fn line(&self, job: &str) -> String {
        format!(
            "pipelines/quick.toml {} {job}\n",
            self.dir.join("out").display()
        )
    }

    /// Writes the queue: `jobs` in order.
    fn write(&self, jobs: &[&str]) {
        let text: String = jobs.iter().map(|j| self.line(j)).collect();
        std::fs::write(&self.queue, text).unwrap();
    }

    /// The jobs left in the queue, in order.
    fn left(&self) -> String {
        std::fs::read_to_string(&self.queue).unwrap()
    }

    /// The jobs the stand-in was given, one a line.
    fn ran(&self) -> String {
        std::fs::read_to_string(self.dir.join("ran")).unwrap_or_default()
    }

    /// A lane over the queue, not yet waited for.
    fn lane_command(&self) -> Command {
        let mut c = Command::new("bash");
        c.arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tools/job_queue.sh"))
            .arg(&self.queue)
            .arg(&self.log)
            .env("JOB_QUEUE_RETRY_S", "0");
        c
    }

    /// Runs one lane over the queue to its end; returns its exit code.
    fn lane(&self) -> i32 {
        self.lane_command()
            .status()
            .expect("bash runs")
            .code()
            .unwrap_or(-1)
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn lines(jobs: &[&str]) -> String {
    jobs.iter().map(|j| format!("{j}\n")).collect()
}

#[test]
fn a_lane_runs_the_queue_in_order_retries_failures_and_stops_on_a_signal() {
    // Jobs named fail* fail, stop* are stopped (exit 3, as tangle on SIGTERM).
    let f = Fixture::new(
        "queue",
        "case \"$job\" in fail*) exit 1;; stop*) exit 3;; esac",
    );
    f.write(&["a/one", "fail_x", "a/two", "stop_y", "a/three"]);

    // The stop ends the lane and puts its job back in front.
    assert_eq!(f.lane(), 3);
    assert_eq!(f.ran(), lines(&["a/one", "fail_x", "a/two", "stop_y"]));
    let left = f.left();
    assert_eq!(
        left,
        ["stop_y", "a/three", "fail_x"].map(|j| f.line(j)).concat()
    );

    // Once the stop is out of the way, the lane works to the end, the failure twice more.
    std::fs::write(&f.queue, left.replacen("stop_y", "a/four", 1)).unwrap();
    assert_eq!(f.lane(), 0);
    assert_eq!(
        f.ran(),
        lines(&[
            "a/one", "fail_x", "a/two", "stop_y", "a/four", "a/three", "fail_x", "fail_x"
        ])
    );
    assert_eq!(f.left(), "");
    let log = std::fs::read_to_string(&f.log).unwrap();
    assert!(log.contains("gave up on pipelines/quick.toml"), "{log}");
    assert!(log.contains("queue empty"), "{log}");
}

#[test]
fn a_job_whose_lane_was_killed_goes_back_in_front_when_a_lane_starts() {
    // The stand-in hangs on its first job until the marker file exists.
    let f = Fixture::new("queue-kill", "[ -e \"$ran.marker\" ] || exec sleep 600");
    f.write(&["a/one", "a/two"]);
    let mut first = f.lane_command().spawn().expect("bash runs");
    let t0 = std::time::Instant::now();
    while f.ran().is_empty() {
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
    assert_eq!(f.left(), f.line("a/two"));

    std::fs::write(f.dir.join("ran.marker"), "").unwrap();
    assert_eq!(f.lane(), 0);
    assert_eq!(f.ran(), lines(&["a/one", "a/one", "a/two"]));
    assert_eq!(f.left(), "");
}

#[test]
fn a_job_that_is_not_ready_keeps_its_place_and_counts_no_try() {
    // wait* jobs are not ready (exit 4) their first 4 times.
    let f = Fixture::new(
        "queue-wait",
        "case \"$job\" in wait*) [ $(grep -c wait \"$ran\") -le 4 ] && exit 4;; esac\nexit 0",
    );
    f.write(&[
        "wait_x", "a/one", "a/two", "a/three", "a/four", "a/five", "a/six",
    ]);
    assert_eq!(f.lane(), 0);
    // Each time it comes round second in line; three failures would have dropped it.
    assert_eq!(
        f.ran(),
        lines(&[
            "wait_x", "a/one", "wait_x", "a/two", "wait_x", "a/three", "wait_x", "a/four",
            "wait_x", "a/five", "a/six"
        ])
    );
    assert_eq!(f.left(), "");
}

/// A lane given `asked` (`JOB@…`) and then `next`, the stand-in's `JOB` storing `stored` (in
/// chain `c`) after a moment and then running on for a minute (exit 3 on SIGTERM, as tangle):
/// the lane stops it once `stored` is there, counts it done and goes on. (`$4` in the stand-in
/// is the job's run folder.)
fn stopped_once_stored(name: &str, asked: &str, next: &str, stored: &str) {
    let job = asked.split('@').next().unwrap();
    let f = Fixture::new(
        name,
        &format!(
            "case \"$job\" in {job}) mkdir -p \"$4/c\"; sleep 0.5; \
             touch \"$4/c/{stored}\"; trap 'kill $s; exit 3' TERM; \
             sleep 60 & s=$!; wait;; esac"
        ),
    );
    f.write(&[asked, next]);
    let t0 = std::time::Instant::now();
    assert_eq!(f.lane(), 0, "{}", std::fs::read_to_string(&f.log).unwrap());
    assert!(t0.elapsed().as_secs() < 30, "{job} was not stopped");
    assert_eq!(f.ran(), lines(&[job, next]));
    assert_eq!(f.left(), "");
    assert!(!f.dir.join("queue.txt.tries").exists(), "no try counted");
}

#[test]
fn a_vibration_asked_for_up_to_n_is_stopped_once_that_state_is_stored_and_counts_as_done() {
    stopped_once_stored(
        "queue-upto",
        "c/vibration@10",
        "c/pull_N10",
        "vibration_N000010.h5",
    );
}

#[test]
fn a_pull_asked_for_at_rest_is_stopped_once_its_first_snapshot_is_stored() {
    stopped_once_stored(
        "queue-rest",
        "c/pull_N100@rest",
        "c/pull_N0",
        "pull_N000100_u0.000.h5",
    );
}

#[test]
fn beds_and_vibrations_up_to_n_run_whatever_the_digests_hold() {
    // The stand-in notes the jobs it was given the digests for.
    let f = Fixture::new(
        "queue-digests",
        "[[ \" $* \" == *\" --digests \"* ]] && echo \"$job\" >> \"$ran.digests\"; \
         case \"$job\" in */vibration) mkdir -p \"$4/c\"; touch \"$4/c/vibration_N000010.h5\";; esac",
    );
    f.write(&["c/pluviation", "c/vibration@10", "c/pull_N10"]);
    let digests = f.dir.join("digests");
    std::fs::create_dir_all(&digests).unwrap();
    let rc = f
        .lane_command()
        .env("JOB_QUEUE_DIGESTS", &digests)
        .status()
        .unwrap()
        .code();
    assert_eq!(rc, Some(0), "{}", std::fs::read_to_string(&f.log).unwrap());
    assert_eq!(
        f.ran(),
        lines(&["c/pluviation", "c/vibration", "c/pull_N10"])
    );
    let with = std::fs::read_to_string(f.dir.join("ran.digests")).unwrap();
    assert_eq!(with, lines(&["c/pull_N10"]));
}
