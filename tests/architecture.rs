//! The shape of the source tree: no import cycles between files, no file past the length a
//! reader can hold in mind.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Longest source file allowed, lines.
const MAX_LINES: usize = 600;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Runs `tools/import_cycles.py` on the source tree `dir`: (exit code, stdout and stderr).
fn cycle_check(dir: &Path) -> (Option<i32>, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new("python3")
        .arg(root.join("tools/import_cycles.py"))
        .arg(dir)
        .output()
        .expect("python3 runs tools/import_cycles.py");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code(), report)
}

#[test]
fn no_source_file_imports_one_that_imports_it_back() {
    let (code, report) = cycle_check(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert_eq!(code, Some(0), "{report}");
    assert!(report.contains("no import cycles"), "{report}");
}

#[test]
fn no_source_file_is_longer_than_the_limit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    assert!(files.len() > 50, "found the sources");
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > MAX_LINES)
                .then(|| format!("{} ({n} lines)", f.strip_prefix(root).unwrap().display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_LINES} lines: {long:?}");
}

#[test]
fn the_cycle_check_finds_a_cycle_through_a_reexport() {
    let dir = std::env::temp_dir().join(format!("tangle-cycles-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("m")).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod m;\n").unwrap();
    std::fs::write(dir.join("a.rs"), "use crate::m::B;\npub struct A;\n").unwrap();
    std::fs::write(dir.join("m/mod.rs"), "pub mod b;\npub use b::B;\n").unwrap();
    std::fs::write(dir.join("m/b.rs"), "pub struct B(crate::a::A);\n").unwrap();
    let (code, report) = cycle_check(&dir);
    assert_eq!(code, Some(1), "{report}");
    assert!(
        report.contains("a.rs") && report.contains("m/b.rs"),
        "{report}"
    );
    assert!(
        !report.contains("m/mod.rs"),
        "a re-export is not a use: {report}"
    );

    // A parent using its child by a 2018-style path, the child naming the parent's item.
    std::fs::write(dir.join("a.rs"), "pub struct A;\n").unwrap();
    std::fs::write(dir.join("m/mod.rs"), "mod b;\nuse b::f;\npub struct S;\n").unwrap();
    std::fs::write(dir.join("m/b.rs"), "pub fn f() -> super::S { super::S }\n").unwrap();
    let (code, report) = cycle_check(&dir);
    assert_eq!(code, Some(1), "{report}");
    assert!(
        report.contains("m/mod.rs") && report.contains("m/b.rs"),
        "{report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
