//! Guarantee 4: bad input exits 2 with a clear message and leaves existing results untouched;
//! a damaged state is set aside (never deleted) and recomputed.

use crate::common::*;
use std::collections::BTreeMap;
use std::path::Path;

fn hashes(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for e in walk(dir) {
        m.insert(
            e.strip_prefix(dir).unwrap().display().to_string(),
            std::fs::read(&e).unwrap(),
        );
    }
    m
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            v.extend(walk(&p))
        } else {
            v.push(p)
        }
    }
    v
}

#[test]
fn bad_pipeline_files_exit_2_naming_the_problem() {
    for (file, expect) in [
        ("bad/malformed.toml", "TOML parse error"),
        ("bad/unknown_key.toml", "frequncy"),
        ("bad/negative_count.toml", "staples"),
        ("bad/theta_range.toml", "[0, 180]"),
        (
            "bad/stiff_modes_range.toml",
            "[pull] model parameter `bond_axial_shear_scale` = 2",
        ),
        (
            "bad/stiff_modes_rigid_pull.toml",
            "a rigid pull does not have",
        ),
        (
            "bad/bond_substeps_range.toml",
            "[pull] model parameter `bond_substeps` = 0",
        ),
        (
            "bad/bond_substeps_rigid_pull.toml",
            "a rigid pull does not have",
        ),
        (
            "bad/adaptive_single_rate.toml",
            "adaptive staples step multi-rate, but bond_substeps = 1",
        ),
        (
            "bad/mean_contacts_single_rate.toml",
            "[pull] mean_contacts acts on the multi-rate step only",
        ),
        (
            "bad/adaptive_thresholds.toml",
            "[pull] adaptive: rigid_below = 2",
        ),
        ("bad/adaptive_criterion.toml", "`load_change`"),
        ("bad/does_not_exist.toml", "cannot read"),
    ] {
        let out = temp_dir("bad-out");
        let o = run_states(&input(file), &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(
            err.contains(expect) && err.contains(file.rsplit('/').next().unwrap()),
            "{file}: {err}"
        );
    }
}

#[test]
fn truncated_or_foreign_state_files_are_set_aside_and_recomputed_bit_identical() {
    let pipeline = input("good/tiny.toml");
    let out = temp_dir("bad-state");
    assert!(run_states(&pipeline, &out).status.success());
    let chain = out.join("theta090.0_seed1");
    let reference = dump_dir(&out);

    // Truncated file: set aside (renamed, bytes intact), recomputed, nothing else touched.
    let victim = chain.join("vibration_N000001.h5");
    let bytes = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, &bytes[..bytes.len() / 2]).unwrap();
    let before = hashes(&out);
    let o = run_states(&pipeline, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("vibration_N000001.h5")
            && err.contains("set aside")
            && err.contains("runs again"),
        "{err}"
    );
    let after = hashes(&out);
    let aside = "theta090.0_seed1/vibration_N000001.h5.corrupt";
    assert_eq!(
        after[aside],
        before["theta090.0_seed1/vibration_N000001.h5"]
    );
    for (k, v) in &before {
        if !k.ends_with("vibration_N000001.h5")
            && !k.starts_with("analysis")
            && !k.contains(".view.")
            && !k.ends_with("xdmf")
            // The job clock logs every attempt, this rerun's too.
            && !k.ends_with("clock.csv")
        {
            assert!(after.get(k) == Some(v), "{k} was changed");
        }
    }
    assert_eq!(dump_dir(&out), reference, "recomputed bit for bit");

    // Wrong schema version: the same.
    let f = hdf5::File::open_rw(chain.join("pull_N000000.h5")).unwrap();
    f.attr("schema_version")
        .unwrap()
        .write_scalar(&99u32)
        .unwrap();
    drop(f);
    let o = run_states(&pipeline, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("schema_version 99") && err.contains("set aside"),
        "{err}"
    );
    assert!(chain.join("pull_N000000.h5.corrupt").exists());
    assert_eq!(dump_dir(&out), reference, "recomputed bit for bit");
}

