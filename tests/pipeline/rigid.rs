//! Stages choose their staple model: a flexible pluviation, a rigid vibration and a flexible
//! pull in one chain; rigid states are stored whole, and a vibration resumed from one is
//! bit-identical.

use crate::common::*;

#[test]
fn a_rigid_vibration_between_flexible_stages_stores_and_resumes_exactly() {
    let pipeline = input("good/tiny_rigid.toml");
    let a = temp_dir("rigid-a");
    let out = run(&pipeline, &a);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("vibration: staples made rigid"), "{stdout}");
    assert!(stdout.contains("pull: staples made flexible"), "{stdout}");

    let chain = a.join("theta090.0_seed1");
    let has_rigid = |name: &str| {
        hdf5::File::open(chain.join(name))
            .unwrap()
            .link_exists("rigid")
    };
    assert!(!has_rigid("pluviation.h5"));
    assert!(has_rigid("vibration_N000000.h5") && has_rigid("vibration_N000003.h5"));
    assert!(!has_rigid("pull_N000003.h5"));
    // The rigid step is the contact limit's fraction, larger than the flexible one.
    let dt = |name: &str| {
        tangle::checkpoint::read_state(&chain.join(name))
            .unwrap()
            .world
            .dt
    };
    let (flexible, rigid) = (dt("pluviation.h5"), dt("vibration_N000003.h5"));
    println!("dt: flexible {flexible:.3e} s, rigid {rigid:.3e} s");
    assert!(rigid > 4.0 * flexible, "{rigid} vs {flexible}");
    assert_eq!(dt("pull_N000003.h5"), flexible);

    // Delete the last vibration state and its pulls: the rerun starts from the stored rigid
    // state at N = 0 and reproduces everything bit for bit.
    let b = temp_dir("rigid-b");
    std::fs::create_dir_all(b.join("theta090.0_seed1")).unwrap();
    for f in ["pluviation.h5", "vibration_N000000.h5"] {
        std::fs::copy(chain.join(f), b.join("theta090.0_seed1").join(f)).unwrap();
    }
    let again = run(&pipeline, &b);
    let stdout = String::from_utf8_lossy(&again.stdout);
    assert!(again.status.success(), "{stdout}");
    assert!(stdout.contains("from cycle 0"), "{stdout}");
    assert!(assert_same_files(&a, &b, "theta090.0_seed1/") >= 4);

    // The rigid group is part of the documented schema, checked in h5py.
    let report = validate_schema(&a);
    assert!(report.contains(" 0 failed"), "{report}");
}
