//! Guarantee 5: a run that goes numerically wrong stops with the step, cause, staple and a
//! suggested time step, exits 1, leaves the failing state as `failure_<stage>.h5` for
//! diagnosis and writes no checkpoint.

use crate::common::*;

#[test]
fn an_unstable_time_step_stops_with_a_diagnosis_and_no_checkpoint() {
    let text = std::fs::read_to_string(input("good/tiny.toml")).unwrap();
    let dir = temp_dir("unstable");
    let p = dir.join("unstable.toml");
    // Three times the critical step: the bonds blow up within the first checks.
    let text = text.replace(
        "[pluviation]\n",
        "[model]\ntime_step_fraction = 3.0\n\n[pluviation]\n",
    );
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let o = run(&p, &out);
    let stderr = String::from_utf8_lossy(&o.stderr);
    println!("{stderr}");
    assert_eq!(o.status.code(), Some(1), "a failed job exits 1");
    for word in [
        "numerical failure at step",
        "staple",
        "try a time step of at most",
    ] {
        assert!(
            stderr.contains(word),
            "the message names `{word}`: {stderr}"
        );
    }
    let chain = out.join("theta090.0_seed1");
    assert!(
        chain.join("failure_pluviation.h5").exists(),
        "diagnostic state saved"
    );
    assert!(
        !chain.join("pluviation.h5").exists(),
        "no checkpoint of a failed stage"
    );
    let f = hdf5::File::open(chain.join("failure_pluviation.h5")).unwrap();
    let msg: hdf5::types::VarLenUnicode = f.attr("failure").unwrap().read_scalar().unwrap();
    assert!(
        msg.as_str().contains("numerical failure"),
        "{}",
        msg.as_str()
    );
}
