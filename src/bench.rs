//! Speed benchmark scenes: staples settling in the paper's box, or the same box vibrating.

use crate::boundary::Motion;
use crate::geometry::StapleGeometry;
use crate::scene::{Container, random_placements};
use crate::{Model, Stepper, World};
use nalgebra::Vector3;

/// Which benchmark scene to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchScene {
    /// Staples falling into the fixed box from a random loose column.
    Pluviation,
    /// The same start with the box vibrating vertically (A = 2.5 mm, f = 30 Hz).
    Vibration,
}

/// Builds the benchmark world: `staples` paper staples (θ = 90°) placed without overlap in a
/// column over the 60 × 40 mm box at ≈3 % solid fraction, starting 1 mm above the bottom.
pub fn bench_world(scene: BenchScene, staples: usize, seed: u64) -> anyhow::Result<World> {
    let model = Model::paper();
    let shape = StapleGeometry::default().build()?;
    let dt = crate::timestep::default_dt(&model, std::slice::from_ref(&shape));
    let mut world = World::new(model, dt, 0.25 * shape.geometry.sphere_diameter);
    let container = Container::default();
    let solid = staples as f64 * shape.sphere_count() as f64 * std::f64::consts::PI / 6.0
        * shape.geometry.sphere_diameter.powi(3);
    let height = (solid / (0.03 * container.length * container.width)).max(15e-3);
    let margin = 0.3e-3;
    let lo = Vector3::new(
        -0.5 * container.length + margin,
        -0.5 * container.width + margin,
        1e-3,
    );
    let hi = Vector3::new(
        0.5 * container.length - margin,
        0.5 * container.width - margin,
        1e-3 + height,
    );
    for p in random_placements(&shape, staples, lo, hi, 1e-5, seed)? {
        world.add_staple(&shape, &p);
    }
    let motion = match scene {
        BenchScene::Pluviation => Motion::Fixed,
        BenchScene::Vibration => Motion::Sinusoid {
            axis: Vector3::z(),
            amplitude: 2.5e-3,
            frequency: 30.0,
            start_time: 0.0,
        },
    };
    for b in container.boundaries(motion) {
        world.add_boundary(b);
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
