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
