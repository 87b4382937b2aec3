//! The per-sphere gather of the sphere path, and the staple-aligned chunks in which a flexible
//! step evaluates its bonds right before gathering them (issue 20).
//!
//! Evaluated in a pass of their own, the bonds' records (80 B each) go out to memory and come
//! back for the gather. A chunk of whole staples owns every bond between its spheres, so one
//! task can evaluate its chunk's bonds into a small per-thread buffer that stays in cache,
//! gather them, and kick its spheres, without touching another task's spheres: a bond never
//! joins two staples. The sums are those of the separate passes, bit for bit (each sphere adds
//! the same records in the same order).

use super::PairOut;
use super::walls::{SphereMotion, WallOut, boundary_forces};
use crate::bond::{Bond, BondForce};
use crate::contact::{ContactLaw, PairEffective};
use crate::world::{WALL_SLOTS, WallSlot};
use nalgebra::Vector3;

/// Spheres a chunk holds at least (whole staples, so up to one staple more; the last chunk may
/// hold fewer): its bond records (~40 kB) stay in a core's cache between the kernel and the
/// gather.
pub(super) const GATHER_CHUNK_SPHERES: u32 = 512;

/// A run of whole staples: its spheres and the bonds between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GatherChunk {
    /// Sphere indices `spheres[0]..spheres[1]`.
    pub spheres: [u32; 2],
    /// Bond indices `bonds[0]..bonds[1]`: every bond of these spheres, and only theirs.
    pub bonds: [u32; 2],
}

/// Chunks of [`GATHER_CHUNK_SPHERES`] spheres or more (the last may be smaller) of whole
/// staples covering every sphere,
/// each with its bonds as one index range; `None` when the bonds are not laid out so (a bond
/// between two chunks, or one chunk's bonds interleaved with another's), and the bonds are then
/// evaluated in a pass of their own.
pub(super) fn gather_chunks(
    first_sphere: &[u32],
    spheres: usize,
    bonds: &[Bond],
    bond_first: &[u32],
    bond_entry: &[u32],
) -> Option<Vec<GatherChunk>> {
    if first_sphere.first() != Some(&0) || first_sphere.last() != Some(&(spheres as u32)) {
        return None;
    }
    let staples = first_sphere.len() - 1;
    let mut chunks = Vec::new();
    let mut k = 0;
    let mut next_bond = 0u32;
    while k < staples {
        let a = first_sphere[k];
        let mut end = k + 1;
        while end < staples && first_sphere[end] - a < GATHER_CHUNK_SPHERES {
            end += 1;
        }
        let b = first_sphere[end];
        let entries = &bond_entry[bond_first[a as usize] as usize..bond_first[b as usize] as usize];
        let (lo, hi) = entries.iter().fold((u32::MAX, 0), |(lo, hi), &e| {
            (lo.min(e >> 1), hi.max((e >> 1) + 1))
        });
        let range = if entries.is_empty() {
            [next_bond, next_bond]
        } else {
            [lo, hi]
        };
        let inside = |s: u32| (a..b).contains(&s);
        if !bonds[range[0] as usize..range[1] as usize]
            .iter()
            .all(|bond| inside(bond.i) && inside(bond.j))
        {
            return None;
        }
        next_bond = range[1];
        chunks.push(GatherChunk {
            spheres: [a, b],
            bonds: range,
        });
        k = end;
    }
    Some(chunks)
}

/// The pair records of an evaluation, as one sphere's gather reads them.
pub(super) struct PairRecords<'a> {
    /// `first[i]..first[i+1]`: the pairs whose first sphere is i.
    pub first: &'a [u32],
    /// `incoming_first[i]..incoming_first[i+1]` index `incoming_pair`: those whose second is i.
    pub incoming_first: &'a [u32],
    /// Pair indices grouped by second sphere, ascending.
    pub incoming_pair: &'a [u32],
    /// Per pair: whether it touches.
    pub touching: &'a [bool],
    /// Per pair: its force and torques.
    pub out: &'a [PairOut],
}

