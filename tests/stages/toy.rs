//! A new stage joins the protocol as one file and one line: a toy "rest" stage (the bed left
//! alone for a while, its kinetic energy recorded) declared here, put between the settled bed and
//! the pull by one line in the chain's list, its record stored in the state file and read back
//! through the same declaration.

use crate::bed;
use tangle::checkpoint::{StateMeta, read_state, write_state};
use tangle::rigid::StapleModel;
use tangle::stage::chain::{ChainSink, run_chain};
use tangle::stage::record::{Column, Record, Series, column};
use tangle::stage::{Pull, Settling, Stage, StageContext, StageError};
use tangle::{Stepper, World};

// ---- the stage file: parameters, record, and the Stage implementation ----

/// Leaves the bed alone for `duration` seconds.
struct Rest {
    duration: f64,
    samples: u32,
}

/// What the rest records.
#[derive(Debug, Default, PartialEq)]
struct RestRecord {
    time: Vec<f64>,
    kinetic: Vec<f64>,
    steps: u64,
}

impl Record for RestRecord {
    const GROUP: &'static str = "rest";
    const COLUMNS: &'static [Column<Self>] = &[
        column!("time", "s", time),
        column!("kinetic", "J", kinetic),
        column!(scalar "steps", "1", steps),
    ];
}

impl Stage for Rest {
    fn name(&self) -> &'static str {
        RestRecord::GROUP
    }

    fn staple_model(&self) -> StapleModel {
        StapleModel::Flexible
    }

    fn run(&self, world: &mut World, ctx: &mut StageContext<'_>) -> Result<Series, StageError> {
        let mut stepper = Stepper::new(world);
        let mut rec = RestRecord::default();
        let per_sample = (self.duration / self.samples as f64 / world.dt).ceil() as u64;
        for k in 1..=self.samples {
            if ctx.stop_requested() {
                return Err(StageError::Interrupted(rec.series()));
            }
            stepper.run(world, per_sample);
            if let Some(f) = stepper.take_failure() {
                return Err(StageError::Unstable(Box::new(f)));
            }
            rec.steps += per_sample;
            rec.time.push(world.time);
            rec.kinetic
                .push(tangle::stage::settle::kinetic_per_staple(world));
            ctx.progress(k as f64, self.samples as f64);
        }
        Ok(rec.series())
    }

    fn csv(&self, record: &Series) -> String {
        RestRecord::from_series(record).csv()
    }

    fn summary(&self, record: &Series) -> String {
        format!("{} steps", RestRecord::from_series(record).steps)
    }
}

// ---- the test: a chain with the toy stage in it, stored and read back ----

/// Writes every stage's end state as `<stage>.h5` with its record.
struct States {
    dir: std::path::PathBuf,
    progress: usize,
}

impl ChainSink for States {
    fn context(&mut self, _stage: &dyn Stage) -> StageContext<'_> {
        StageContext::default().with_progress(|_, _| self.progress += 1)
    }

    fn finished(
        &mut self,
        stage: &dyn Stage,
        world: &World,
        record: &Series,
        _: f64,
    ) -> Result<(), String> {
        let meta = StateMeta {
            stage: stage.name().into(),
            theta_deg: 90.0,
            seed: 1,
            cycles: 0,
            extension_ratio: 0.0,
            config: "{}".into(),
            config_hash: String::new(),
        };
        let path = self.dir.join(format!("{}.h5", stage.name()));
        write_state(&path, world, &meta, std::slice::from_ref(record)).map_err(|e| e.to_string())
    }
}

#[test]
fn a_toy_stage_joins_the_chain_by_one_line_and_its_record_is_stored() {
    let (settled, _) = bed::settled();
    let mut world = settled.clone();
    let rest = Rest {
        duration: 0.01,
        samples: 5,
    };
    let pull = Pull {
        container: bed::container(),
        relax: Settling {
            fraction: 1e-2,
            check_interval: 1000,
            checks: 3,
            max_time: 0.02,
        },
        inset: 4e-3,
        insert_time: 0.005,
        speed: 0.05,
        max_extension_ratio: 0.02,
        sample_every: 0.01,
        snapshots: vec![],
        ..Default::default()
    };
    let dir = std::env::temp_dir().join(format!("tangle-toy-stage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sink = States {
        dir: dir.clone(),
        progress: 0,
    };
    let stages: Vec<&dyn Stage> = vec![
        &rest, // the registration line
        &pull,
    ];
    let done = run_chain(&mut world, &stages, &mut sink).unwrap();
    assert_eq!(
        done.iter().map(|d| d.name).collect::<Vec<_>>(),
        ["rest", "pull"]
    );
    assert!(sink.progress >= 5, "the toy stage reported progress");

    let rec = RestRecord::from_series(&done[0].record);
    assert_eq!(rec.time.len(), 5);
    assert_eq!(
        rec.steps, done[0].steps,
        "the record counts the steps the chain saw"
    );
    assert!(rec.kinetic.iter().all(|k| k.is_finite() && *k >= 0.0));

    // The state file keeps the toy stage's series under its own group, units included, and
    // the record reads back from it through the same declaration.
    let stored = read_state(&dir.join("rest.h5")).unwrap();
    let group = stored
        .series
        .iter()
        .find(|s| s.group == "rest")
        .expect("rest series stored");
    assert!(group.columns.iter().any(|c| c.0 == "kinetic" && c.1 == "J"));
    assert_eq!(RestRecord::from_state(&stored.series), rec);
    let pulled = read_state(&dir.join("pull.h5")).unwrap();
    assert!(pulled.series.iter().any(|s| s.group == "pull"));
    std::fs::remove_dir_all(&dir).unwrap();
}
