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

/// The Python to render with, once it has shown that it can import vtk.
fn python_with_vtk() -> Result<PathBuf, RenderError> {
    let py = python();
    match Command::new(&py).args(["-c", "import vtk"]).output() {
        Ok(o) if o.status.success() => Ok(py),
        Ok(o) => {
            let msg = String::from_utf8_lossy(&o.stderr);
            let last = msg.lines().last().unwrap_or("import failed").to_string();
            Err(RenderError::Unavailable(py.display().to_string(), last))
        }
        Err(e) => Err(RenderError::Unavailable(
            py.display().to_string(),
            e.to_string(),
        )),
    }
}

/// Runs the render script with `args`; returns the PNGs it printed.
fn run_script(args: &[&std::ffi::OsStr]) -> Result<Vec<PathBuf>, RenderError> {
    let o = Command::new(python_with_vtk()?)
        .arg("-c")
        .arg(RENDER_SCRIPT)
        .args(args)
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

/// Renders the key states of run folder `dir` into `out`; returns the PNGs written.
pub fn render_run(dir: &Path, out: &Path) -> Result<Vec<PathBuf>, RenderError> {
    run_script(&[dir.as_os_str(), out.as_os_str()])
}

/// Renders the force chain of one state file (its view file and sidecar written beside it
/// first) to `out_png`, titled `title`.
pub fn render_force_chain(state: &Path, title: &str, out_png: &Path) -> anyhow::Result<()> {
    let (sidecar, _, _) = super::write_state_view(state, true)?;
    let args = [
        "--state".as_ref(),
        sidecar.as_os_str(),
        "--mode".as_ref(),
        "force_chain".as_ref(),
        "--title".as_ref(),
        title.as_ref(),
        out_png.as_os_str(),
    ];
    run_script(&args)?;
    Ok(())
}
