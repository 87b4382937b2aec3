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
        shake(&mut world);
    }
    Ok(world)
}

/// A stored state (a settled bed, say) as the benchmark world; for the vibration scene its
/// container starts vibrating now (bottom and side walls, as in the vibration stage).
pub fn bench_world_from_state(scene: BenchScene, path: &std::path::Path) -> anyhow::Result<World> {
    let mut world = crate::checkpoint::read_state(path)?.world;
    if scene == BenchScene::Vibration {
        shake(&mut world);
    }
    Ok(world)
}

fn shake(world: &mut World) {
    let v = Vibration::default();
    let motion = Motion::Sinusoid {
        axis: Vector3::z(),
        amplitude: v.amplitude,
        frequency: v.frequency,
        start_time: world.time,
    };
    for b in world
        .boundaries
        .iter_mut()
        .filter(|b| b.role.is_container())
    {
        b.motion = motion;
    }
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
    /// Wall time per phase of the timed steps, if asked for.
    pub phases: Option<crate::step::PhaseClock>,
    /// Sphere pairs listed at the end, and how many of them touch.
    pub listed_pairs: (usize, usize),
    /// Segment pairs listed at the end and segment-list builds during the timed steps
    /// (rigid staples on the segment path; zeros otherwise).
    pub segment_lists: (usize, u64),
}

impl SpeedResult {
    /// Sphere-steps per second.
    pub fn sphere_steps_per_second(&self) -> f64 {
        self.spheres as f64 * self.steps as f64 / self.seconds
    }
}

/// Times `steps` steps of `world` after `warmup` untimed steps, rigid staples on `path`.
pub fn time_steps(
    world: &mut World,
    warmup: u64,
    steps: u64,
    phases: bool,
    path: crate::step::RigidPath,
) -> SpeedResult {
    let mut stepper = Stepper::with_rigid_path(world, path);
    stepper.run(world, warmup);
    let rebuilds0 = stepper.neighbors.rebuilds;
    let builds0 = stepper.segments.segment_builds;
    if phases {
        stepper.clock = Some(crate::step::PhaseClock::default());
    }
    let t0 = std::time::Instant::now();
    stepper.run(world, steps);
    let seconds = t0.elapsed().as_secs_f64();
    SpeedResult {
        spheres: world.particles.len(),
        steps,
        seconds,
        rebuilds: stepper.neighbors.rebuilds - rebuilds0,
        phases: stepper.clock.take(),
        listed_pairs: (
            world.contacts.len(),
            world
                .contacts
                .shear
                .iter()
                .filter(|s| **s != nalgebra::Vector3::zeros())
                .count(),
        ),
        segment_lists: (
            stepper.segments.listed_pairs(),
            stepper.segments.segment_builds - builds0,
        ),
    }
}

/// Writes `world` as a LAMMPS scene in `dir` for the side-by-side benchmark
/// (`reference/lammps/bench.py`): `data.lmp` (atom style bpm/sphere: spheres with their staple as
/// molecule, bonds, velocities) and `params.json` (time step, gravity, contact material, the
/// uniform bond coefficients in LAMMPS's `bpm/rotational` convention, the box walls and the
/// vibration). The same spheres, bonds, force laws and time step as tangle's run.
pub fn write_lammps_scene(
    world: &World,
    scene: BenchScene,
    container: &crate::scene::Container,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir)?;
    let p = &world.particles;
    anyhow::ensure!(!world.bonds.is_empty(), "the scene has no bonds");
    let (lo, hi) = p.position.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), x| (lo.inf(x), hi.sup(x)),
    );
    // The simulation box holds the container and everything above it, with room to bounce.
    let margin = 5e-3;
    let bx = [
        (-0.5 * container.length - margin).min(lo.x - margin),
        (0.5 * container.length + margin).max(hi.x + margin),
    ];
    let by = [
        (-0.5 * container.width - margin).min(lo.y - margin),
        (0.5 * container.width + margin).max(hi.y + margin),
    ];
    let bz = [-margin - 3e-3, hi.z + 20e-3];
    let mut d = String::new();
    writeln!(
        d,
        "tangle benchmark scene {scene:?}: {} spheres, {} bonds\n",
        p.len(),
        world.bonds.len()
    )?;
    writeln!(
        d,
        "{} atoms\n1 atom types\n{} bonds\n1 bond types",
        p.len(),
        world.bonds.len()
    )?;
    writeln!(
        d,
        "\n{:e} {:e} xlo xhi\n{:e} {:e} ylo yhi\n{:e} {:e} zlo zhi",
        bx[0], bx[1], by[0], by[1], bz[0], bz[1]
    )?;
    writeln!(d, "\nAtoms # bpm/sphere\n")?;
    for i in 0..p.len() {
        let r = p.radius[i];
        let density = p.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * r.powi(3));
        let x = p.position[i];
        writeln!(
            d,
            "{} {} 1 {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            p.staple[i] + 1,
            2.0 * r,
            density,
            x.x,
            x.y,
            x.z
        )?;
    }
    writeln!(d, "\nVelocities\n")?;
    for i in 0..p.len() {
        let (v, w) = (p.velocity[i], p.angular_velocity[i]);
        writeln!(
            d,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        )?;
    }
    writeln!(d, "\nBonds\n")?;
    for (k, b) in world.bonds.iter().enumerate() {
        writeln!(d, "{} 1 {} {}", k + 1, b.i + 1, b.j + 1)?;
    }
    std::fs::write(dir.join("data.lmp"), d)?;

    let b = &world.bonds[0];
    let r0 = b.rest_length;
    let m = &world.model.material;
    let vibration = match scene {
        BenchScene::Pluviation => serde_json::Value::Null,
        BenchScene::Vibration => {
            let v = Vibration::default();
            serde_json::json!({ "amplitude": v.amplitude, "frequency": v.frequency })
        }
    };
    let params = serde_json::json!({
        "scene": format!("{scene:?}").to_lowercase(),
        "spheres": p.len(),
        "bonds": world.bonds.len(),
        "staples": world.staples.len(),
        "dt": world.dt,
        "skin": world.skin,
        "gravity": world.model.params.gravity,
        "contact": {
            "youngs_modulus": m.youngs_modulus,
            "poisson_ratio": m.poisson_ratio,
            "restitution": m.restitution,
            "friction": m.friction,
            "tangential_damping_ratio": m.tangential_damping_ratio,
        },
        // bond_style bpm/rotational coefficients: k_r k_s k_t k_b, then γ_n γ_s γ_r γ_t in
        // LAMMPS's convention (tangle stores γ_r·r₀/2 and γ_t/2 as its bending and torsion
        // dashpots; see tests/engine/lammps.rs).
        "bond": {
            "k_r": b.stiffness.axial,
            "k_s": b.stiffness.shear,
            "k_t": b.stiffness.torsion,
            "k_b": b.stiffness.bending,
            "gamma_n": b.damping.axial,
            "gamma_s": b.damping.shear,
            "gamma_r": b.damping.bending * 2.0 / r0,
            "gamma_t": b.damping.torsion * 2.0,
        },
        "walls": {
            "bottom_z": 0.0,
            "x": [-0.5 * container.length, 0.5 * container.length],
            "y": [-0.5 * container.width, 0.5 * container.width],
        },
        "vibration": vibration,
    });
    std::fs::write(
        dir.join("params.json"),
        serde_json::to_string_pretty(&params)?,
    )?;
    Ok(())
}

