//! Spheres that touch: the overlapping pairs of spheres of different staples, found through a
//! uniform hash grid of the largest diameter (linear in spheres). The bed's structure and the
//! pluviation's check of hand-placed staples both ask it.

use nalgebra::Vector3;
use std::collections::HashMap;

/// Pairs `(i, j)`, `i < j`, of spheres closer than the sum of their radii whose staples differ
/// (`owner[i] != owner[j]`), ascending. A uniform grid of the largest diameter finds them.
pub fn touching_pairs(position: &[Vector3<f64>], radius: &[f64], owner: &[u32]) -> Vec<(u32, u32)> {
    let cell = 2.0 * radius.iter().copied().fold(0.0, f64::max);
    if position.is_empty() || cell <= 0.0 {
        return Vec::new();
    }
    let key = |p: &Vector3<f64>| {
        let c = |x: f64| (x / cell).floor() as i64;
        (c(p.x), c(p.y), c(p.z))
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, p) in position.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i as u32);
    }
    let mut pairs = Vec::new();
    for (i, p) in position.iter().enumerate() {
        let (x, y, z) = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&(x + dx, y + dy, z + dz)) else {
                        continue;
                    };
                    for &j in list {
                        let j_us = j as usize;
                        if j_us <= i || owner[j_us] == owner[i] {
                            continue;
                        }
                        let reach = radius[i] + radius[j_us];
                        if (position[j_us] - p).norm_squared() < reach * reach {
                            pairs.push((i as u32, j));
                        }
                    }
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_overlapping_spheres_of_different_staples_touch() {
        let r = 0.5;
        // Staple 0: spheres 0, 1 (touching each other, which does not count); staple 1:
        // sphere 2 overlapping sphere 1 only; staple 2: sphere 3 at exactly one diameter from
        // sphere 2 (exactly, in binary: not overlapping), sphere 4 far away, in a cell of its own.
        let position = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.875, 0.0, 0.0),
            Vector3::new(1.75, 0.0, 0.0),
            Vector3::new(2.75, 0.0, 0.0),
            Vector3::new(-40.0, 7.0, 3.0),
        ];
        let radius = vec![r; 5];
        let owner = vec![0, 0, 1, 2, 2];
        assert_eq!(touching_pairs(&position, &radius, &owner), vec![(1, 2)]);
        // Moved 1 % closer, sphere 3 overlaps sphere 2 as well.
        let mut closer = position.clone();
        closer[3].x = 2.74;
        assert_eq!(
            touching_pairs(&closer, &radius, &owner),
            vec![(1, 2), (2, 3)]
        );
    }

    #[test]
    fn a_grid_finds_what_every_pair_tested_finds() {
        // Spheres on a jittered lattice spanning many cells, negative coordinates included,
        // against the O(n²) test.
        let mut position = Vec::new();
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..400 {
            let (a, b, c) = ((k % 8) as f64, ((k / 8) % 8) as f64, (k / 64) as f64);
            position.push(Vector3::new(
                a - 4.0 + 0.6 * next(),
                b - 4.0 + 0.6 * next(),
                c - 3.0 + 0.6 * next(),
            ));
        }
        let radius: Vec<f64> = (0..400).map(|_| 0.45 + 0.1 * next()).collect();
        let owner: Vec<u32> = (0..400).map(|k| k / 3).collect();
        let mut brute = Vec::new();
        for i in 0..400 {
            for j in i + 1..400 {
                let reach: f64 = radius[i] + radius[j];
                if owner[i] != owner[j]
                    && (position[j] - position[i]).norm_squared() < reach * reach
                {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert!(brute.len() > 100, "the lattice touches: {}", brute.len());
        assert_eq!(touching_pairs(&position, &radius, &owner), brute);
    }
}