#[test]
fn a_bench_skin_given_in_diameters_instead_of_metres_exits_2_before_any_work() {
    // 0.5 m would list every sphere pair of the bed and exhaust the memory.
    let speed = |skin: &str| {
        let args = [
            "bench",
            "speed",
            "--staples",
            "2",
            "--steps",
            "1",
            "--skin",
            skin,
        ];
        tangle().args(args).output().unwrap()
    };
    let o = speed("0.5");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--skin 0.5 m") && err.contains("metres"),
        "{err}"
    );
    let o = speed("2.25e-4");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_seed_study_without_a_value_to_compare_exits_2_before_any_work() {
    let o = tangle()
        .args(["bench", "seeds", "--knob", "stiffness", "--values", "1e8"])
        .args(["--pipeline", input("good/tiny.toml").to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--values"), "{err}");
}

#[test]
fn a_listing_whose_reader_stops_early_ends_quietly() {
    // As `tangle jobs | head -1` once head has gone: the reader (`true`) exits before tangle
    // starts writing, so its first line meets a closed pipe; tangle must end quietly, exit 0.
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg("set -o pipefail; { sleep 0.5; \"$0\" jobs \"$1\"; } | true")
        .arg(env!("CARGO_BIN_EXE_tangle"))
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/paper.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_pull_prints_its_figures_and_refuses_bad_options() {
    let o = tangle()
        .args([
            "bench",
            "pull",
            "--staples",
            "3",
            "--until",
            "0.001",
            "--threads",
            "1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let lines: Vec<&str> = text.lines().collect();
    let number = |line: &str, head: &str| -> f64 {
        assert!(line.starts_with(head), "{line}");
        line[head.len()..].trim().parse().unwrap()
    };
    // The paper's step: 0.25 of critical, ~6.8e-7 s, so ~1.1e7 steps per unit u/L at the
    // quasi-static speed in the paper's box (L = 50 mm, 7.0 mm/s).
    let steps = number(lines[lines.len() - 3], "steps per unit u/L:");
    assert!((steps / 1.05e7 - 1.0).abs() < 0.05, "{steps}");
    assert!(number(lines[lines.len() - 2], "wall s per unit u/L:") > 0.0);
    assert_eq!(
        number(lines[lines.len() - 1], "mean flexible staples:"),
        3.0
    );
    // Adaptive staples: the multi-rate step's steps (five sub-steps reach the contact cap) and
    // between none and all of the three staples flexible.
    let o = tangle()
        .args(["bench", "pull", "--staples", "3", "--until", "0.001"])
        .args(["--threads", "1", "--model", "adaptive"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    let lines: Vec<&str> = text.lines().collect();
    let adaptive_steps = number(lines[lines.len() - 3], "steps per unit u/L:");
    assert!(adaptive_steps < 0.25 * steps, "{adaptive_steps} vs {steps}");
    let flexible = number(lines[lines.len() - 1], "mean flexible staples:");
    assert!((0.0..=3.0).contains(&flexible), "{flexible}");
    assert!(
        text.contains("adaptive: deflection under load at the start"),
        "{text}"
    );
    assert!(text.contains("switches to flexible"), "{text}");
    for (args, expect) in [
        (vec!["--until", "0"], "--until = 0"),
        (vec!["--stiff-modes", "2"], "--stiff-modes = 2"),
        (
            vec!["--model", "rigid", "--stiff-modes", "0.5"],
            "a rigid pull",
        ),
        (vec!["--bond-substeps", "0"], "--bond-substeps = 0"),
        (
            vec!["--model", "rigid", "--bond-substeps", "4"],
            "a rigid pull",
        ),
        (vec!["--mean-contacts"], "the multi-rate step only"),
        (
            vec!["--model", "adaptive", "--bond-substeps", "1"],
            "--bond-substeps must be 2 or more",
        ),
        (
            vec!["--model", "adaptive", "--rigid-below", "0.9"],
            "rigid_below = 0.9",
        ),
        (vec!["--flexible-above", "2"], "add --model adaptive"),
        (vec!["--load-change"], "add --model adaptive"),
        (
            vec!["--state", "/nonexistent/bed.h5"],
            "/nonexistent/bed.h5",
        ),
    ] {
        let o = tangle()
            .args(["bench", "pull"])
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(expect),
            "{args:?}"
        );
    }
}
