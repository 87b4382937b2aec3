//! `tangle scene`: a scene file's stages in a row on one world — pluviation, vibration (when it
//! has cycles), pull — through the one chain driver, each record and end state as CSV.

use super::file::SceneFile;
use crate::World;
use crate::output::{write_csv, write_state_csv};
use crate::stage::chain::{ChainError, ChainSink, run_chain};
use crate::stage::{Series, Stage, StageContext};
use std::path::{Path, PathBuf};

/// Writes `<stage>.csv` and `state_<stage>.csv` as each stage completes, and the pull's
/// snapshots as `state_pull_u<u/L>.csv`.
struct CsvSink {
    out: PathBuf,
}

impl ChainSink for CsvSink {
    fn context(&mut self, stage: &dyn Stage) -> StageContext<'_> {
        let out = self.out.clone();
        let name = stage.name();
        StageContext::default()
            .with_messages(|m| println!("{m}"))
            .with_stops(Vec::new(), move |at, w, _| {
                write_state_csv(&out.join(format!("state_{name}_u{at:.3}.csv")), w)
                    .map_err(|e| e.to_string())
            })
    }

    fn finished(
        &mut self,
        stage: &dyn Stage,
        world: &World,
        record: &Series,
        wall_s: f64,
    ) -> Result<(), String> {
        let name = stage.name();
        let io = |e: std::io::Error| format!("{}: {e}", self.out.display());
        write_csv(&self.out.join(format!("{name}.csv")), &stage.csv(record)).map_err(io)?;
        write_state_csv(&self.out.join(format!("state_{name}.csv")), world).map_err(io)?;
        println!(
            "{name}: done at t = {:.4} s in {wall_s:.1} s wall: {}",
            world.time,
            stage.summary(record)
        );
        Ok(())
    }
}

/// Runs `scene`'s stages on `world` (built by its pluviation) with outputs in `out`. On a
/// numerical failure the failing state is saved as `failure_<stage>.csv` and named in the
/// error.
pub fn run_scene(scene: &SceneFile, world: &mut World, out: &Path) -> anyhow::Result<()> {
    let mut stages: Vec<&dyn Stage> = vec![&scene.pluviation];
    if scene.vibration.cycles > 0 {
        stages.push(&scene.vibration);
    }
    stages.push(&scene.pull);
    let mut sink = CsvSink {
        out: out.to_path_buf(),
    };
    match run_chain(world, &stages, &mut sink) {
        Ok(_) => Ok(()),
        Err(ChainError { stage, error }) => {
            let path = out.join(format!("failure_{stage}.csv"));
            let saved = match write_state_csv(&path, world) {
                Ok(()) => format!("the state it stopped in is in {}", path.display()),
                Err(e) => format!("the state it stopped in could not be saved: {e}"),
            };
            anyhow::bail!("{stage}: {error}; {saved}")
        }
    }
}
