//! Cell list + Verlet neighbour list with a skin, carrying contact history across rebuilds.
//!
//! Pairs (i < j) of spheres of *different* staples within r_i + r_j + skin are listed. Spheres of
//! one staple never touch each other: consecutive ones overlap by construction (spacing = diameter)
//! and are joined by a bond, and non-consecutive ones could only meet if a staple folded back on
//! itself, which the bond stiffness (E·l²/(m·g) = 1e8) rules out under the loads of the protocol.
//! The list is rebuilt only when the two staples that moved most since the last build, relative
//! to the mean displacement, have together moved more than the skin, which guarantees no
//! touching pair is missing in between (and a bed moving as a block does not rebuild). Rigid
//! staples bound that displacement per body from four backbone vertices instead of 54 spheres.

use crate::parallel::for_each_segment_mut;
use crate::rigid::RigidBodies;
use crate::world::{ContactStore, Particles, Staples};
use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Spheres per task of the pair search: large enough that a task's buffer amortises, small
/// enough that 54,000 spheres make dozens of tasks.
const REBUILD_CHUNK: usize = 1024;

/// Scratch memory of the neighbour search; holds no physical state.
#[derive(Debug, Default)]
pub struct NeighborList {
    reference: Vec<Vector3<f64>>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    cell_of: Vec<u32>,
    counts: Vec<u32>,
    old_first: Vec<u32>,
    old_partner: Vec<u32>,
    old_shear: Vec<Vector3<f64>>,
    /// First sphere of each listed pair (the CSR row, expanded).
    pub pair_first: Vec<u32>,
    /// `incoming_first[j]..incoming_first[j+1]` index `incoming_pair`: pairs whose second sphere is j.
    pub incoming_first: Vec<u32>,
    /// Pair indices, grouped by second sphere, ascending within each group.
    pub incoming_pair: Vec<u32>,
    grid: Grid,
    /// Per staple, its summed displacement since the last build (scratch of the rebuild test).
    staple_shift: Vec<Vector3<f64>>,
    /// Per chunk of [`REBUILD_CHUNK`] spheres, its listed partners (scratch of the rebuild).
    chunk_partners: Vec<Vec<u32>>,
    /// Rigid staples: each body at the last build (empty otherwise).
    body_reference: Vec<BodyReference>,
    /// Per body, how far it moved since the last build (scratch of the rebuild test).
    moves: Vec<f64>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    built: bool,
}

/// A rigid body as a list was built: what its rebuild test measures from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyReference {
    centre: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
    /// Its backbone vertices in the world, m.
    vertices: [Vector3<f64>; 4],
}

/// Every body of `b` as it is now, the reference of a later [`largest_body_moves`] (empty
/// when the bodies have no bounds).
pub(crate) fn body_references(b: &RigidBodies, out: &mut Vec<BodyReference>) {
    out.clear();
    if b.bounds.len() != b.len() {
        return;
    }
    out.extend((0..b.len()).map(|k| {
        let (x, q) = (b.position[k], b.orientation[k]);
        BodyReference {
            centre: x,
            orientation: q,
            vertices: b.bounds[k]
                .vertices
                .map(|v| x + q.transform_vector(&b.offset[v as usize])),
        }
    }));
}

/// The two largest bounds, over the bodies, on how far any sphere of a body has moved since
/// `reference`, relative to the mean centre displacement u. A sphere at body offset o moves by
/// |ΔX − u + (R − R₀)·o|: convex in o, so along each straight piece of the backbone its
/// largest value is at a vertex. A sphere off the backbone by at most δ adds at most
/// ‖R − R₀‖·δ = 2·sin(φ/2)·δ, with φ the angle turned since the build (2·sin(φ/2) is twice
/// the length of the vector part of q₀⁻¹q). The bound is never below the true displacement,
/// so a list with a skin above the sum of the two still holds every pair it must. The two
/// largest are exact whatever the split, so any thread count agrees.
pub(crate) fn largest_body_moves(
    reference: &[BodyReference],
    b: &RigidBodies,
    bounds: &mut Vec<f64>,
) -> (f64, f64) {
    body_moves(reference, b, bounds);
    bounds
        .par_iter()
        .with_min_len(64)
        .map(|&m| (m, 0.0))
        .reduce(|| (0.0, 0.0), top_two)
}

