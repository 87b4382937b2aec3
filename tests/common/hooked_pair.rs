//! The hand-built pair of staples shared by the stage and analysis tests (included by `#[path]`).

use tangle::geometry::StapleGeometry;
use tangle::stage::ExplicitStaple;

/// Distance from a staple's crown to its centre of mass, along −y in the body frame, m.
pub fn crown_offset() -> f64 {
    let s = StapleGeometry::default().build().unwrap();
    s.sphere_positions[s.corner1].y
}

/// Staple A stands in the x–z plane, legs down, its crown centred at x = `a_x`, 1 mm above flat
/// staple B (z = 15 mm), whose crown lies along y at x = 0 with legs towards +x. For
/// a_x = −3 mm A's right leg passes through B's U (x = 3.1 mm) and A's U encloses B's crown:
/// hooked.
pub fn upright_over_flat(a_x: f64) -> Vec<ExplicitStaple> {
    let yc = crown_offset();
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