impl<'a> PairRecords<'a> {
    /// The records of the pairs `neighbors` lists (`first` the store's CSR offsets).
    pub fn listed(
        first: &'a [u32],
        neighbors: &'a crate::neighbor::NeighborList,
        touching: &'a [bool],
        out: &'a [PairOut],
    ) -> Self {
        PairRecords {
            first,
            incoming_first: &neighbors.incoming_first,
            incoming_pair: &neighbors.incoming_pair,
            touching,
            out,
        }
    }

    /// Adds sphere i's pair forces and torques to `f`, `tq`: as first sphere, then as second,
    /// each ascending (the fixed order of every gather).
    #[inline]
    pub fn add(&self, i: usize, f: &mut Vector3<f64>, tq: &mut Vector3<f64>) {
        for k in self.first[i] as usize..self.first[i + 1] as usize {
            if self.touching[k] {
                let o = &self.out[k];
                *f += o.force_i;
                *tq += o.torque_i;
            }
        }
        let incoming = self.incoming_first[i] as usize..self.incoming_first[i + 1] as usize;
        for &k in &self.incoming_pair[incoming] {
            if self.touching[k as usize] {
                let o = &self.out[k as usize];
                *f -= o.force_i;
                *tq += o.torque_j;
            }
        }
    }
}

/// What one sphere's gather writes.
pub(super) struct SphereOut<'a> {
    /// Its force, N.
    pub force: &'a mut Vector3<f64>,
    /// Its torque, N·m.
    pub torque: &'a mut Vector3<f64>,
    /// Its boundary-contact history.
    pub slots: &'a mut [WallSlot; WALL_SLOTS],
    /// Its boundary forces, per history slot, for the reactions.
    pub wall_out: &'a mut WallOut,
    /// Entries of `wall_out` in use.
    pub wall_count: &'a mut u8,
    /// Its velocity (read, then kicked), m/s.
    pub velocity: &'a mut Vector3<f64>,
    /// Its spin (read, then kicked), rad/s.
    pub spin: &'a mut Vector3<f64>,
}

/// A sphere's outputs as the gather's zipped iterators yield them.
type Zipped<'a> = (
    (
        (
            (
                (
                    (&'a mut Vector3<f64>, &'a mut Vector3<f64>),
                    &'a mut [WallSlot; WALL_SLOTS],
                ),
                &'a mut WallOut,
            ),
            &'a mut u8,
        ),
        &'a mut Vector3<f64>,
    ),
    &'a mut Vector3<f64>,
);

impl<'a> From<Zipped<'a>> for SphereOut<'a> {
    fn from(
        ((((((force, torque), slots), wall_out), wall_count), velocity), spin): Zipped<'a>,
    ) -> Self {
        SphereOut {
            force,
            torque,
            slots,
            wall_out,
            wall_count,
            velocity,
            spin,
        }
    }
}

/// Everything a sphere's gather reads besides its own outputs.
pub(super) struct Gather<'a> {
    /// Gravitational acceleration, m/s².
    pub gravity: Vector3<f64>,
    /// Drag rate, 1/s.
    pub drag: f64,
    /// Sphere centres, m.
    pub position: &'a [Vector3<f64>],
    /// Sphere radii, m.
    pub radius: &'a [f64],
    /// Sphere masses, kg.
    pub mass: &'a [f64],
    /// Sphere moments of inertia, kg·m².
    pub inertia: &'a [f64],
    /// Each sphere's staple.
    pub staple: &'a [u32],
    /// Frozen spheres are held at rest by the kick.
    pub frozen: &'a [bool],
    /// External loads, N and N·m.
    pub external: (&'a [Vector3<f64>], &'a [Vector3<f64>]),
    /// Bonds are summed (flexible staples).
    pub bonded: bool,
    /// Per sphere its bonds: `entry[first[i]..first[i+1]]`, bond index << 1 | role.
    pub bond_index: (&'a [u32], &'a [u32]),
    /// The evaluation's sphere-pair records.
    pub pairs: PairRecords<'a>,
    /// Per staple, the boundaries it reaches now and at the last evaluation.
    pub reach: (&'a [u64], &'a [u64]),
    /// The boundaries and their displacement and velocity now.
    pub boundaries: (
        &'a [crate::boundary::Boundary],
        &'a [(Vector3<f64>, Vector3<f64>)],
    ),
    /// Contact law and sphere–wall moduli.
    pub wall_law: (&'a ContactLaw, &'a PairEffective),
    /// Time, s.
    pub t: f64,
    /// Time step, s.
    pub dt: f64,
    /// The closing half kick, s (flexible steps).
    pub kick: Option<f64>,
    /// Per sphere the motion its boundary contacts see (velocity, spin), where not its own:
    /// the mean over a multi-rate step.
    pub contact_motion: Option<(&'a [Vector3<f64>], &'a [Vector3<f64>])>,
}