/// Per body, the bound of [`largest_body_moves`] on how far its spheres have moved since
/// `reference` relative to the mean centre displacement, m, into `out`.
pub(crate) fn body_moves(reference: &[BodyReference], b: &RigidBodies, out: &mut Vec<f64>) {
    let shift = b
        .position
        .iter()
        .zip(reference)
        .map(|(x, r)| x - r.centre)
        .sum::<Vector3<f64>>()
        / b.len().max(1) as f64;
    (0..b.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|k| {
            let (r, bounds) = (&reference[k], &b.bounds[k]);
            if bounds.reach <= 0.0 {
                return 0.0;
            }
            let (x, q) = (&b.position[k], &b.orientation[k]);
            let vertices = (0..4)
                .map(|c| {
                    let o = &b.offset[bounds.vertices[c] as usize];
                    (x + q.transform_vector(o) - r.vertices[c] - shift).norm()
                })
                .fold(0.0, f64::max);
            let turn = (r.orientation.inverse() * q).into_inner().imag().norm();
            vertices + 2.0 * turn * bounds.off_backbone
        })
        .collect_into_vec(out);
}

/// The two largest of two (largest, second) pairs.
pub(crate) fn top_two(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let mut v = [a.0, a.1, b.0, b.1];
    v.sort_by(|x, y| y.total_cmp(x));
    (v[0], v[1])
}

#[derive(Debug, Default, Clone, Copy)]
struct Grid {
    origin: Vector3<f64>,
    inv_cell: f64,
    dims: [usize; 3],
}

impl Grid {
    fn cell_coords(&self, x: &Vector3<f64>) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let k = ((x[a] - self.origin[a]) * self.inv_cell).floor();
            c[a] = (k.max(0.0) as usize).min(self.dims[a] - 1);
        }
        c
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }
}

impl NeighborList {
    /// True when the list must be rebuilt before forces are computed.
    ///
    /// With `bodies` (rigid staples) the test runs per body instead of per sphere, from
    /// four backbone vertices each (see `largest_body_moves`).
    pub fn needs_rebuild(
        &mut self,
        positions: &[Vector3<f64>],
        staples: &Staples,
        skin: f64,
        bodies: Option<&RigidBodies>,
    ) -> bool {
        if !self.built || self.reference.len() != positions.len() {
            return true;
        }
        match bodies {
            Some(b) if self.body_reference.len() == b.len() && b.bounds.len() == b.len() => {
                return self.bodies_moved_past(b, skin);
            }
            Some(_) => {}
            // Flexible steps move spheres off any rigid motion: the bodies recorded at the
            // last build no longer measure them (a later rigid phase starts per sphere).
            None => self.body_reference.clear(),
        }
        // A pair's distance changes by |Δx_i − Δx_j| ≤ |Δx_i − u| + |Δx_j − u| for any common
        // shift u, and only spheres of different staples pair up. So with u the bed's mean
        // displacement (a vibrating bed moves as a block), rebuild once the two staples that
        // moved most relative to it add up to the skin.
        let reference = &self.reference;
        // Per-staple sums, then a sequential total: the same bits for any thread count.
        (0..staples.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|k| {
                staples
                    .spheres(k)
                    .map(|i| positions[i] - reference[i])
                    .sum()
            })
            .collect_into_vec(&mut self.staple_shift);
        let shift = self.staple_shift.iter().sum::<Vector3<f64>>() / positions.len().max(1) as f64;
        let largest = |k: usize| {
            staples
                .spheres(k)
                .map(|i| (positions[i] - reference[i] - shift).norm_squared())
                .fold(0.0, f64::max)
        };
        let (first, second) = (0..staples.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|k| (largest(k), 0.0))
            .reduce(|| (0.0, 0.0), top_two);
        first.sqrt() + second.sqrt() > skin
    }

    /// The rebuild test of rigid staples, one body at a time rather than one sphere (see
    /// [`largest_body_moves`]).
    fn bodies_moved_past(&mut self, b: &RigidBodies, skin: f64) -> bool {
        let (first, second) = largest_body_moves(&self.body_reference, b, &mut self.moves);
        // 1 pm covers the round-off of placing spheres from their bodies.
        first + second + 1e-12 > skin
    }

