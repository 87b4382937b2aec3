//! Guarantee 3: every file of a small sweep opens in h5py and matches data-schema/, and the
//! shipped h5py example runs. Needs the Python of `make test` (TANGLE_PYTHON); without it the
//! test fails and says how to get it.

use crate::common::*;
use std::path::Path;

#[test]
fn every_file_matches_the_schema_in_h5py() {
    let python = python();
    let out = temp_dir("schema");
    let o = run(&input("good/tiny.toml"), &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let stdout = validate_schema(&out);
    println!("{stdout}");
    assert!(stdout.contains("passed, 0 failed"));
    let e = std::process::Command::new(&python)
        .arg(root.join("data-schema/examples/load_state.py"))
        .arg(out.join("theta090.0_seed1/pull_N000002.h5"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&e.stdout);
    println!("{text}");
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    assert!(text.contains("force curve") && text.contains("spheres in 3 staples"));

    // The run ends with the analysis: tables, analysis.h5 and figures, readable by h5py.
    let a = out.join("analysis");
    let summary = std::fs::read_to_string(a.join("summary.md")).unwrap();
    assert!(summary.contains("| θ (°) | N | peaks |"), "{summary}");
    assert!(
        summary.contains("| ⟨T⟩ half-U | ⟨T⟩ per-leg |"),
        "{summary}"
    );
    for f in [
        "strengths.csv",
        "fits.csv",
        "entanglement.csv",
        "rates.csv",
        "force_chains.csv",
        "force_chain_sizes.csv",
        "figures/force_extension_theta90.png",
        "figures/entanglement_vs_N.svg",
        "figures/rates_vs_uL.png",
    ] {
        assert!(a.join(f).exists(), "missing analysis output {f}");
    }
    let check = "import h5py,sys; f=h5py.File(sys.argv[1]); \
                 assert set(f) == {'strengths','fits','entanglement','rates','force_chains','force_chain_sizes'}, set(f); \
                 assert f['entanglement/mean_T'].attrs['units'] == '1'; \
                 assert f['entanglement/mean_T_per_leg'].attrs['units'] == '1'; \
                 assert len(f['force_chains/tension_N']) == 3 * 3 * 2; \
                 assert set(f['force_chains/at'].asstr()[...]) == {'max_force','snapshot'}; \
                 import numpy as np; r = f['entanglement/formed_rate'][...]; k = f['entanglement/kind'].asstr()[...]; \
                 assert np.isnan(r[0]) and np.isfinite(r[1:3]).all(), r; print('analysis.h5 ok')";
    let h = std::process::Command::new(&python)
        .args(["-c", check])
        .arg(a.join("analysis.h5"))
        .output()
        .unwrap();
    assert!(h.status.success(), "{}", String::from_utf8_lossy(&h.stderr));
}
