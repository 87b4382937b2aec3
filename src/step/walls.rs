//! Sphere–boundary contacts of the step: which boundaries a staple can reach, and the forces
//! and history of one sphere's contacts with them.

use crate::contact::{ContactKinematics, PairEffective};
use crate::world::{WALL_SLOTS, WallSlot};
use nalgebra::Vector3;

/// A sphere's boundary contacts this step: (boundary, force on it) per history slot.
pub(super) type WallOut = [(u32, Vector3<f64>); WALL_SLOTS];

/// Centre (the mean) and radius of a sphere holding every surface of `spheres`, plus 1 nm
/// against round-off.
pub(super) fn bounding_sphere(
    p: &crate::world::Particles,
    spheres: std::ops::Range<usize>,
) -> (Vector3<f64>, f64) {
    let n = spheres.len();
    if n == 0 {
        return (Vector3::zeros(), -1.0);
    }
    let centre = p.position[spheres.clone()].iter().sum::<Vector3<f64>>() / n as f64;
    let reach = spheres
        .map(|i| (p.position[i] - centre).norm() + p.radius[i])
        .fold(0.0, f64::max)
        + 1e-9;
    (centre, reach)
}

/// Each boundary's displacement and velocity at time `t` (s) into `out`: once per evaluation,
/// not once per sphere (a sinusoid's sine was 12 % of a vibrating step).
pub(super) fn motions_at(
    boundaries: &[crate::boundary::Boundary],
    t: f64,
    out: &mut Vec<(Vector3<f64>, Vector3<f64>)>,
) {
    out.clear();
    out.extend(
        boundaries
            .iter()
            .map(|b| (b.motion.offset(t), b.velocity(t))),
    );
}

/// Bit b set when boundary b is active and overlaps the sphere (`centre`, `reach`): no sphere
/// inside it can touch a boundary whose bit is clear. A negative `reach` (no spheres) reaches
/// nothing.
pub(super) fn reachable_boundaries(
    centre: &Vector3<f64>,
    reach: f64,
    boundaries: &[crate::boundary::Boundary],
    motion: &[(Vector3<f64>, Vector3<f64>)],
    t: f64,
) -> u64 {
    if reach < 0.0 {
        return 0;
    }
    let mut mask = 0u64;
    for (b, wall) in boundaries.iter().enumerate() {
        if wall.active && wall.may_touch(&motion[b].0, t, centre, reach) {
            mask |= 1 << b;
        }
    }
    mask
}

/// The indices of the set bits of a mask, lowest first.
struct SetBits(u64);

impl Iterator for SetBits {
    type Item = usize;
    #[inline]
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        let b = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(b)
    }
}

/// What a boundary contact reads of one sphere.
#[derive(Debug, Clone, Copy)]
pub(super) struct SphereMotion {
    /// Centre, m.
    pub x: Vector3<f64>,
    /// Velocity, m/s.
    pub v: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub w: Vector3<f64>,
    /// Radius, m.
    pub r: f64,
    /// Mass, kg.
    pub m: f64,
}

/// Contacts of `sphere` with every active boundary in `reach` (a bit per boundary); updates
/// its history slots.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn boundary_forces(
    sphere: &SphereMotion,
    boundaries: &[crate::boundary::Boundary],
    reach: u64,
    motion: &[(Vector3<f64>, Vector3<f64>)],
    slots: &mut [WallSlot; WALL_SLOTS],
    wall_out: &mut WallOut,
    law: &crate::contact::ContactLaw,
    wall_moduli: &PairEffective,
    t: f64,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>, usize) {
    let mut f = Vector3::zeros();
    let mut tq = Vector3::zeros();
    let mut touched = [false; WALL_SLOTS];
    let (x, r) = (sphere.x, sphere.r);
    let mut n_out = 0;
    // Only the boundaries in reach, in index order (as a plain scan would visit them, so the
    // sums are the same bit for bit): a pull's world has ~20 boundaries (rods, walls removed
    // but kept), most staples reach one or two, and scanning them all was a quarter of a
    // 100-staple pull's step. Boundaries past the mask's 64 are always visited.
    let n = boundaries.len();
    let low = if n >= 64 { u64::MAX } else { (1u64 << n) - 1 };
    for b in SetBits(reach & low).chain(n.min(64)..n) {
        let wall = &boundaries[b];
        if !wall.active {
            continue;
        }
        let (offset, velocity) = &motion[b];
        let Some(hit) = wall.contact_displaced(offset, t, &x, r) else {
            continue;
        };
        // A sphere past a fifth boundary at once has left the box (the stability watch reports
        // that); its extra contacts act without stored friction history rather than abort.
        let mut spare = WallSlot::FREE;
        let slot = match slots.iter().position(|s| s.boundary == b as u32) {
            Some(s) => Some(s),
            None => slots
                .iter()
                .position(|s| s.boundary == WallSlot::EMPTY)
                .inspect(|&s| {
                    slots[s] = WallSlot {
                        boundary: b as u32,
                        shear: Vector3::zeros(),
                    };
                }),
        };
        let shear = match slot {
            Some(s) => {
                touched[s] = true;
                &mut slots[s].shear
            }
            None => &mut spare.shear,
        };
        let arm = r - 0.5 * hit.overlap;
        let v_rel = sphere.v - arm * sphere.w.cross(&hit.normal) - velocity;
        let eff = PairEffective {
            radius: r,
            mass: sphere.m,
            ..*wall_moduli
        };
        let kin = ContactKinematics {
            overlap: hit.overlap,
            normal: hit.normal,
            relative_velocity: v_rel,
        };
        let c = law.evaluate(&eff, &kin, shear, dt);
        f += c.force;
        tq -= arm * hit.normal.cross(&c.tangential);
        if n_out < WALL_SLOTS {
            wall_out[n_out] = (b as u32, c.force);
            n_out += 1;
        }
    }
    for (s, slot) in slots.iter_mut().enumerate() {
        if !touched[s] && slot.boundary != WallSlot::EMPTY {
            *slot = WallSlot::FREE;
        }
    }
    (f, tq, n_out)
}

#[cfg(test)]
mod tests {
    use super::SetBits;

    #[test]
    fn set_bits_come_lowest_first() {
        assert_eq!(SetBits(0).collect::<Vec<_>>(), Vec::<usize>::new());
        assert_eq!(SetBits(0b1010_0110).collect::<Vec<_>>(), vec![1, 2, 5, 7]);
        assert_eq!(SetBits(1 << 63 | 1).collect::<Vec<_>>(), vec![0, 63]);
    }
}
