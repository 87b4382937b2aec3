//! The bond kernel of the step, [`LANES`] bonds at a time (issue 20).
//!
//! [`Bond::force`] evaluated one bond after another is bound by the latency of its square
//! roots and divisions: one bond's ~500 instructions fill the processor's reorder window, so
//! the next bond cannot start while this one waits. Here each operation acts on the same
//! quantity of [`LANES`] bonds at once ([`lane`]), in vector registers: two doubles per
//! instruction in the portable build, four where the processor has AVX (chosen at run time,
//! [`bond_forces`]).
//!
//! Every lane does the same IEEE operations in the same order, with no fused multiply-add, so a
//! bond's result depends neither on the other bonds of its chunk nor on the instruction set:
//! the SSE2 and AVX kernels give the same bits, and so does any thread count. The formulas are
//! [`Bond::force`]'s (see [`super::rotational`]); the arithmetic is written out here, so the
//! two agree to round-off, not bit for bit (tested below).

mod algebra;
pub mod lane;
#[cfg(target_arch = "x86_64")]
mod x86;

use super::rotational::{SERIES_TAN_HALF_ANGLE, rotation_vector};
use super::{Bond, BondForce};
use crate::particles::Particles;
use algebra::{Q, V, gather};
#[cfg(not(target_arch = "x86_64"))]
use lane::Array as Pair;
pub use lane::LANES;
use lane::Lane;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rayon::prelude::*;
#[cfg(target_arch = "x86_64")]
use x86::{Pair, Wide};

/// Bonds per parallel task of the separate bond pass (a multiple of [`LANES`], so that only a
/// task's last group is short; the bits never depend on the grouping).
const TASK_BONDS: usize = 512;

/// [`atan_over_x`] in every lane, the same operations in the same order.
#[inline(always)]
fn atan_over_x_lanes<L: Lane>(x2: L) -> L {
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let low = L::splat(1.0) - x2 * L::splat(1.0 / 3.0);
    let mid = L::splat(1.0 / 5.0) - x2 * L::splat(1.0 / 7.0);
    let high = L::splat(1.0 / 9.0) - x2 * L::splat(1.0 / 11.0);
    low + x4 * mid + x8 * high
}

/// The rotation vector of each lane's unit quaternion, as [`rotation_vector`] gives it: by the
/// series in every lane, then again by `rotation_vector` in any lane past the series' range
/// (a relative rotation of more than ~5.7°, which a bond never reaches in the protocol).
#[inline(always)]
fn rotation_vectors<L: Lane>(q: Q<L>) -> V<L> {
    let w_in = q.w.to_array();
    let sign = L::from_array(w_in.map(|w| if w < 0.0 { -1.0 } else { 1.0 }));
    let (w, v) = (q.w * sign, q.v.scale(sign));
    let s2 = v.dot(v);
    let limit = L::splat(SERIES_TAN_HALF_ANGLE) * w;
    let inv_w = L::splat(1.0) / w;
    let x2 = s2 * (inv_w * inv_w);
    let series = (L::splat(2.0) * atan_over_x_lanes(x2)) * inv_w;
    let out = v.scale(series);
    let (s2, limit2) = (s2.to_array(), (limit * limit).to_array());
    if (0..LANES).all(|l| s2[l] < limit2[l]) {
        return out;
    }
    let (qx, qy, qz) = (q.v.x.to_array(), q.v.y.to_array(), q.v.z.to_array());
    let mut lanes = out.lanes();
    for l in 0..LANES {
        if !(s2[l] < limit2[l]) {
            lanes[l] = rotation_vector(&UnitQuaternion::new_unchecked(Quaternion::new(
                w_in[l], qx[l], qy[l], qz[l],
            )));
        }
    }
    V::<L>::gather(|l| lanes[l])
}

