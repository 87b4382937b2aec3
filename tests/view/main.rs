//! Viewer files of a small sweep: XDMF sidecars beside every state, read back through VTK's
//! XDMF reader and compared with h5py (`check_views.py`); PNG snapshots rendered headless; OVITO
//! text exports. Needs the Python of `make test` (TANGLE_PYTHON, with h5py and vtk); without it
//! the test fails and says how to get it.

#[path = "../pipeline/common.rs"]
#[allow(dead_code)]
mod common;

use common::{input, run, tangle, temp_dir};
use std::path::Path;

fn python() -> String {
    std::env::var("TANGLE_PYTHON").unwrap_or_else(|_| {
        panic!("TANGLE_PYTHON is not set: run the tests through `make test`, which installs h5py and vtk in .venv")
    })
}

#[test]
fn sidecars_read_back_through_vtk_equal_h5py_and_snapshots_render() {
    let py = python();
    let out = temp_dir("view");
    let o = run(&input("good/tiny.toml"), &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        !stderr.contains("snapshots skipped"),
        "the run must render its snapshots: {stderr}"
    );
    let chain = out.join("theta090.0_seed1");
    for e in std::fs::read_dir(&chain).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".h5") && !name.ends_with(".view.h5") {
            assert!(p.with_extension("xdmf").exists(), "{name} has no sidecar");
            assert!(
                p.with_extension("view.h5").exists(),
                "{name} has no view file"
            );
        }
    }
    assert!(chain.join("history.xdmf").exists());
    assert!(chain.join("pull_N000002_history.xdmf").exists());
    let snaps = out.join("analysis/figures/snapshots");
    for f in [
        "theta090.0_seed1_pluviation.png",
        "theta090.0_seed1_vibration_N000002.png",
        "theta090.0_seed1_pull_N000002_u0.050.png",
        "theta090.0_seed1_pull_N000002_force_chain.png",
    ] {
        assert!(snaps.join(f).exists(), "missing snapshot {f}\n{stdout}");
    }

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/view/check_views.py");
    let c = std::process::Command::new(&py)
        .arg(&script)
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&c.stdout);
    println!("{text}{}", String::from_utf8_lossy(&c.stderr));
    assert!(c.status.success(), "viewer check failed");
    assert!(text.contains("0 failures") && text.contains("arrays equal to h5py"));
}

#[test]
fn exports_carry_every_sphere_with_staple_and_analysis_columns() {
    let out = temp_dir("export");
    let o = run(&input("good/tiny.toml"), &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (format, ext) in [("lammps-dump", "dump"), ("extxyz", "extxyz")] {
        let e = tangle()
            .args(["export"])
            .arg(&out)
            .args(["--format", format])
            .output()
            .unwrap();
        assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
        let file = out
            .join("export")
            .join(ext)
            .join(format!("theta090.0_seed1_pull_N000002.{ext}"));
        let text = std::fs::read_to_string(&file).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        // 3 staples of 54 spheres.
        let (header, columns) = match format {
            "lammps-dump" => {
                assert_eq!(lines[5], "162");
                assert!(lines[10].starts_with("ITEM: ATOMS id mol type x y z radius"));
                (11, 13)
            }
            _ => {
                assert_eq!(lines[0], "162");
                assert!(
                    lines[1].contains("Properties=species:S:1:pos:R:3:radius:R:1:molecule:I:1")
                );
                (2, 12)
            }
        };
        assert_eq!(lines.len(), header + 162, "{format}: one line per sphere");
        let mol: Vec<u32> = lines[header..]
            .iter()
            .map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                assert_eq!(f.len(), columns, "{format}: {l}");
                f[if format == "extxyz" { 5 } else { 1 }].parse().unwrap()
            })
            .collect();
        assert_eq!(mol[0], 1);
        assert_eq!(mol[161], 3, "{format}: staple ids 1..3");
    }
}