impl Gather<'_> {
    /// Sphere i's load: gravity and drag, external load, its bonds (`records[k − first_bond]`
    /// holds bond k), its pairs, its boundaries, in that order; then its kick, if any.
    #[inline(always)]
    pub fn sphere(&self, i: usize, o: SphereOut, records: &[BondForce], first_bond: usize) {
        let (m, inertia) = (self.mass[i], self.inertia[i]);
        let mut f = m * (self.gravity - self.drag * *o.velocity) + self.external.0[i];
        let mut tq = self.external.1[i] - (self.drag * inertia) * *o.spin;
        if self.bonded {
            let (first, entry) = self.bond_index;
            for &e in &entry[first[i] as usize..first[i + 1] as usize] {
                let r = &records[(e >> 1) as usize - first_bond];
                if e & 1 == 0 {
                    f -= r.force_j;
                    tq += r.torque_i;
                } else {
                    f += r.force_j;
                    tq += r.torque_j;
                }
            }
        }
        self.pairs.add(i, &mut f, &mut tq);
        let k = self.staple[i] as usize;
        let (reach, reach_before) = (self.reach.0[k], self.reach.1[k]);
        if reach | reach_before == 0 {
            // No boundary within reach, now or at the last evaluation, so no history to clear.
            *o.wall_count = 0;
            *o.force = f;
            *o.torque = tq;
        } else {
            let (v, w) = match self.contact_motion {
                Some((v, w)) => (v[i], w[i]),
                None => (*o.velocity, *o.spin),
            };
            let sphere = SphereMotion {
                x: self.position[i],
                v,
                w,
                r: self.radius[i],
                m,
            };
            let (fw, tw, n) = boundary_forces(
                &sphere,
                self.boundaries.0,
                reach,
                self.boundaries.1,
                o.slots,
                o.wall_out,
                self.wall_law.0,
                self.wall_law.1,
                self.t,
                self.dt,
            );
            *o.wall_count = n as u8;
            *o.force = f + fw;
            *o.torque = tq + tw;
        }
        if let Some(h) = self.kick {
            super::verlet::kick(
                o.velocity,
                o.spin,
                self.frozen[i],
                (&*o.force, &*o.torque),
                (m, inertia),
                h,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bond records of chains: staple k has `sizes[k]` spheres joined in a row.
    fn chains(sizes: &[u32]) -> (Vec<u32>, Vec<Bond>) {
        let mut first = vec![0u32];
        let mut bonds = Vec::new();
        let kin = crate::bond::BondKinematics {
            x_i: Vector3::zeros(),
            x_j: Vector3::x(),
            q_i: nalgebra::UnitQuaternion::identity(),
            q_j: nalgebra::UnitQuaternion::identity(),
            v_i: Vector3::zeros(),
            v_j: Vector3::zeros(),
            w_i: Vector3::zeros(),
            w_j: Vector3::zeros(),
        };
        let k = crate::bond::BondStiffness::for_wire(1.0, 1.0, 1.0, 1.0);
        for &n in sizes {
            let a = *first.last().unwrap();
            for s in a..a + n - 1 {
                bonds.push(Bond::at_rest(s, s + 1, &kin, k, k));
            }
            first.push(a + n);
        }
        (first, bonds)
    }

    /// The per-sphere bond index the stepper builds (ascending bond per sphere).
    fn index(spheres: usize, bonds: &[Bond]) -> (Vec<u32>, Vec<u32>) {
        let mut per: Vec<Vec<u32>> = vec![Vec::new(); spheres];
        for (k, b) in bonds.iter().enumerate() {
            per[b.i as usize].push((k as u32) << 1);
            per[b.j as usize].push((k as u32) << 1 | 1);
        }
        let mut first = vec![0u32];
        let mut entry = Vec::new();
        for p in per {
            entry.extend(p);
            first.push(entry.len() as u32);
        }
        (first, entry)
    }

    #[test]
    fn bonds_gathered_chunk_by_chunk_step_the_bits_of_a_pass_of_their_own() {
        use crate::bench::{BenchScene, bench_world};
        // 20 staples: two chunks, the walls touched, the bed falling and shaking.
        let mut chunked = bench_world(BenchScene::Vibration, 20, 3).unwrap();
        let mut separate = chunked.clone();
        let mut a = super::super::Stepper::new(&chunked);
        let mut b = super::super::Stepper::new(&separate);
        assert_eq!(a.gather_chunks.as_ref().map(|c| c.len()), Some(2));
        b.gather_chunks = None;
        b.bond_out
            .resize(separate.bonds.len(), BondForce::default());
        for _ in 0..4 {
            a.run(&mut chunked, 250);
            b.run(&mut separate, 250);
            assert_eq!(chunked.particles, separate.particles);
            assert_eq!(chunked.force, separate.force);
            assert_eq!(chunked.max_bond_strain, separate.max_bond_strain);
        }
        assert!(chunked.max_bond_strain > 0.0);
    }

    #[test]
    fn chunks_are_whole_staples_owning_their_bonds() {
        let sizes = vec![54; 25];
        let (first, bonds) = chains(&sizes);
        let n = *first.last().unwrap() as usize;
        let (bf, be) = index(n, &bonds);
        let chunks = gather_chunks(&first, n, &bonds, &bf, &be).expect("laid out by staple");
        // 512 spheres are 9.5 staples: chunks of 10 staples, the last of 5.
        assert_eq!(chunks.len(), 3);
        assert_eq!(chunks[0].spheres, [0, 540]);
        assert_eq!(chunks[0].bonds, [0, 530]);
        assert_eq!(chunks[2].spheres, [1080, 1350]);
        assert_eq!(chunks[2].bonds, [1060, 1325]);
        assert!(
            chunks
                .windows(2)
                .all(|w| w[0].spheres[1] == w[1].spheres[0] && w[0].bonds[1] == w[1].bonds[0])
        );
    }

    #[test]
    fn bonds_not_laid_out_by_staple_take_their_own_pass() {
        let (first, mut bonds) = chains(&[300, 300, 300]);
        let n = 900;
        // A bond between the first and the last staple (not a staple's own).
        bonds.push(bonds[0]);
        bonds.last_mut().unwrap().j = 899;
        let (bf, be) = index(n, &bonds);
        assert_eq!(gather_chunks(&first, n, &bonds, &bf, &be), None);
        // Lone spheres (one-sphere staples) have no bonds and are chunked all the same.
        let (first, bonds) = chains(&[1; 600]);
        let (bf, be) = index(600, &bonds);
        let chunks = gather_chunks(&first, 600, &bonds, &bf, &be).unwrap();
        assert_eq!(chunks.len(), 2);
        assert!(chunks.iter().all(|c| c.bonds[0] == c.bonds[1]));
        // Staples that do not cover the spheres: no chunks.
        assert_eq!(gather_chunks(&[0, 10], 20, &[], &vec![0; 21], &[]), None);
    }
}