/// [`LANES`] bonds (`bonds[lane[l]]`) into `out[l]`.
#[inline(always)]
fn evaluate<L: Lane>(
    bonds: &[Bond],
    lanes: [usize; LANES],
    p: &SphereStates,
    out: &mut [BondForce],
) {
    let b = |l: usize| &bonds[lanes[l]];
    let (i, j) = (|l| b(l).i as usize - p.first, |l| b(l).j as usize - p.first);
    let x_i = V::<L>::gather(|l| p.position[i(l)]);
    let x_j = V::<L>::gather(|l| p.position[j(l)]);
    let q_i = Q::<L>::gather(|l| p.orientation[i(l)]);
    let q_j = Q::<L>::gather(|l| p.orientation[j(l)]);
    let rest_dir_i = V::<L>::gather(|l| b(l).rest_dir_i);
    let rest_dir_j = V::<L>::gather(|l| b(l).rest_dir_j);
    let rest_relative = Q::<L>::gather(|l| b(l).rest_relative);
    let rest_length = gather::<L>(|l| b(l).rest_length);

    // Deformation: r, L, ā, |a_i + a_j|, s, φ.
    let r = x_j - x_i;
    let len = r.dot(r).sqrt();
    let a_i = q_i.rotate(rest_dir_i);
    let a_j = q_j.rotate(rest_dir_j);
    let sum = a_i + a_j;
    let sum_len = sum.dot(sum).sqrt();
    let a_bar = sum.scale(L::splat(1.0) / sum_len);
    let r_along = r.dot(a_bar);
    let s = r - a_bar.scale(r_along);
    let dev = q_j.mul(rest_relative.conj()).mul(q_i.conj());
    let phi = rotation_vectors(dev);

    let (k_axial, k_shear) = (
        gather::<L>(|l| b(l).stiffness.axial),
        gather::<L>(|l| b(l).stiffness.shear),
    );
    let (c_axial, c_shear) = (
        gather::<L>(|l| b(l).damping.axial),
        gather::<L>(|l| b(l).damping.shear),
    );
    let n = r.scale(L::splat(1.0) / len);
    let v_rel = V::<L>::gather(|l| p.velocity[j(l)]) - V::<L>::gather(|l| p.velocity[i(l)]);
    let stretch = len - rest_length;

    // Axial spring and dashpot.
    let mut force_j = n.scale(-(k_axial * stretch + c_axial * v_rel.dot(n)));

    // Shear spring (exact gradient, with the torques of the carried directions).
    force_j = force_j - s.scale(k_shear);
    let lever = k_shear * r_along / sum_len;
    let mut torque_i = a_i.cross(s).scale(lever);
    let mut torque_j = a_j.cross(s).scale(lever);

    // Shear dashpot on the deformation rate, balanced by torques.
    let w_i = V::<L>::gather(|l| p.angular_velocity[i(l)]);
    let w_j = V::<L>::gather(|l| p.angular_velocity[j(l)]);
    let w_mean = (w_i + w_j).scale(L::splat(0.5));
    let rate = v_rel - w_mean.cross(r);
    let rate_perp = rate - n.scale(rate.dot(n));
    let f_shear_damp = rate_perp.scale(-c_shear);
    force_j = force_j + f_shear_damp;
    let balance = r.cross(f_shear_damp).scale(L::splat(-0.5));
    torque_i = torque_i + balance;
    torque_j = torque_j + balance;

    // Bending and torsion springs and dashpots on the relative rotation.
    let (k_bending, k_torsion) = (
        gather::<L>(|l| b(l).stiffness.bending),
        gather::<L>(|l| b(l).stiffness.torsion),
    );
    let (c_bending, c_torsion) = (
        gather::<L>(|l| b(l).damping.bending),
        gather::<L>(|l| b(l).damping.torsion),
    );
    let phi_t = a_bar.scale(phi.dot(a_bar));
    let phi_b = phi - phi_t;
    let dw = w_j - w_i;
    let dw_t = a_bar.scale(dw.dot(a_bar));
    let dw_b = dw - dw_t;
    let t_rot = -(phi_t.scale(k_torsion)
        + phi_b.scale(k_bending)
        + dw_t.scale(c_torsion)
        + dw_b.scale(c_bending));
    torque_j = torque_j + t_rot;
    torque_i = torque_i - t_rot;

    let strain = (stretch / rest_length).to_array();
    let (force_j, torque_i, torque_j) = (force_j.lanes(), torque_i.lanes(), torque_j.lanes());
    for (l, o) in out.iter_mut().enumerate() {
        *o = BondForce {
            force_j: force_j[l],
            torque_i: torque_i[l],
            torque_j: torque_j[l],
            strain: strain[l],
        };
    }
}

