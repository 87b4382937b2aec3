//! Seeing a run: ParaView-ready XDMF sidecars beside every state, OVITO-readable text exports.
//!
//! For each state `<chain>/<state>.h5` of a run folder, [`write_run_views`] writes
//! `<state>.view.h5` (per-sphere analysis fields, boundary geometry) and `<state>.xdmf`, plus per
//! chain the temporal collections `history.xdmf` (pluviation and vibration states, time = cycles
//! N) and `pull_N<N>_history.xdmf` (that pull's snapshots and end state, time = u/L).

pub mod export;
pub mod fields;
pub mod render;
pub mod xdmf;

use crate::checkpoint::read_state;
use crate::pipeline::job::chain_dirs;
use fields::{BoundaryGeometry, StapleFields, view_path, write_view};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use xdmf::{StateGrid, state_document, temporal_document};

/// The final states of a chain folder (not the view files, not the transient checkpoint), sorted.
pub fn state_files(chain: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(chain)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned());
            p.is_file() && crate::pipeline::job::is_state_file(&n)
        })
        .collect();
    v.sort();
    Ok(v)
}

fn name_of(p: &Path) -> String {
    p.file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned())
}

/// Writes the view file and XDMF sidecar of one state file; returns the sidecar, its grid and
/// the state's metadata.
pub fn write_state_view(
    state: &Path,
    reciprocal: bool,
) -> anyhow::Result<(PathBuf, StateGrid, crate::checkpoint::StateMeta)> {
    let s = read_state(state)?;
    let fields = StapleFields::compute(&s.world, reciprocal);
    let geometry = BoundaryGeometry::of(&s.world);
    let view = view_path(state);
    write_view(&view, &s.world, &fields, &geometry)
        .map_err(|e| anyhow::anyhow!("{}: {e}", view.display()))?;
    let grid = StateGrid {
        name: name_of(state).trim_end_matches(".h5").to_string(),
        state_file: name_of(state),
        view_file: name_of(&view),
        spheres: s.world.particles.len(),
        walls: geometry.walls(),
        rods: geometry.rods(),
    };
    let sidecar = state.with_extension("xdmf");
    std::fs::write(&sidecar, state_document(&grid))?;
    Ok((sidecar, grid, s.meta))
}

/// Writes every state's view file and sidecar and each chain's temporal collections; returns
/// the sidecars written.
pub fn write_run_views(dir: &Path, reciprocal: bool) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for chain in chain_dirs(dir)? {
        let mut history: Vec<(f64, StateGrid)> = Vec::new();
        let mut pulls: BTreeMap<u64, Vec<(f64, StateGrid)>> = BTreeMap::new();
        for state in state_files(&chain)? {
            let (sidecar, grid, meta) = write_state_view(&state, reciprocal)?;
            written.push(sidecar);
            match meta.stage.as_str() {
                "pluviation" => history.push((0.0, grid)),
                "vibration" => history.push((meta.cycles as f64, grid)),
                "pull" | "pull_snapshot" => pulls
                    .entry(meta.cycles)
                    .or_default()
                    .push((meta.extension_ratio, grid)),
                _ => {}
            }
        }
        // Pluviation and the N = 0 state share time 0: keep the vibration one.
        if history
            .iter()
            .any(|(t, g)| *t == 0.0 && g.name != "pluviation")
        {
            history.retain(|(_, g)| g.name != "pluviation");
        }
        history.sort_by(|a, b| a.0.total_cmp(&b.0));
        if !history.is_empty() {
            let p = chain.join("history.xdmf");
            std::fs::write(&p, temporal_document("history", &history))?;
            written.push(p);
        }
        for (n, mut states) in pulls {
            states.sort_by(|a, b| a.0.total_cmp(&b.0));
            states.dedup_by(|later, earlier| later.0 == earlier.0);
            // `pull_N<N>.xdmf` is the end state's own sidecar: the collection is named apart.
            let p = chain.join(format!("pull_N{n:06}_history.xdmf"));
            std::fs::write(&p, temporal_document(&format!("pull N = {n}"), &states))?;
            written.push(p);
        }
    }
    Ok(written)
}

/// Writes every state of a run folder in `format` under `out`, one file per state
/// (`<chain>_<state>.<ext>`); returns the files.
pub fn export_run(
    dir: &Path,
    out: &Path,
    format: export::Format,
    reciprocal: bool,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out)?;
    let mut files = Vec::new();
    for chain in chain_dirs(dir)? {
        for state in state_files(&chain)? {
            let s = read_state(&state)?;
            let fields = StapleFields::compute(&s.world, reciprocal);
            let stem = name_of(&state).trim_end_matches(".h5").to_string();
            let p = out.join(format!("{}_{stem}.{}", name_of(&chain), format.extension()));
            std::fs::write(&p, export::export_state(&s.world, &fields, format))?;
            files.push(p);
        }
    }
    Ok(files)
}
