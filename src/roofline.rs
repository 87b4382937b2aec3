//! The distance of a flexible step from this machine's memory limit (issue 20): the bytes each
//! pass of the step moves per sphere, the flops it does, and a STREAM-like measure of the
//! bandwidth they would need (`tangle bench speed --roofline`).
//!
//! Bytes are counted from the sizes of the arrays each pass reads and writes, each once per
//! pass (what a perfect cache would move; the bond records of the chunked gather never leave
//! the cache, so they are not counted); the bond kernel's flops are counted by running it on
//! a counting lane type ([`crate::bond::lanes::flops_per_bond`]), the other passes' by hand
//! (stated beside each figure).

use crate::bond::Bond;
use crate::world::{WALL_SLOTS, WallSlot, World};
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::mem::size_of;
use std::time::Instant;

/// One pass of the flexible step: its name, bytes moved and flops per sphere-step.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTraffic {
    /// The pass (the kick, drift and rebuild test are `--phases`' motion and neighbours; the
    /// bonds are booked to its gather).
    pub pass: &'static str,
    /// Bytes read plus bytes written per sphere and step.
    pub bytes: f64,
    /// Floating-point operations per sphere and step.
    pub flops: f64,
    /// How the flops were counted.
    pub flops_source: &'static str,
}

/// Per-sphere traffic of each pass of a flexible step of `world` (its bonds per sphere, listed
/// and touching pairs per sphere, and spheres near a boundary taken as they are now), on the
/// chunked path (bonds evaluated inside the gather; the separate bond pass, where bonds are
/// not laid out by staple, also writes and reads back 80 B per bond).
pub fn flexible_step_traffic(
    world: &World,
    listed_pairs: usize,
    touching_pairs: usize,
) -> Vec<PassTraffic> {
    let n = world.particles.len().max(1) as f64;
    let v3 = size_of::<Vector3<f64>>() as f64;
    let q = size_of::<UnitQuaternion<f64>>() as f64;
    let f = size_of::<f64>() as f64;
    let bonds_per_sphere = world.bonds.len() as f64 / n;
    let listed = listed_pairs as f64 / n;
    let touching = touching_pairs as f64 / n;
    // Spheres with a wall contact in their history read and write their slots.
    let walled = world
        .wall_contacts
        .iter()
        .filter(|s| s.iter().any(|w| w.boundary != WallSlot::EMPTY))
        .count() as f64
        / n;
    let slots = (WALL_SLOTS * size_of::<WallSlot>()) as f64;
    vec![
        PassTraffic {
            pass: "kick + drift",
            // Reads force, torque, mass, inertia, frozen; reads and writes v, ω, x, q.
            bytes: 2.0 * v3 + 2.0 * f + 1.0 + 2.0 * (3.0 * v3 + q),
            flops: 14.0 + 6.0 + 57.0,
            flops_source: "hand count: kick 14, x += v·dt 6, turn, product and renormalisation 57",
        },
        PassTraffic {
            pass: "rebuild test",
            // Positions and their reference, twice (the staples' mean shift, then the largest).
            bytes: 4.0 * v3,
            flops: 3.0 + 11.0,
            flops_source: "hand count",
        },
        PassTraffic {
            pass: "pairs",
            // Per listed pair: partner, first sphere, shear history (read and written), the
            // touching byte; per touching pair its 72-byte record written and both spheres'
            // x, v, ω, radius, mass.
            bytes: listed * (4.0 + 4.0 + 2.0 * v3 + 1.0)
                + touching * (3.0 * v3 + 2.0 * (3.0 * v3 + 2.0 * f)),
            flops: touching * 150.0 + listed * 8.0,
            flops_source: "hand count: ~150 per touching pair (Hertz, Mindlin, damping), 8 per listed",
        },
        PassTraffic {
            pass: "bonds + gather",
            // Chunk by chunk: the bond records (their outputs stay in cache) and each sphere's
            // x and q; then mass, inertia, v and ω (read and kicked), external force and
            // torque, the bond index, the pair offsets, staple, frozen, and the force and
            // torque written; boundary history where a sphere has any.
            bytes: bonds_per_sphere * (size_of::<Bond>() as f64 + 2.0 * 4.0)
                + v3
                + q
                + 2.0 * f
                + 2.0 * 2.0 * v3
                + 2.0 * v3
                + 2.0 * 4.0
                + 3.0 * 4.0
                + 4.0
                + 1.0
                + 2.0 * v3
                + walled * 2.0 * slots
                // Pair records: each listed pair's touching byte from both spheres, the
                // incoming index, and each touching pair's record from both.
                + listed * (2.0 + 4.0)
                + touching * 2.0 * 3.0 * v3,
            flops: bonds_per_sphere * (crate::bond::lanes::flops_per_bond() as f64 + 12.0)
                + 12.0
                + 6.0
                + 14.0,
            flops_source: "bonds counted (the kernel run on counting lanes) and 6 per record \
                           summed; gravity and drag 12, external 6, kick 14 by hand",
        },
    ]
}

/// Memory bandwidth of a STREAM triad (a = b + s·c) over arrays of `bytes_per_array` bytes on
/// all threads, the best of `repeats`, GB/s (24 bytes counted per element, as STREAM does).
pub fn triad_bandwidth(bytes_per_array: usize, repeats: usize) -> f64 {
    let n = (bytes_per_array / 8).max(1024);
    let (mut a, b, c) = (vec![0.0f64; n], vec![1.0f64; n], vec![2.0f64; n]);
    let mut best = f64::INFINITY;
    for r in 0..repeats.max(1) {
        let s = 0.5 + r as f64 * 1e-3;
        let t = Instant::now();
        a.par_chunks_mut(1 << 14)
            .zip(b.par_chunks(1 << 14))
            .zip(c.par_chunks(1 << 14))
            .for_each(|((a, b), c)| {
                for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                    *a = b + s * c;
                }
            });
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&a);
    24.0 * n as f64 / best / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bond_pass_moves_its_records_and_counts_its_flops() {
        let world = crate::bench::bench_world(crate::bench::BenchScene::Pluviation, 3, 1).unwrap();
        let passes = flexible_step_traffic(&world, 0, 0);
        let bonds = passes.iter().find(|p| p.pass == "bonds + gather").unwrap();
        let per_sphere = world.bonds.len() as f64 / world.particles.len() as f64;
        // 160-byte records, 53 bonds per 54 spheres, and the spheres' own arrays.
        assert!((per_sphere - 53.0 / 54.0).abs() < 1e-12);
        let records = per_sphere * 160.0;
        assert!(
            bonds.bytes > records + 100.0 && bonds.bytes < records + 400.0,
            "{}",
            bonds.bytes
        );
        // Two rotations, two quaternion products, the rotation vector: a few hundred flops.
        let kernel = crate::bond::lanes::flops_per_bond();
        assert!(kernel > 150 && kernel < 600, "{kernel}");
        assert!(bonds.flops > per_sphere * kernel as f64);
        // No pairs listed: the pair pass moves nothing, every other pass its sphere arrays.
        for p in &passes {
            assert_eq!(p.bytes > 0.0, p.pass != "pairs", "{p:?}");
        }
    }

    #[test]
    fn the_triad_measures_a_finite_bandwidth() {
        let gbs = triad_bandwidth(1 << 20, 3);
        assert!(gbs.is_finite() && gbs > 0.1, "{gbs}");
    }
}