/// One task's bonds into `out` (same length), [`LANES`] at a time; a short last group repeats
/// its last bond in the spare lanes and keeps only the real ones.
#[inline(always)]
fn evaluate_all<L: Lane>(bonds: &[Bond], p: &SphereStates, out: &mut [BondForce]) {
    let mut spare = [BondForce::default(); LANES];
    for (g, o) in out.chunks_mut(LANES).enumerate() {
        let first = g * LANES;
        let last = bonds.len() - 1;
        let lanes = std::array::from_fn(|l| (first + l).min(last));
        if o.len() == LANES {
            evaluate::<L>(bonds, lanes, p, o);
        } else {
            evaluate::<L>(bonds, lanes, p, &mut spare);
            o.copy_from_slice(&spare[..o.len()]);
        }
    }
}

/// [`evaluate_all`] compiled for AVX (4 doubles per instruction; no FMA, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn evaluate_all_avx(bonds: &[Bond], p: &SphereStates, out: &mut [BondForce]) {
    evaluate_all::<Wide>(bonds, p, out)
}

/// One task's bonds, by the AVX kernel where the processor has AVX, else the portable one
/// (the same bits either way).
fn evaluate_with(bonds: &[Bond], p: &SphereStates, out: &mut [BondForce]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX (checked just above).
        unsafe { evaluate_all_avx(bonds, p, out) };
        return;
    }
    evaluate_all::<Pair>(bonds, p, out);
}

/// The sphere state a bond reads, for spheres `first..first + position.len()`: element k of
/// each slice is sphere `first + k`.
#[derive(Debug, Clone, Copy)]
pub struct SphereStates<'a> {
    /// Index of the first sphere the slices hold.
    pub first: usize,
    /// Centres, m.
    pub position: &'a [Vector3<f64>],
    /// Orientations.
    pub orientation: &'a [UnitQuaternion<f64>],
    /// Velocities, m/s.
    pub velocity: &'a [Vector3<f64>],
    /// Angular velocities, rad/s.
    pub angular_velocity: &'a [Vector3<f64>],
}

impl<'a> SphereStates<'a> {
    /// Every sphere of `p`.
    pub fn of(p: &'a Particles) -> Self {
        SphereStates {
            first: 0,
            position: &p.position,
            orientation: &p.orientation,
            velocity: &p.velocity,
            angular_velocity: &p.angular_velocity,
        }
    }
}

