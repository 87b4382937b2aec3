//! Scene builders shared by the engine tests.

use nalgebra::{UnitQuaternion, Vector3};
use tangle::geometry::{StapleGeometry, StapleShape};
use tangle::{Model, ModelParams, Placement, World};

/// A paper model with overrides applied.
pub fn model(f: impl FnOnce(&mut ModelParams)) -> Model {
    let mut p = ModelParams::default();
    f(&mut p);
    Model::new(p, StapleGeometry::default()).unwrap()
}

/// A straight chain shape of `bonds` bonds of length `s` along x (spheres of the paper's wire).
pub fn straight_shape(bonds: usize, s: f64) -> StapleShape {
    let geometry = StapleGeometry {
        theta_deg: 180.0,
        ..Default::default()
    };
    let sphere_positions: Vec<Vector3<f64>> = (0..=bonds)
        .map(|k| Vector3::new(k as f64 * s - 0.5 * bonds as f64 * s, 0.0, 0.0))
        .collect();
    StapleShape {
        geometry,
        sphere_positions,
        leg1_tip: 0,
        corner1: 0,
        corner2: bonds,
        leg2_tip: bonds,
        bond_rest_lengths: vec![s; bonds],
    }
}

/// A world holding one straight chain whose first sphere sits at the origin.
pub fn chain_world(model: Model, bonds: usize, s: f64, dt: f64) -> World {
    let mut w = World::new(model, dt, 0.1e-3);
    let shape = straight_shape(bonds, s);
    w.add_staple(
        &shape,
        &Placement::at_rest(
            Vector3::new(0.5 * bonds as f64 * s, 0.0, 0.0),
            UnitQuaternion::identity(),
        ),
    );
    w
}

/// The paper's staple of angle `theta_deg`.
pub fn staple(theta_deg: f64) -> StapleShape {
    StapleGeometry {
        theta_deg,
        ..Default::default()
    }
    .build()
    .unwrap()
}

/// The engine's default time step for `model` and the paper staple.
pub fn default_dt(model: &Model) -> f64 {
    tangle::timestep::dt_for(model, &[staple(90.0)], tangle::rigid::StapleModel::Flexible)
}

/// Maximum |v| over spheres.
pub fn max_speed(w: &World) -> f64 {
    w.particles
        .velocity
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
}
