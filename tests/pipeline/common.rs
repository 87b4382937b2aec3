//! Helpers: running the binary, temp folders, and bitwise dumps of HDF5 files.

use hdf5::types::VarLenUnicode;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `tangle` binary under test.
pub fn tangle() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tangle"))
}

/// A fresh, empty temporary folder named after the test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tangle-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Waits (up to a minute, else fails naming `what`) until `path` exists.
pub fn wait_for_file(path: &Path, what: &str) {
    let t = std::time::Instant::now();
    while !path.exists() {
        assert!(t.elapsed() < std::time::Duration::from_secs(60), "{what}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Path of a test input.
pub fn input(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/inputs")
        .join(rel)
}

/// The Python of `make test` (h5py in .venv); fails the test with instructions without it.
pub fn python() -> String {
    std::env::var("TANGLE_PYTHON").unwrap_or_else(|_| {
        panic!("TANGLE_PYTHON is not set: run the tests through `make test`, which installs h5py in .venv")
    })
}

/// Runs `data-schema/validate.py` on `dir` (every state file under it) and returns its report;
/// fails the test if any file does not match.
pub fn validate_schema(dir: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let v = Command::new(python())
        .arg(root.join("data-schema/validate.py"))
        .arg(dir)
        .output()
        .unwrap();
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&v.stdout),
        String::from_utf8_lossy(&v.stderr)
    );
    assert!(v.status.success(), "schema validation failed:\n{report}");
    report
}

/// Runs `tangle run PIPELINE --out OUT`.
pub fn run(pipeline: &Path, out: &Path) -> Output {
    tangle()
        .args(["run"])
        .arg(pipeline)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Runs `tangle run PIPELINE --out OUT` without rendering PNG snapshots (a Python without vtk
/// makes the run skip them, ~10 s a run): for tests about the states alone.
pub fn run_states(pipeline: &Path, out: &Path) -> Output {
    tangle()
        .args(["run"])
        .arg(pipeline)
        .arg("--out")
        .arg(out)
        .env("TANGLE_PYTHON", "/bin/false")
        .output()
        .unwrap()
}

/// What `tangle status PIPELINE --out OUT` prints.
pub fn status(pipeline: &Path, out: &Path) -> String {
    let o = tangle()
        .arg("status")
        .arg(pipeline)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Every `.h5` file under `dir`, relative path → content dump.
pub fn dump_dir(dir: &Path) -> BTreeMap<String, BTreeMap<String, Vec<u64>>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "h5") {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, dump(&p));
            }
        }
    }
    out
}

fn bits_of(ds: &hdf5::Dataset) -> Vec<u64> {
    if let Ok(v) = ds.read_raw::<f64>() {
        return v.iter().map(|x| x.to_bits()).collect();
    }
    if let Ok(v) = ds.read_raw::<u32>() {
        return v.iter().map(|&x| x as u64).collect();
    }
    if let Ok(v) = ds.read_raw::<u8>() {
        return v.iter().map(|&x| x as u64).collect();
    }
    if let Ok(v) = ds.read_raw::<VarLenUnicode>() {
        return v
            .iter()
            .flat_map(|s| s.as_str().bytes().map(|b| b as u64).collect::<Vec<_>>())
            .collect();
    }
    panic!("unreadable dataset {}", ds.name());
}

fn attr_bits(a: &hdf5::Attribute) -> Vec<u64> {
    if let Ok(s) = a.read_scalar::<VarLenUnicode>() {
        return s.as_str().bytes().map(|b| b as u64).collect();
    }
    if let Ok(x) = a.read_scalar::<f64>() {
        return vec![x.to_bits()];
    }
    if let Ok(x) = a.read_scalar::<u64>() {
        return vec![x];
    }
    if let Ok(x) = a.read_scalar::<u32>() {
        return vec![x as u64];
    }
    if let Ok(x) = a.read_scalar::<u8>() {
        return vec![x as u64];
    }
    panic!("unreadable attribute {}", a.name());
}

/// Every dataset and attribute of one file, bitwise.
pub fn dump(path: &Path) -> BTreeMap<String, Vec<u64>> {
    let f = hdf5::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut m = BTreeMap::new();
    for a in f.attr_names().unwrap() {
        m.insert(format!("@{a}"), attr_bits(&f.attr(&a).unwrap()));
    }
    for g in f.member_names().unwrap() {
        let group = f.group(&g).unwrap();
        for a in group.attr_names().unwrap() {
            m.insert(format!("{g}@{a}"), attr_bits(&group.attr(&a).unwrap()));
        }
        for d in group.member_names().unwrap() {
            m.insert(format!("{g}/{d}"), bits_of(&group.dataset(&d).unwrap()));
        }
    }
    m
}

/// Asserts that every `.h5` file of `a` whose relative path starts with `prefix` equals `b`'s,
/// dataset by dataset and bit for bit (with an empty prefix: also that both hold the same
/// files). Returns the number of files compared.
pub fn assert_same_files(a: &Path, b: &Path, prefix: &str) -> usize {
    let (da, db) = (dump_dir(a), dump_dir(b));
    if prefix.is_empty() {
        assert_eq!(
            da.keys().collect::<Vec<_>>(),
            db.keys().collect::<Vec<_>>(),
            "same files in {} and {}",
            a.display(),
            b.display()
        );
    }
    let mut n = 0;
    for (file, content) in da.iter().filter(|(f, _)| f.starts_with(prefix)) {
        let other = db
            .get(file)
            .unwrap_or_else(|| panic!("{file} missing from {}", b.display()));
        assert_eq!(
            content.keys().collect::<Vec<_>>(),
            other.keys().collect::<Vec<_>>(),
            "{file}: same datasets"
        );
        for (name, bits) in content {
            assert!(bits == &other[name], "{file}: {name} differs");
        }
        n += 1;
    }
    n
}
