//! Two staples hooked by hand, the deterministic scene of the hooking tests and of the
//! time-step accuracy study: A stands in the x–z plane, legs down, over flat B.

use crate::geometry::StapleGeometry;
use crate::stage::{ExplicitStaple, Pluviation};
use crate::{Model, ModelParams, World};
use nalgebra::Vector3;

/// Load on each staple when the pair is pulled apart: five staple weights (staple mass
/// ≈ 2.98e-5 kg), N.
pub const PULL_LOAD: f64 = 5.0 * 2.98e-5 * 9.81;

/// Distance from a staple's crown to its centre of mass, along −y in the body frame, m.
pub fn crown_offset() -> f64 {
    crown_offset_of(&StapleGeometry::default())
}

fn crown_offset_of(geometry: &StapleGeometry) -> f64 {
    let s = geometry.build().expect("the staple builds");
    s.sphere_positions[s.corner1].y
}

/// Staple A stands in the x–z plane, legs down, its crown centred at x = `a_x`, 1 mm above flat
/// staple B (z = 15 mm), whose crown lies along y at x = 0 with legs towards +x. For
/// a_x = −3 mm A's right leg passes through B's U (x = 3.1 mm) and A's U encloses B's crown:
/// hooked; for a_x = −9.5 mm they are apart.
pub fn upright_over_flat(a_x: f64) -> Vec<ExplicitStaple> {
    upright_over_flat_of(a_x, &StapleGeometry::default())
}

fn upright_over_flat_of(a_x: f64, geometry: &StapleGeometry) -> Vec<ExplicitStaple> {
    let yc = crown_offset_of(geometry);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let z0 = 15e-3;
    vec![
        ExplicitStaple {
            theta_deg: 90.0,
            position: [a_x, 0.0, z0 + 1e-3 - yc],
            orientation: [h, h, 0.0, 0.0],
        },
        ExplicitStaple {
            theta_deg: 90.0,
            position: [yc, 0.0, z0],
            orientation: [h, 0.0, 0.0, h],
        },
    ]
}

/// The pair of [`upright_over_flat`]`(a_x)` in free space (gravity off, no walls), A loaded
/// towards −x and B towards +x with [`PULL_LOAD`] each, at `time_step_fraction` × critical.
pub fn pulled_apart(a_x: f64, time_step_fraction: f64) -> anyhow::Result<World> {
    let params = ModelParams {
        time_step_fraction,
        ..Default::default()
    };
    pulled_apart_with(a_x, params, StapleGeometry::default())
}

/// [`pulled_apart`] with any model parameters (gravity is switched off) and staple geometry
/// (the accuracy study's stiffness and sphere-spacing knobs).
pub fn pulled_apart_with(
    a_x: f64,
    params: ModelParams,
    geometry: StapleGeometry,
) -> anyhow::Result<World> {
    let stage = Pluviation {
        initial: upright_over_flat_of(a_x, &geometry),
        staple: geometry,
        ..Default::default()
    };
    let params = ModelParams {
        gravity: 0.0,
        ..params
    };
    let mut w = stage.build(Model::new(params, geometry)?)?;
    w.boundaries.iter_mut().for_each(|b| b.active = false);
    for (k, sign) in [(0, -1.0), (1, 1.0)] {
        let spheres = w.staples.spheres(k);
        let per_sphere = PULL_LOAD / spheres.len() as f64;
        for i in spheres {
            w.particles.external_force[i] = Vector3::new(sign * per_sphere, 0.0, 0.0);
        }
    }
    Ok(w)
}

/// Gap between the two staples' centres of mass along x, m.
pub fn com_gap(w: &World) -> f64 {
    let mean_x = |k: usize| {
        let r = w.staples.spheres(k);
        let n = r.len() as f64;
        w.particles.position[r].iter().map(|x| x.x).sum::<f64>() / n
    };
    mean_x(1) - mean_x(0)
}
