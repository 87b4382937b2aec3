//! Speed benchmark scenes: staples settling in the paper's box, or the same box vibrating.

use crate::boundary::Motion;
use crate::stage::{Pluviation, Vibration};
use crate::{Model, Stepper, World};
use nalgebra::Vector3;

/// Which benchmark scene to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchScene {
    /// Staples falling into the fixed box from a random loose column.
    Pluviation,
    /// The same start with the box vibrating vertically (the vibration stage's defaults, A = 2.5 mm, f = 20 Hz).
    Vibration,
}

/// Builds the benchmark world: the pluviation start of `staples` paper staples (θ = 90°) in the
/// 60 × 40 mm box ([`Pluviation::build`]), with the box vibrating for the vibration scene.
pub fn bench_world(scene: BenchScene, staples: usize, seed: u64) -> anyhow::Result<World> {
    let stage = Pluviation {
        staples,
        seed,
        ..Default::default()
    };
    let mut world = stage.build(Model::paper())?;
    if scene == BenchScene::Vibration {
        let v = Vibration::default();
        let motion = Motion::Sinusoid {
            axis: Vector3::z(),
            amplitude: v.amplitude,
            frequency: v.frequency,
            start_time: 0.0,
        };
        for b in world.boundaries.iter_mut() {
            b.motion = motion;
        }
    }
    Ok(world)
}

/// Result of one timed run.
#[derive(Debug, Clone, Copy)]
pub struct SpeedResult {
    /// Spheres in the scene.
    pub spheres: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time of the timed steps, s.
    pub seconds: f64,
    /// Neighbour rebuilds during the timed steps.
    pub rebuilds: u64,
}

impl SpeedResult {
    /// Sphere-steps per second.
    pub fn sphere_steps_per_second(&self) -> f64 {
        self.spheres as f64 * self.steps as f64 / self.seconds
    }
}

/// Times `steps` steps of `world` after `warmup` untimed steps.
pub fn time_steps(world: &mut World, warmup: u64, steps: u64) -> SpeedResult {
    let mut stepper = Stepper::new(world);
    stepper.run(world, warmup);
    let rebuilds0 = stepper.neighbors.rebuilds;
    let t0 = std::time::Instant::now();
    stepper.run(world, steps);
    let seconds = t0.elapsed().as_secs_f64();
    SpeedResult {
        spheres: world.particles.len(),
        steps,
        seconds,
        rebuilds: stepper.neighbors.rebuilds - rebuilds0,
    }
}
