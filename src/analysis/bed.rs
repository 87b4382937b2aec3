//! The structure of a bed, as the paired rigid-against-flexible study compares it: height,
//! packing fraction and how the staples touch (sphere contacts and touching staples per staple).

use crate::World;
use crate::geometry::touching::touching_pairs;

/// Structure of one stored bed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BedStructure {
    /// Height below which 95 % of the sphere tops lie, m (as the pluviation records it).
    pub height_m: f64,
    /// Sphere volume over floor area × height.
    pub packing_fraction: f64,
    /// Overlapping sphere pairs of different staples, counted once per staple of the pair,
    /// per staple (two sphere pairs between the same two staples count twice).
    pub sphere_contacts_per_staple: f64,
    /// Distinct other staples touched (any sphere pair overlapping), per staple.
    pub staples_touched_per_staple: f64,
}

/// Structure of `world`'s bed in a box of floor area `floor_area_m2`.
pub fn bed_structure(world: &World, floor_area_m2: f64) -> BedStructure {
    let p = &world.particles;
    let st = &world.staples;
    // Every sphere's staple (an unbonded sphere is a staple of its own).
    let owner = &p.staple;
    let pairs = touching_pairs(&p.position, &p.radius, owner);
    let mut touched: Vec<(u32, u32)> = pairs
        .iter()
        .map(|&(i, j)| {
            let (a, b) = (owner[i as usize], owner[j as usize]);
            (a.min(b), a.max(b))
        })
        .collect();
    touched.sort_unstable();
    touched.dedup();
    let staples = st.len().max(1) as f64;
    let height = crate::stage::settle::bed_height(world);
    let solid: f64 = p
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    BedStructure {
        height_m: height,
        packing_fraction: solid / (floor_area_m2 * height),
        sphere_contacts_per_staple: 2.0 * pairs.len() as f64 / staples,
        staples_touched_per_staple: 2.0 * touched.len() as f64 / staples,
    }
}