/// Outcome of one long run at one time-step fraction.
#[derive(Debug, Clone)]
pub struct StabilityRun {
    /// Time step as a fraction of the computed critical step.
    pub fraction: f64,
    /// Time step, s.
    pub dt: f64,
    /// Steps taken (fewer than asked if the watch stopped the run).
    pub steps: u64,
    /// Largest total kinetic energy seen at the checks, J.
    pub max_kinetic: f64,
    /// The watch's kinetic-energy bound at the start, J.
    pub kinetic_bound: f64,
    /// Largest |bond strain| seen.
    pub max_bond_strain: f64,
    /// Wall time, s.
    pub seconds: f64,
    /// The failure, if the watch stopped the run.
    pub failure: Option<crate::watch::Failure>,
}

/// Runs a small bed (`staples` staples dropped into a 20 × 14 mm box, vibrating at the
/// defaults for the vibration scene) with `staple_model` staples for `steps` steps at
/// `fraction` × that model's critical step, with the engine's watch on; kinetic energy is
/// sampled every `every` steps.
pub fn stability_run(
    scene: BenchScene,
    staples: usize,
    staple_model: crate::rigid::StapleModel,
    fraction: f64,
    steps: u64,
    every: u64,
) -> anyhow::Result<StabilityRun> {
    let params = crate::ModelParams {
        time_step_fraction: fraction,
        ..Default::default()
    };
    let stage = Pluviation {
        staples,
        seed: 7,
        container: crate::scene::Container {
            length: 20e-3,
            width: 14e-3,
            height: 30e-3,
        },
        drop_top: 12e-3,
        ..Default::default()
    };
    let model = Model::new(params, stage.staple)?;
    let mut world = stage.build(model)?;
    world.set_staple_model(staple_model);
    if scene == BenchScene::Vibration {
        let v = Vibration::default();
        for b in world.boundaries.iter_mut() {
            b.motion = Motion::Sinusoid {
                axis: Vector3::z(),
                amplitude: v.amplitude,
                frequency: v.frequency,
                start_time: 0.0,
            };
        }
    }
    let mut stepper = Stepper::new(&world);
    let bound = stepper.watch.kinetic_bound(&world);
    let t0 = std::time::Instant::now();
    let mut max_kinetic: f64 = 0.0;
    let mut failure = None;
    let start = world.step;
    while world.step - start < steps {
        let n = every.min(steps - (world.step - start));
        stepper.run(&mut world, n);
        max_kinetic = max_kinetic.max(crate::watch::kinetic_energy(&world));
        if let Some(f) = stepper.take_failure() {
            failure = Some(f);
            break;
        }
    }
    Ok(StabilityRun {
        fraction,
        dt: world.dt,
        steps: world.step - start,
        max_kinetic,
        kinetic_bound: bound,
        max_bond_strain: world.max_bond_strain,
        seconds: t0.elapsed().as_secs_f64(),
        failure,
    })
}
