//! The unconfined vibration as a pipeline job: its states are kept at the listed cycle counts,
//! carry their stage's record and follow the documented schema, and a run killed with SIGKILL
//! inside it resumes from its checkpoint bit-identical to an uninterrupted one.

use crate::common::*;
use crate::midway::{modified, run_until};

const CHAIN: &str = "theta090.0_seed1";

#[test]
fn an_unconfined_vibration_killed_inside_resumes_bit_identically() {
    let pipeline = input("good/tiny_unconfined.toml");
    let a = temp_dir("unconfined-a");
    let out = run_states(&pipeline, &a);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let chain = a.join(CHAIN);
    for k in [0, 2, 4] {
        let s =
            tangle::checkpoint::read_state(&chain.join(format!("unconfined_K{k:06}.h5"))).unwrap();
        assert_eq!(s.meta.cycles, k);
        assert!(
            s.world
                .boundaries
                .iter()
                .filter(|b| b.role == tangle::boundary::BoundaryRole::SideWall)
                .all(|b| !b.active),
            "K = {k}: the side walls are gone"
        );
        let rec = <tangle::stage::UnconfinedRecord as tangle::stage::Record>::from_state(&s.series);
        assert_eq!(rec.footprint_area.len(), 8 * k as usize, "K = {k}");
    }
    assert!(!chain.join("unconfined_checkpoint.h5").exists());

    // Killed as its first checkpoint appears. The tiny stage may end in the instant between
    // (a checkpoint every cycle of four), so the kill is tried again, in a fresh folder, until
    // it lands inside.
    let b = (0..5)
        .find_map(|attempt| {
            let b = temp_dir(&format!("unconfined-b{attempt}"));
            let ck = b.join(CHAIN).join("unconfined_checkpoint.h5");
            let mut child = run_until(&pipeline, &b, &ck, None)?;
            let _ = child.kill();
            child.wait().unwrap();
            let done = b.join(CHAIN).join("unconfined_K000004.h5").exists();
            println!(
                "try {attempt}: checkpoint {:?}, the stage's last state written: {done}",
                modified(&ck)
            );
            (ck.exists() && !done).then_some(b)
        })
        .expect("in 5 tries, a kill inside the unconfined vibration");
    let again = run_states(&pipeline, &b);
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert!(again.status.success(), "{stdout}");
    assert!(
        stdout.contains("unconfined vibration: from unconfined cycle"),
        "{stdout}"
    );
    assert!(assert_same_files(&a, &b, "") >= 6);
    let report = validate_schema(&a);
    assert!(report.contains(" 0 failed"), "{report}");

    // The reproduction report reads this run: the unconfined claim is judged (one seed, one
    // angle: the others are pending), its figure and the pull table are written.
    let md = a.join("report").join("reproduction.md");
    std::fs::create_dir_all(md.parent().unwrap()).unwrap();
    let source = format!("{}={}", pipeline.display(), a.display());
    let report = |source: &str| {
        let out = tangle()
            .arg("reproduce")
            .arg(source)
            .arg("--out")
            .arg(&md)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(
            out.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    let stdout = report(&source);
    assert!(stdout.contains("claim 1: pending"), "{stdout}");
    assert!(!stdout.contains("claim 9: pending"), "{stdout}");
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("## 9. Without side walls"), "{text}");
    assert!(text.contains(" 0 taken from the digests"), "{text}");
    let table = std::fs::read_to_string(a.join("report/reproduction/pulls.csv")).unwrap();
    assert_eq!(
        table.lines().count(),
        3,
        "a header and the pulls at N = 0 and 3:\n{table}"
    );
    assert!(a.join("report/reproduction/fig12_unconfined.png").is_file());
    // Fig. 9 is rendered from the pulls' end states (no u/L = 0.8 snapshot here) where the
    // Python at hand has vtk (`make test`'s does), and left out of the list where it has not.
    let vtk = std::env::var_os("TANGLE_PYTHON").is_some_and(|py| {
        std::process::Command::new(py)
            .args(["-c", "import vtk"])
            .status()
            .is_ok_and(|s| s.success())
    });
    for n in [0, 3] {
        let png = a.join(format!(
            "report/reproduction/fig9_force_chain_theta90_N{n}.png"
        ));
        let listed = text.contains(&format!(
            "force chain at the end of the pull, θ = 90°, N = {n}, seed 1"
        ));
        assert_eq!(
            (png.is_file(), listed),
            (vtk, vtk),
            "Fig. 9, N = {n}:\n{text}"
        );
    }

    // With the states gone (a fresh machine), the digests it wrote give the same report.
    let digest = a.join(format!(
        "report/reproduction/digests/tiny-unconfined/{CHAIN}.json"
    ));
    assert!(digest.is_file());
    // ⟨T⟩ at rest of each pull's bed (its u/L = 0 snapshot), kept apart from the pulls.
    let kept: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&digest).unwrap()).unwrap();
    let rests: Vec<u64> = kept["data"]["rests"]
        .as_array()
        .expect("rests in the digest")
        .iter()
        .map(|r| r["data"]["cycles"].as_u64().unwrap())
        .collect();
    assert_eq!(rests, vec![0, 3]);
    let verdicts = std::fs::read_to_string(a.join("report/reproduction/verdicts.csv")).unwrap();
    let gone = a.join("states-gone");
    std::fs::create_dir_all(&gone).unwrap();
    std::fs::rename(&chain, gone.join(CHAIN)).unwrap();
    let again = report(&source);
    assert_eq!(again, stdout);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("0 jobs measured on the states"), "{text}");
    assert_eq!(
        std::fs::read_to_string(a.join("report/reproduction/pulls.csv")).unwrap(),
        table
    );
    assert_eq!(
        std::fs::read_to_string(a.join("report/reproduction/verdicts.csv")).unwrap(),
        verdicts
    );

    // And a run told about the digests has nothing left to do on this fresh folder.
    let rerun = tangle()
        .args(["run"])
        .arg(&pipeline)
        .arg("--out")
        .arg(&a)
        .arg("--digests")
        .arg(a.join("report/reproduction/digests"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&rerun.stdout);
    assert!(rerun.status.success(), "{stdout}");
    assert!(
        stdout.contains("measured already (digests), left out"),
        "{stdout}"
    );
    assert!(stdout.contains("nothing to do"), "{stdout}");
    assert!(!chain.join("pluviation.h5").exists());
    // Nor has one job of it asked for alone (a lane of a hand-run grid, a SLURM task).
    let digests = a.join("report/reproduction/digests");
    let only = |job: &str| {
        let o = tangle()
            .args(["run"])
            .arg(&pipeline)
            .arg("--out")
            .arg(&a)
            .args(["--only", &format!("{CHAIN}/{job}")])
            .arg("--digests")
            .arg(&digests)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{job}: {stdout}");
        stdout
    };
    assert!(only("pull_N0").contains("measured already in the digests"));
    assert!(!chain.join("pluviation.h5").exists());

    // With the pull from N = 3 gone from the digests, that pull still needs the pluviation
    // and the vibration to N = 3: each runs when asked for alone, though the digests hold it.
    let mut d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&digest).unwrap()).unwrap();
    let pulls = d["data"]["pulls"].as_array_mut().unwrap();
    pulls.retain(|p| p["data"]["cycles"] != 3);
    assert_eq!(pulls.len(), 1, "the pull from N = 0 is left");
    std::fs::write(&digest, d.to_string()).unwrap();
    only("pluviation");
    assert!(
        chain.join("pluviation.h5").is_file(),
        "a needed pluviation runs"
    );
    only("vibration");
    assert!(chain.join("vibration_N000003.h5").is_file());
    only("pull_N3");
    assert!(chain.join("pull_N000003.h5").is_file());
    assert!(only("unconfined").contains("measured already in the digests"));
    assert!(!chain.join("unconfined_K000000.h5").exists());

    // A pipeline that does not exist is bad input.
    let bad = tangle()
        .arg("reproduce")
        .arg(a.join("nowhere.toml"))
        .output()
        .unwrap();
    assert_eq!(
        bad.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