/// The forces of `bonds` (whose spheres `p` holds) into `out`, one task's worth on the calling
/// thread; returns the largest |axial strain| (−∞ with no bonds).
pub fn bond_forces_here(bonds: &[Bond], p: &SphereStates, out: &mut [BondForce]) -> f64 {
    assert_eq!(bonds.len(), out.len(), "one output per bond");
    evaluate_with(bonds, p, out);
    out.iter()
        .map(|f| f.strain.abs())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Every bond's forces and torques at the spheres' present state into `out` (one per bond), in
/// parallel tasks of a fixed number of bonds; returns the largest |axial strain| (−∞ with no
/// bonds), found as the records are written rather than in a pass of its own over them.
pub fn bond_forces(bonds: &[Bond], p: &Particles, out: &mut [BondForce]) -> f64 {
    assert_eq!(bonds.len(), out.len(), "one output per bond");
    let states = SphereStates::of(p);
    bonds
        .par_chunks(TASK_BONDS)
        .zip(out.par_chunks_mut(TASK_BONDS))
        .map(|(b, o)| bond_forces_here(b, &states, o))
        .reduce(|| f64::NEG_INFINITY, f64::max)
}

/// Floating-point operations of one bond evaluation (`+ − × ÷ √`, each one, in the series
/// range of the rotation vector where every bond of the protocol is), counted by running the
/// kernel on [`lane::Counted`] lanes.
pub fn flops_per_bond() -> u64 {
    use crate::bond::{BondKinematics, BondStiffness};
    let mut p = Particles::default();
    for k in 0..2 {
        p.position.push(Vector3::new(k as f64 * 0.45e-3, 0.0, 0.0));
        p.orientation
            .push(UnitQuaternion::from_scaled_axis(Vector3::new(
                0.1,
                0.2,
                k as f64 * 1e-3,
            )));
        p.velocity.push(Vector3::new(0.0, 1e-3, 0.0));
        p.angular_velocity.push(Vector3::new(0.0, 0.0, k as f64));
    }
    let kin: BondKinematics = p.bond_kinematics(0, 1);
    let k = BondStiffness::for_wire(1.9e8, 1.9e8 / 2.6, 0.45e-3, 0.45e-3);
    let mut bond = Bond::at_rest(0, 1, &kin, k, k.damping(0.1, 1.0, 1.0));
    bond.rest_length *= 0.999;
    let mut out = [BondForce::default(); LANES];
    let before = lane::Counted::ops();
    evaluate::<lane::Counted>(&[bond], [0; LANES], &SphereStates::of(&p), &mut out);
    lane::Counted::ops() - before
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bond::{BondKinematics, BondStiffness};

    /// A chain of `n` spheres, deformed, moving and spinning, and its bonds at rest before the
    /// deformation (a few bonds turned past the series' range).
    fn deformed_chain(n: usize) -> (Vec<Bond>, Particles) {
        let d = 0.45e-3;
        let mut p = Particles::default();
        for k in 0..n {
            let t = k as f64;
            p.position
                .push(Vector3::new(t * d, 0.1 * d * (0.3 * t).sin(), 0.0));
            p.orientation
                .push(UnitQuaternion::from_scaled_axis(Vector3::new(
                    0.1,
                    0.2 * t,
                    -0.05 * t,
                )));
            p.velocity.push(Vector3::zeros());
            p.angular_velocity.push(Vector3::zeros());
        }
        let k = BondStiffness::for_wire(1.9e8, 1.9e8 / 2.6, d, d);
        let c = k.damping(0.1, 1.5e-7, 3e-15);
        let bonds: Vec<Bond> = (0..n - 1)
            .map(|i| {
                let kin = p.bond_kinematics(i, i + 1);
                Bond::at_rest(i as u32, i as u32 + 1, &kin, k, c)
            })
            .collect();
        for k in 0..n {
            let t = k as f64;
            p.position[k] += Vector3::new((1.3 * t).sin(), (0.7 * t).cos(), (2.1 * t).sin()) * 1e-6;
            let turn = if k % 7 == 3 { 0.3 } else { 1e-3 };
            p.orientation[k] = UnitQuaternion::from_scaled_axis(
                Vector3::new((0.9 * t).cos(), (1.9 * t).sin(), 0.4) * turn,
            ) * p.orientation[k];
            p.velocity[k] = Vector3::new((0.5 * t).sin(), 0.2, (1.1 * t).cos()) * 1e-2;
            p.angular_velocity[k] = Vector3::new(3.0, (0.3 * t).sin(), -2.0 * t.cos());
        }
        (bonds, p)
    }

    fn scalar(bonds: &[Bond], p: &Particles) -> Vec<BondForce> {
        bonds
            .iter()
            .map(|b| b.force(&p.bond_kinematics(b.i as usize, b.j as usize)))
            .collect()
    }

    #[test]
    fn the_lanes_agree_with_the_scalar_kernel_to_round_off() {
        let (bonds, p) = deformed_chain(103);
        let reference = scalar(&bonds, &p);
        let mut out = vec![BondForce::default(); bonds.len()];
        bond_forces(&bonds, &p, &mut out);
        let scale = |v: &dyn Fn(&BondForce) -> Vector3<f64>| {
            reference.iter().map(|f| v(f).norm()).fold(0.0, f64::max)
        };
        let (fs, ts) = (
            scale(&|f| f.force_j),
            scale(&|f| f.torque_i).max(scale(&|f| f.torque_j)),
        );
        let mut worst = 0.0f64;
        for (a, b) in out.iter().zip(&reference) {
            worst = worst
                .max((a.force_j - b.force_j).norm() / fs)
                .max((a.torque_i - b.torque_i).norm() / ts)
                .max((a.torque_j - b.torque_j).norm() / ts)
                .max((a.strain - b.strain).abs() / b.strain.abs().max(1e-300));
        }
        println!("largest difference from the scalar kernel: {worst:.2e} of the largest load");
        assert!(worst < 1e-12, "{worst:e}");
        assert!(
            out.iter().all(|f| f.force_j.norm() > 0.0),
            "every bond loaded"
        );
    }

    #[test]
    fn a_bond_gets_the_same_bits_wherever_it_sits_and_whatever_the_instructions() {
        let (bonds, p) = deformed_chain(41);
        let mut best = vec![BondForce::default(); bonds.len()];
        bond_forces(&bonds, &p, &mut best);
        // The portable SSE2 lanes against whatever `bond_forces` chose (AVX where present).
        let mut portable = vec![BondForce::default(); bonds.len()];
        evaluate_all::<Pair>(&bonds, &SphereStates::of(&p), &mut portable);
        assert_eq!(best, portable);
        // The plain-array lanes (the form off x86-64) give the same bits too.
        let mut array = vec![BondForce::default(); bonds.len()];
        evaluate_all::<lane::Array>(&bonds, &SphereStates::of(&p), &mut array);
        assert_eq!(array, portable);
        // Shifted by one, every bond lands in another lane and the last group is short.
        for shift in 1..LANES {
            let mut shifted = vec![BondForce::default(); bonds.len() - shift];
            bond_forces(&bonds[shift..], &p, &mut shifted);
            assert_eq!(shifted[..], best[shift..]);
        }
    }

    #[test]
    fn a_chunk_of_spheres_gives_its_bonds_the_bits_of_the_whole() {
        // The chunked gather hands the kernel the state of its own spheres only.
        let (bonds, p) = deformed_chain(40);
        let mut whole = vec![BondForce::default(); bonds.len()];
        let worst_whole = bond_forces(&bonds, &p, &mut whole);
        let (a, b) = (11, 30);
        let states = SphereStates {
            first: a,
            position: &p.position[a..b],
            orientation: &p.orientation[a..b],
            velocity: &p.velocity[a..b],
            angular_velocity: &p.angular_velocity[a..b],
        };
        // Bonds 11..=28 join spheres 11..=29.
        let mut part = vec![BondForce::default(); b - 1 - a];
        let worst = bond_forces_here(&bonds[a..b - 1], &states, &mut part);
        assert_eq!(part[..], whole[a..b - 1]);
        let expected = whole[a..b - 1]
            .iter()
            .map(|f| f.strain.abs())
            .fold(0.0, f64::max);
        assert_eq!(worst, expected);
        assert!(worst_whole >= worst && worst > 0.0);
    }

    #[test]
    fn a_large_relative_rotation_takes_the_exact_rotation_vector() {
        let (bonds, p) = deformed_chain(12);
        let mut out = vec![BondForce::default(); bonds.len()];
        bond_forces(&bonds, &p, &mut out);
        // Sphere 3 turned by 0.3 rad: bonds 2 and 3 are past the series' range.
        let kin: BondKinematics = p.bond_kinematics(3, 4);
        let exact = bonds[3].force(&kin);
        assert!((out[3].torque_j - exact.torque_j).norm() < 1e-12 * exact.torque_j.norm());
    }
}