    /// Rebuilds the pair list in `store`, carrying each surviving pair's history; `bodies`
    /// (rigid staples) become the reference of the next per-body rebuild test.
    pub fn rebuild(
        &mut self,
        p: &Particles,
        skin: f64,
        store: &mut ContactStore,
        bodies: Option<&RigidBodies>,
    ) {
        let n = p.len();
        if !self.begin(n, Some(&p.position), store, bodies) {
            return;
        }
        self.bin(p, skin);

        let grid = self.grid;
        let (cell_start, cell_items) = (&self.cell_start, &self.cell_items);
        let visit = |i: usize, f: &mut dyn FnMut(u32)| {
            let xi = p.position[i];
            let c = grid.cell_coords(&xi);
            for dz in -1i64..=1 {
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let cc = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if (0..3).any(|a| cc[a] < 0 || cc[a] >= grid.dims[a] as i64) {
                            continue;
                        }
                        let cell = grid.index([cc[0] as usize, cc[1] as usize, cc[2] as usize]);
                        for &j in
                            &cell_items[cell_start[cell] as usize..cell_start[cell + 1] as usize]
                        {
                            let ju = j as usize;
                            if ju <= i || p.staple[ju] == p.staple[i] {
                                continue;
                            }
                            let cut = p.radius[i] + p.radius[ju] + skin;
                            if (p.position[ju] - xi).norm_squared() < cut * cut {
                                f(j);
                            }
                        }
                    }
                }
            }
        };

        // One visit per sphere: each fixed chunk of spheres lists its pairs into its own
        // buffer (sphere order, each sphere's partners sorted), then the buffers are laid end
        // to end. Chunk bounds do not depend on the thread count, so neither does the list.
        self.counts.clear();
        self.counts.resize(n, 0);
        let chunks = n.div_ceil(REBUILD_CHUNK);
        self.chunk_partners.resize_with(chunks, Vec::new);
        self.chunk_partners
            .par_iter_mut()
            .zip(self.counts.par_chunks_mut(REBUILD_CHUNK))
            .enumerate()
            .for_each(|(c, (buffer, counts))| {
                buffer.clear();
                for (k, count) in counts.iter_mut().enumerate() {
                    let start = buffer.len();
                    visit(c * REBUILD_CHUNK + k, &mut |j| buffer.push(j));
                    buffer[start..].sort_unstable();
                    *count = (buffer.len() - start) as u32;
                }
            });
        self.install(n, chunks, store);
    }

    /// The rebuild of the segment contact path ([`crate::step`]) for `n` spheres: `list` fills
    /// the per-sphere counts (`counts`, one per sphere) and the partner buffers laid end to end
    /// in sphere order (each sphere's partners ascending), and returns how many buffers it
    /// used; history is carried as by [`NeighborList::rebuild`]. The segment path tests its
    /// lists itself, so this list keeps no reference to test from (a later
    /// [`NeighborList::needs_rebuild`] says rebuild).
    pub(crate) fn rebuild_listed(
        &mut self,
        n: usize,
        store: &mut ContactStore,
        list: impl FnOnce(&mut Vec<Vec<u32>>, &mut [u32]) -> usize,
    ) {
        if !self.begin(n, None, store, None) {
            return;
        }
        self.counts.clear();
        self.counts.resize(n, 0);
        let chunks = list(&mut self.chunk_partners, &mut self.counts);
        self.install(n, chunks, store);
    }

    /// Starts a rebuild of `n` spheres: the reference positions and bodies of the next rebuild
    /// test (none: the list is not to be tested), the old lists kept aside for their history.
    /// False (and an empty list) when there are no spheres.
    fn begin(
        &mut self,
        n: usize,
        positions: Option<&[Vector3<f64>]>,
        store: &mut ContactStore,
        bodies: Option<&RigidBodies>,
    ) -> bool {
        self.rebuilds += 1;
        self.built = positions.is_some();
        self.reference.clear();
        self.reference.extend_from_slice(positions.unwrap_or(&[]));
        self.body_reference.clear();
        if let Some(b) = bodies {
            body_references(b, &mut self.body_reference);
        }
        std::mem::swap(&mut self.old_first, &mut store.first);
        std::mem::swap(&mut self.old_partner, &mut store.partner);
        std::mem::swap(&mut self.old_shear, &mut store.shear);
        if self.old_first.len() != n + 1 {
            // A world whose sphere count changed has no history to carry.
            self.old_first.clear();
            self.old_first.resize(n + 1, 0);
            self.old_partner.clear();
            self.old_shear.clear();
        }
        store.first.clear();
        store.first.resize(n + 1, 0);
        if n == 0 {
            store.partner.clear();
            store.shear.clear();
            self.pair_first.clear();
            self.incoming_first.clear();
            self.incoming_first.push(0);
            self.incoming_pair.clear();
            return false;
        }
        true
    }

    /// Lays the first `chunks` partner buffers into `store` as CSR (with `counts` per
    /// sphere), carries the history of surviving pairs and indexes the pairs by second sphere.
    fn install(&mut self, n: usize, chunks: usize, store: &mut ContactStore) {
        for i in 0..n {
            store.first[i + 1] = store.first[i] + self.counts[i];
        }
        let total = store.first[n] as usize;
        store.partner.clear();
        store.partner.reserve(total);
        for buffer in &self.chunk_partners[..chunks] {
            store.partner.extend_from_slice(buffer);
        }

        // Carry history: both old and new segments of sphere i are sorted by partner.
        store.shear.clear();
        store.shear.resize(total, Vector3::zeros());
        let (old_first, old_partner, old_shear) =
            (&self.old_first, &self.old_partner, &self.old_shear);
        let partner = &store.partner;
        let first = &store.first;
        for_each_segment_mut(&mut store.shear, first, |i, seg| {
            let old = old_first[i] as usize..old_first[i + 1] as usize;
            let (op, os) = (&old_partner[old.clone()], &old_shear[old]);
            let new = &partner[first[i] as usize..first[i + 1] as usize];
            let mut o = 0;
            for (k, j) in new.iter().enumerate() {
                while o < op.len() && op[o] < *j {
                    o += 1;
                }
                if o < op.len() && op[o] == *j {
                    seg[k] = os[o];
                }
            }
        });

        self.pair_first.clear();
        self.pair_first.resize(total, 0);
        for_each_segment_mut(&mut self.pair_first, &store.first, |i, seg| {
            seg.fill(i as u32)
        });

        // Incoming lists by counting sort over pairs in ascending order.
        self.incoming_first.clear();
        self.incoming_first.resize(n + 1, 0);
        for &j in &store.partner {
            self.incoming_first[j as usize + 1] += 1;
        }
        for j in 0..n {
            self.incoming_first[j + 1] += self.incoming_first[j];
        }
        self.incoming_pair.clear();
        self.incoming_pair.resize(total, 0);
        self.counts.iter_mut().for_each(|c| *c = 0);
        for (k, &j) in store.partner.iter().enumerate() {
            let j = j as usize;
            self.incoming_pair[(self.incoming_first[j] + self.counts[j]) as usize] = k as u32;
            self.counts[j] += 1;
        }
    }

    fn bin(&mut self, p: &Particles, skin: f64) {
        let n = p.len();
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in &p.position {
            lo = lo.inf(x);
            hi = hi.sup(x);
        }
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let extent = hi - lo;
        let mut cell = 2.0 * r_max + skin;
        // Keep the grid near one cell per sphere, even if a few spheres fly far away.
        let max_cells = (4 * n).max(27) as f64;
        while (0..3)
            .map(|a| (extent[a] / cell).floor() + 1.0)
            .product::<f64>()
            > max_cells
        {
            cell *= 1.5;
        }
        let dims = [0, 1, 2].map(|a| ((extent[a] / cell).floor() as usize + 1).max(1));
        self.grid = Grid {
            origin: lo,
            inv_cell: 1.0 / cell,
            dims,
        };
        let ncell = dims[0] * dims[1] * dims[2];
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        let grid = self.grid;
        self.cell_of.extend(
            p.position
                .iter()
                .map(|x| grid.index(grid.cell_coords(x)) as u32),
        );
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        self.counts.clear();
        self.counts.resize(ncell, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let c = c as usize;
            self.cell_items[(self.cell_start[c] + self.counts[c]) as usize] = i as u32;
            self.counts[c] += 1;
        }
    }
}
