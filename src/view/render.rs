//! PNG snapshots through Python's VTK (`tools/render.py`, embedded in the binary so an
//! installed `tangle` needs no source tree): which interpreter, and running it.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The render script, as shipped in `tools/render.py`.
pub const RENDER_SCRIPT: &str = include_str!("../../tools/render.py");

/// The Python to use: `TANGLE_PYTHON`, else `./.venv/bin/python` (what `make pyenv` builds),
/// else `python3`.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("TANGLE_PYTHON") {
        return p.into();
    }
    let venv = Path::new(".venv/bin/python");
    if venv.exists() {
        return venv.to_path_buf();
    }
    "python3".into()
}

/// Why no snapshots were rendered.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No Python with `vtk` (not an error of the run: the states and sidecars are written).
    #[error(
        "no Python with vtk at `{0}` ({1}); run `make pyenv` or set TANGLE_PYTHON to a Python with vtk 9"
    )]
    Unavailable(String, String),
    /// The script failed.
    #[error("tools/render.py failed: {0}")]
    Failed(String),
}

/// Renders the key states of run folder `dir` into `out`; returns the PNGs written.
pub fn render_run(dir: &Path, out: &Path) -> Result<Vec<PathBuf>, RenderError> {
    let py = python();
    let probe = Command::new(&py).args(["-c", "import vtk"]).output();
    match probe {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            let msg = String::from_utf8_lossy(&o.stderr);
            let last = msg.lines().last().unwrap_or("import failed").to_string();
            return Err(RenderError::Unavailable(py.display().to_string(), last));
        }
        Err(e) => {
            return Err(RenderError::Unavailable(
                py.display().to_string(),
                e.to_string(),
            ));
        }
    }
    let o = Command::new(&py)
        .arg("-c")
        .arg(RENDER_SCRIPT)
        .arg(dir)
        .arg(out)
        .output()
        .map_err(|e| RenderError::Failed(e.to_string()))?;
    if !o.status.success() {
        return Err(RenderError::Failed(
            String::from_utf8_lossy(&o.stderr).into_owned(),
        ));
    }
    Ok(String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| l.ends_with(".png"))
        .map(PathBuf::from)
        .collect())
}
