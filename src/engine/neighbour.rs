//! Neighbour search: a hierarchical cell grid (one level per factor 2 in radius, as MercuryDPM's
//! HGrid) feeding Verlet lists with a skin, with contact history carried across rebuilds.
//!
//! Why a hierarchy: with alpha = 9.5 a uniform grid sized by the largest particle holds ~100 small
//! particles per cell (2D), so every small particle would test ~900 candidates. Here a particle
//! is binned in its own level, tests its own level with the forward half of a 3^d stencil (the
//! particles after it in its own cell, all of the forward neighbour cells) and every finer level
//! over the box its reach covers, so each pair is found once: a same-level pair by the member met
//! first, a cross-level pair by its larger member. The candidates' positions and radii are read
//! from a copy in cell order (contiguous runs per row of cells), not through the index.
//!
//! Determinism: pairs are sorted by (i, j). Particle i's forces are gathered in pair order: first
//! the pairs (a, i) with a < i, where i is the second member, then its own pairs (i, b), which are
//! the contiguous run `pair_start[i]..pair_start[i + 1]` of the sorted list, then its walls; the
//! sum is the same whatever the thread count. The three runs are merged into one list per particle
//! (`gather`), so that the integrator walks one short loop per particle, not three: each loop's
//! exit is a mispredicted branch, and those were a third of the gather's cost.
//!
//! Parallel rebuild: the search (with the wall candidates), the per-particle sorts and the
//! filling of the gather lists run in fixed chunks of particles, each on a thread of its own; only
//! the two counting sorts and the offsets' prefix sums are serial. The lists do not depend on the
//! split: each chunk's part of them is fixed by the offsets.

use crate::dim::{Dim, Linear};
use crate::engine::walls::Wall;
use rayon::prelude::*;

/// A chunk's candidate pairs (particle, particle) or (particle, wall).
type Candidates = Vec<(u32, u32)>;

/// Flag of a [`NeighbourList::gather`] entry: the particle is the pair's second member.
pub const SECOND: u32 = 1 << 31;

#[derive(Clone, Debug)]
struct Level {
    cell: f64,
    r_max: f64,
    lo: [f64; 3],
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Level {
    #[inline]
    fn coord(&self, x: f64, k: usize) -> usize {
        let c = ((x - self.lo[k]) / self.cell).floor();
        (c.max(0.0) as usize).min(self.dims[k] - 1)
    }
    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

/// The Verlet lists. Its fields are the engine's alone: the force and motion passes index
/// particles and slots through them without bounds checks, which is sound because only
/// [`NeighbourList::rebuild`] writes them (pair indices below `n_particles`, gather ranges inside
/// `gather`, gather entries below the slot count). Readers get slices.
#[derive(Clone, Debug)]
pub struct NeighbourList<D: Dim> {
    /// Candidate pairs (i < j) within r_i + r_j + skin at the last rebuild, sorted.
    pub(super) pairs: Vec<(u32, u32)>,
    /// Tangential spring per pair (force on i); empty when the law keeps no history.
    pub(super) shear: Vec<D::Vec>,
    /// Pairs with i as first member: pairs[pair_start[i]..pair_start[i + 1]] (sorted by j).
    pub(super) pair_start: Vec<u32>,
    /// Every force slot acting on particle i, in gather order: gather[gather_start[i]..gather_start[i + 1]].
    /// An entry is a slot index (pair k, or `pairs.len()` + wall candidate k) with [`SECOND`] set
    /// when i is the pair's second member (the slot holds the force on the first: i takes minus it).
    pub(super) gather_start: Vec<u32>,
    pub(super) gather: Vec<u32>,
    /// Particle count at the last rebuild: the pair indices are valid for exactly this many.
    pub(super) n_particles: usize,
    /// Particle-wall candidates (particle, wall), sorted by particle then wall.
    pub(super) wall_pairs: Vec<(u32, u32)>,
    pub(super) wall_shear: Vec<D::Vec>,
    pub(super) wall_start: Vec<u32>,
    /// Positions at the last rebuild (Verlet displacement test).
    pub(super) ref_pos: Vec<D::Vec>,
    pub(super) ref_wall: Vec<D::Vec>,
    pub(super) skin: f64,
    pub(super) rebuilds: u64,
    level_of: Vec<u8>,
    /// The particles of each level, in index order (radii, hence levels, never change).
    members: Vec<Vec<u32>>,
    levels: Vec<Level>,
    /// Each particle's place in its level's `items`.
    slot: Vec<u32>,
    keep_history: bool,
}

impl<D: Dim> NeighbourList<D> {
    pub fn new(radius: &[f64], skin: f64) -> Self {
        Self::with_grid(radius, skin, true)
    }

    /// `hierarchical = false` bins everyone in one grid sized by the largest particle (kept to
    /// measure what the hierarchy buys: `bimix bench --uniform-grid`).
    pub fn with_grid(radius: &[f64], skin: f64, hierarchical: bool) -> Self {
        // Levels: particle i goes to level floor(log2(r_i / r_min)); empty levels are dropped.
        let r_min = radius.iter().cloned().fold(f64::INFINITY, f64::min);
        let raw: Vec<usize> = radius
            .iter()
            .map(|&r| if hierarchical { ((r / r_min).log2().floor().max(0.0) as usize).min(30) } else { 0 })
            .collect();
        let mut used: Vec<usize> = raw.clone();
        used.sort_unstable();
        used.dedup();
        let level_of: Vec<u8> = raw.iter().map(|l| used.binary_search(l).unwrap() as u8).collect();
        let mut levels: Vec<Level> = used
            .iter()
            .map(|_| Level { cell: 0.0, r_max: 0.0, lo: [0.0; 3], dims: [1; 3], start: vec![], items: vec![] })
            .collect();
        for (i, &l) in level_of.iter().enumerate() {
            levels[l as usize].r_max = levels[l as usize].r_max.max(radius[i]);
        }
        for l in &mut levels {
            l.cell = 2.0 * l.r_max + skin;
        }
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); levels.len()];
        for (i, &l) in level_of.iter().enumerate() {
            members[l as usize].push(i as u32);
        }
        NeighbourList {
            pairs: vec![],
            shear: vec![],
            pair_start: vec![0; radius.len() + 1],
            gather_start: vec![0; radius.len() + 1],
            gather: vec![],
            n_particles: 0,
            wall_pairs: vec![],
            wall_shear: vec![],
            wall_start: vec![0; radius.len() + 1],
            ref_pos: vec![],
            ref_wall: vec![],
            skin,
            rebuilds: 0,
            level_of,
            members,
            slot: vec![0; radius.len()],
            levels,
            keep_history: false,
        }
    }

    /// Candidate pairs (i < j) at the last rebuild, sorted.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }
    /// Particle-wall candidates (particle, wall) at the last rebuild.
    pub fn wall_pairs(&self) -> &[(u32, u32)] {
        &self.wall_pairs
    }
    /// Tangential spring per pair (force on i); empty when the law keeps no history.
    pub fn shear(&self) -> &[D::Vec] {
        &self.shear
    }
    /// Particle count at the last rebuild.
    pub fn n_particles(&self) -> usize {
        self.n_particles
    }
    /// Verlet skin (m): the lists hold the pairs within r_i + r_j + skin.
    pub fn skin(&self) -> f64 {
        self.skin
    }
    /// How many times the lists were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// Heap bytes held (capacities), for the memory report of `bimix bench --scaling`.
    pub fn heap_bytes(&self) -> usize {
        let v = std::mem::size_of::<D::Vec>();
        self.pairs.capacity() * 8
            + self.shear.capacity() * v
            + (self.pair_start.capacity() + self.gather_start.capacity() + self.gather.capacity()) * 4
            + self.wall_pairs.capacity() * 8
            + self.wall_shear.capacity() * v
            + self.wall_start.capacity() * 4
            + (self.ref_pos.capacity() + self.ref_wall.capacity()) * v
            + self.level_of.capacity()
            + self.members.iter().map(|m| m.capacity() * 4).sum::<usize>()
            + self.slot.capacity() * 4
            + self.levels.iter().map(|l| (l.start.capacity() + l.items.capacity()) * 4).sum::<usize>()
    }

    /// Whether some particle or wall has moved far enough that a contact could be missed.
    pub fn needs_rebuild(&self, max_disp: f64, walls: &[Wall<D>]) -> bool {
        if self.ref_pos.is_empty() || self.ref_wall.len() != walls.len() {
            return true;
        }
        let wall_disp = walls
            .iter()
            .zip(&self.ref_wall)
            .map(|(w, r)| (w.origin - *r).norm())
            .fold(0.0, f64::max);
        2.0 * max_disp >= self.skin || max_disp + wall_disp >= self.skin
    }

    /// Rebuild the lists; with `keep_history`, tangential springs of surviving pairs are kept.
    pub fn rebuild(&mut self, pos: &[D::Vec], radius: &[f64], walls: &[Wall<D>], keep_history: bool) {
        let n = pos.len();
        assert_eq!(radius.len(), n, "a radius for every position");
        let packed = self.bin(pos, radius);
        let skin = self.skin;
        let grid = Grid { levels: &self.levels, level_of: &self.level_of, packed: &packed, slot: &self.slot };
        // Search in fixed chunks of particles, one buffer per chunk; each pair is found once (see
        // `search`), as (min, max). The same task lists its particles' wall candidates: every
        // particle within reach of a wall it can touch.
        let (found, wall_found): (Vec<Candidates>, Vec<Candidates>) = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = chunk_range(c, n);
                (search_chunk::<D>(&grid, range.clone(), pos, radius, skin), wall_candidates(walls, range, pos, radius, skin))
            })
            .unzip();
        // Sorted by (i, j) with a counting sort on i (the CSR of own pairs) and a sort of each
        // particle's few j: the same list as a comparison sort, in linear time.
        let (pair_start, mut pairs) = bucket(n, found.iter().flatten().map(|&(a, b)| (a, (a, b))));
        chunk_runs(&mut pairs, &pair_start).into_par_iter().enumerate().for_each(|(c, run)| {
            let base = pair_start[c * CHUNK] as usize;
            for i in chunk_range(c, n) {
                sort_by_second(&mut run[pair_start[i] as usize - base..pair_start[i + 1] as usize - base]);
            }
        });

        // Carry tangential springs over by a merge join of the two sorted lists.
        let shear = if keep_history {
            carry(&self.pairs, &self.shear, &pairs, self.keep_history)
        } else {
            Vec::new()
        };

        // Own pairs are runs of the sorted list; pairs as second member, in pair order.
        let (as_second_start, as_second) = bucket(n, pairs.iter().enumerate().map(|(k, &(_, b))| (b, k as u32)));

        // Wall candidates, the chunks' lists laid end to end.
        let wall_pairs = wall_found.concat();
        let mut wall_start = vec![0u32; n + 1];
        for &(i, _) in &wall_pairs {
            wall_start[i as usize + 1] += 1;
        }
        for i in 0..n {
            wall_start[i + 1] += wall_start[i];
        }
        let wall_shear = if keep_history {
            carry(&self.wall_pairs, &self.wall_shear, &wall_pairs, self.keep_history)
        } else {
            Vec::new()
        };
        assert!(pairs.len() + wall_pairs.len() < SECOND as usize, "more than 2^31 contact candidates");
        // A particle's list is its three runs, so its offset is the sum of the three offsets, and
        // the chunks fill their parts of the list in parallel.
        let gather_start: Vec<u32> = (0..=n).map(|i| as_second_start[i] + pair_start[i] + wall_start[i]).collect();
        let mut gather = vec![0u32; gather_start[n] as usize];
        let np = pairs.len() as u32;
        chunk_runs(&mut gather, &gather_start).into_par_iter().enumerate().for_each(|(c, run)| {
            let base = gather_start[c * CHUNK];
            for i in chunk_range(c, n) {
                let list = &mut run[(gather_start[i] - base) as usize..(gather_start[i + 1] - base) as usize];
                let second = &as_second[as_second_start[i] as usize..as_second_start[i + 1] as usize];
                let (as_second_part, rest) = list.split_at_mut(second.len());
                as_second_part.iter_mut().zip(second).for_each(|(e, &k)| *e = k | SECOND);
                let (own, wall) = rest.split_at_mut((pair_start[i + 1] - pair_start[i]) as usize);
                own.iter_mut().zip(pair_start[i]..).for_each(|(e, k)| *e = k);
                wall.iter_mut().zip(wall_start[i] + np..).for_each(|(e, k)| *e = k);
            }
        });

        self.pairs = pairs;
        self.shear = shear;
        self.pair_start = pair_start;
        self.gather_start = gather_start;
        self.gather = gather;
        self.n_particles = n;
        self.wall_pairs = wall_pairs;
        self.wall_shear = wall_shear;
        self.wall_start = wall_start;
        self.ref_pos = pos.to_vec();
        self.ref_wall = walls.iter().map(|w| w.origin).collect();
        self.keep_history = keep_history;
        self.rebuilds += 1;
    }

    /// Drop all tangential history (e.g. when friction is reset between stages).
    pub fn clear_history(&mut self) {
        self.shear.iter_mut().for_each(|s| *s = D::Vec::ZERO);
        self.wall_shear.iter_mut().for_each(|s| *s = D::Vec::ZERO);
    }

    /// Make sure history arrays exist (switching from a frictionless to a frictional law).
    pub fn ensure_history(&mut self) {
        if !self.keep_history {
            self.shear = vec![D::Vec::ZERO; self.pairs.len()];
            self.wall_shear = vec![D::Vec::ZERO; self.wall_pairs.len()];
            self.keep_history = true;
        }
    }

    /// Bin every particle in its level's grid; returns, per level, the (position, radius) of its
    /// items in cell order, so that the search reads its candidates contiguously (a copy for this
    /// rebuild only).
    fn bin(&mut self, pos: &[D::Vec], radius: &[f64]) -> Vec<Vec<(D::Vec, f64)>> {
        let d = D::D;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pos {
            for k in 0..d {
                lo[k] = lo[k].min(p.comp(k));
                hi[k] = hi[k].max(p.comp(k));
            }
        }
        for k in d..3 {
            lo[k] = 0.0;
            hi[k] = 0.0;
        }
        let members = &self.members;
        let mut packed = Vec::with_capacity(self.levels.len());
        for (l, level) in self.levels.iter_mut().enumerate() {
            // Never more cells than ~8 per member (guards against a scattered cloud).
            let mut cell = 2.0 * level.r_max + self.skin;
            loop {
                let mut total = 1usize;
                for k in 0..d {
                    total = total.saturating_mul(((hi[k] - lo[k]) / cell).floor() as usize + 1);
                }
                if total <= 8 * members[l].len().max(64) {
                    break;
                }
                cell *= 1.5;
            }
            level.cell = cell;
            level.lo = lo;
            for k in 0..3 {
                level.dims[k] = if k < d { ((hi[k] - lo[k]) / cell).floor() as usize + 1 } else { 1 };
            }
            let n_cells = level.dims.iter().product::<usize>();
            let mut start = vec![0u32; n_cells + 1];
            let level_ref = &*level;
            let cells: Vec<usize> = members[l]
                .par_iter()
                .with_min_len(CHUNK)
                .map(|&i| {
                    let p = pos[i as usize];
                    let mut c = [0usize; 3];
                    for k in 0..d {
                        c[k] = level_ref.coord(p.comp(k), k);
                    }
                    level_ref.flat(c)
                })
                .collect();
            for &c in &cells {
                start[c + 1] += 1;
            }
            for c in 0..n_cells {
                start[c + 1] += start[c];
            }
            let mut fill = start.clone();
            let mut items = vec![0u32; cells.len()];
            for (m, &c) in cells.iter().enumerate() {
                items[fill[c] as usize] = members[l][m];
                fill[c] += 1;
            }
            packed.push(items.par_iter().with_min_len(CHUNK).map(|&j| (pos[j as usize], radius[j as usize])).collect());
            for (k, &j) in items.iter().enumerate() {
                self.slot[j as usize] = k as u32;
            }
            level.start = start;
            level.items = items;
        }
        packed
    }
}

/// What the search reads of the grid: the levels, each particle's level and place in it, and
/// each level's items' positions and radii in cell order.
struct Grid<'a, D: Dim> {
    levels: &'a [Level],
    level_of: &'a [u8],
    packed: &'a [Vec<(D::Vec, f64)>],
    slot: &'a [u32],
}

crate::engine::hot::hot_loop! {
    /// The pairs found by the particles of `range` (each pair once, as (min, max)).
    /// A hot loop for its AVX2 clone too: there the cell coordinates' `floor` is one instruction
    /// instead of a call into libm.
    fn search_chunk<D: Dim>(grid: &Grid<'_, D>, range: std::ops::Range<usize>, pos: &[D::Vec], radius: &[f64], skin: f64) -> Vec<(u32, u32)> {
        let mut out = Vec::with_capacity(4 * range.len());
        for i in range {
            search::<D>(grid, i, pos[i], radius[i], skin, &mut out);
        }
        out
    }
}

/// The (particle, wall) candidates of the particles of `range`, sorted.
fn wall_candidates<D: Dim>(walls: &[Wall<D>], range: std::ops::Range<usize>, pos: &[D::Vec], radius: &[f64], skin: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for i in range {
        for (w, wall) in walls.iter().enumerate() {
            if wall.within_reach(pos[i], radius[i], skin) {
                out.push((i as u32, w as u32));
            }
        }
    }
    out
}

/// Neighbour cells of a cell in the forward half of its 3^d stencil: of two neighbouring cells,
/// exactly one is the other's forward neighbour (z first, then y, then x), so that a pair of
/// particles in the same level is visited once, from one of its two cells.
const FORWARD_2D: [[isize; 3]; 4] = [[1, 0, 0], [-1, 1, 0], [0, 1, 0], [1, 1, 0]];
const FORWARD_3D: [[isize; 3]; 13] = [
    [1, 0, 0],
    [-1, 1, 0],
    [0, 1, 0],
    [1, 1, 0],
    [-1, -1, 1],
    [0, -1, 1],
    [1, -1, 1],
    [-1, 0, 1],
    [0, 0, 1],
    [1, 0, 1],
    [-1, 1, 1],
    [0, 1, 1],
    [1, 1, 1],
];

/// Particle i's candidates: in its own level, the particles after it in its own cell and every
/// particle of the cell's forward neighbours (a level's cell is at least as wide as the reach of
/// its largest pair, so the 3^d stencil holds every candidate: each same-level pair is found
/// once, by the member met first); then every finer level over the box its reach covers (each
/// cross-level pair found by its larger member).
#[inline(always)]
fn search<D: Dim>(grid: &Grid<'_, D>, i: usize, xi: D::Vec, ri: f64, skin: f64, out: &mut Vec<(u32, u32)>) {
    let d = D::D;
    let li = grid.level_of[i] as usize;
    let mut visit = |level: &Level, packed: &[(D::Vec, f64)], ks: std::ops::Range<usize>| {
        for k in ks {
            let (xj, rj) = packed[k];
            let cut = ri + rj + skin;
            if (xj - xi).norm_sq() < cut * cut {
                let j = level.items[k];
                out.push(if (i as u32) < j { (i as u32, j) } else { (j, i as u32) });
            }
        }
    };
    // Own level.
    let (level, packed) = (&grid.levels[li], &grid.packed[li][..]);
    let mut ci = [0usize; 3];
    for k in 0..d {
        ci[k] = level.coord(xi.comp(k), k);
    }
    let own = level.flat(ci);
    visit(level, packed, grid.slot[i] as usize + 1..level.start[own + 1] as usize);
    let forward: &[[isize; 3]] = if d == 3 { &FORWARD_3D } else { &FORWARD_2D };
    'cells: for o in forward {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let ck = ci[k] as isize + o[k];
            if ck < 0 || ck >= level.dims[k] as isize {
                continue 'cells;
            }
            c[k] = ck as usize;
        }
        let c = level.flat(c);
        visit(level, packed, level.start[c] as usize..level.start[c + 1] as usize);
    }
    // Finer levels.
    for lj in 0..li {
        let (level, packed) = (&grid.levels[lj], &grid.packed[lj][..]);
        let reach = ri + level.r_max + skin;
        let mut c0 = [0usize; 3];
        let mut c1 = [0usize; 3];
        for k in 0..d {
            c0[k] = level.coord(xi.comp(k) - reach, k);
            c1[k] = level.coord(xi.comp(k) + reach, k);
        }
        for cz in c0[2]..=c1[2] {
            for cy in c0[1]..=c1[1] {
                // A row of cells is a contiguous run of items.
                let (first, last) = (level.flat([c0[0], cy, cz]), level.flat([c1[0], cy, cz]));
                visit(level, packed, level.start[first] as usize..level.start[last + 1] as usize);
            }
        }
    }
}

/// Particles per task of the rebuild's parallel passes (search, per-particle sorts, wall
/// candidates, gather lists); fixed, so the work split does not depend on the thread count.
const CHUNK: usize = 512;

/// The particles of chunk `c` of `n`.
fn chunk_range(c: usize, n: usize) -> std::ops::Range<usize> {
    c * CHUNK..((c + 1) * CHUNK).min(n)
}

/// `data` cut at the CSR offsets `start` into one run per chunk of particles (chunk c's runs
/// are `data[start[c * CHUNK]..start[(c + 1) * CHUNK]]`), so that each chunk can fill or sort its own
/// particles' entries on a thread of its own.
fn chunk_runs<'a, T>(mut data: &'a mut [T], start: &[u32]) -> Vec<&'a mut [T]> {
    let n = start.len() - 1;
    let mut runs = Vec::with_capacity(n.div_ceil(CHUNK));
    for c in 0..n.div_ceil(CHUNK) {
        let len = (start[chunk_range(c, n).end] - start[c * CHUNK]) as usize;
        let (run, rest) = std::mem::take(&mut data).split_at_mut(len);
        runs.push(run);
        data = rest;
    }
    runs
}

/// One particle's own pairs (a, b), all with the same a, sorted by b: an insertion sort, as a
/// particle has a few (a general sort's set-up cost more than the sorting, per particle).
fn sort_by_second(run: &mut [(u32, u32)]) {
    for k in 1..run.len() {
        let p = run[k];
        let mut m = k;
        while m > 0 && run[m - 1].1 > p.1 {
            run[m] = run[m - 1];
            m -= 1;
        }
        run[m] = p;
    }
}

/// A counting sort: `items` (key below `n`, value) grouped by key, keeping their order within a
/// key; returns the CSR offsets (values of key i at start[i]..start[i + 1]) and the values.
fn bucket<T: Copy + Default>(n: usize, items: impl Iterator<Item = (u32, T)> + Clone) -> (Vec<u32>, Vec<T>) {
    let mut start = vec![0u32; n + 1];
    for (key, _) in items.clone() {
        start[key as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut out = vec![T::default(); start[n] as usize];
    for (key, v) in items {
        out[fill[key as usize] as usize] = v;
        fill[key as usize] += 1;
    }
    (start, out)
}

/// Copy history from (old pairs, old values) onto new sorted pairs; absent pairs start at zero.
fn carry<V: Linear>(old: &[(u32, u32)], old_v: &[V], new: &[(u32, u32)], had: bool) -> Vec<V> {
    let mut out = vec![V::ZERO; new.len()];
    if !had || old_v.len() != old.len() {
        return out;
    }
    let mut k = 0;
    for (m, p) in new.iter().enumerate() {
        while k < old.len() && old[k] < *p {
            k += 1;
        }
        if k < old.len() && old[k] == *p {
            out[m] = old_v[k];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D2;
    use glam::DVec2;

    /// The project's seeded stream (ChaCha8), as a closure giving uniform numbers in [0, 1).
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut stream = crate::mixture::Stream::new(seed, 0);
        move || stream.uniform()
    }

    /// Brute-force reference: every pair within r_i + r_j + skin.
    fn brute<V: crate::dim::Linear>(pos: &[V], r: &[f64], skin: f64) -> Vec<(u32, u32)> {
        let mut v = vec![];
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if (pos[i] - pos[j]).norm() < r[i] + r[j] + skin {
                    v.push((i as u32, j as u32));
                }
            }
        }
        v
    }

    #[test]
    fn hierarchical_grid_finds_exactly_the_brute_force_pairs() {
        let mut rnd = uniform(7);
        for alpha in [1.0, 2.0, 9.5] {
            let n = 600;
            let mut pos = vec![];
            let mut r = vec![];
            for k in 0..n {
                let big = k % 7 == 0;
                r.push(if big { 0.5 * alpha * (0.875 + 0.25 * rnd()) } else { 0.5 * (0.875 + 0.25 * rnd()) });
                pos.push(DVec2::new(60.0 * rnd(), 40.0 * rnd()));
            }
            let skin = 0.1;
            let mut nl = NeighbourList::<D2>::new(&r, skin);
            nl.rebuild(&pos, &r, &[], false);
            assert_eq!(nl.pairs, brute(&pos, &r, skin), "alpha {alpha}");
            // Every pair is once some particle's own and once some particle's as second member,
            // and a particle's gather list holds its pairs as second member (in pair order), then
            // its own.
            assert_eq!(nl.gather.len(), 2 * nl.pairs.len());
            for i in 0..pos.len() {
                for k in nl.pair_start[i]..nl.pair_start[i + 1] {
                    assert_eq!(nl.pairs[k as usize].0 as usize, i);
                }
                let list = &nl.gather[nl.gather_start[i] as usize..nl.gather_start[i + 1] as usize];
                let (second, own): (Vec<u32>, Vec<u32>) = list.iter().partition(|&&e| e & SECOND != 0);
                assert!(list.starts_with(&second) && list.ends_with(&own));
                assert!(second.windows(2).all(|w| w[0] < w[1]));
                for &e in &second {
                    assert_eq!(nl.pairs[(e & !SECOND) as usize].1 as usize, i);
                }
                assert_eq!(own, (nl.pair_start[i]..nl.pair_start[i + 1]).collect::<Vec<_>>());
            }
        }
    }

    /// Spheres: the forward half of the 3^3 stencil and the finer levels' rows find exactly the
    /// brute-force pairs (a dense and a sparse cloud, one and two levels).
    #[test]
    fn spheres_find_exactly_the_brute_force_pairs() {
        use crate::dim::D3;
        use glam::DVec3;
        let mut rnd = uniform(5);
        for (alpha, side) in [(1.0, 8.0), (3.0, 12.0), (1.0, 16.0)] {
            let n = 900;
            let r: Vec<f64> = (0..n).map(|k| if k % 5 == 0 { 0.5 * alpha } else { 0.5 * (0.875 + 0.25 * rnd()) }).collect();
            let pos: Vec<DVec3> = (0..n).map(|_| DVec3::new(side * rnd(), side * rnd(), side * rnd())).collect();
            let skin = 0.1;
            let mut nl = NeighbourList::<D3>::new(&r, skin);
            nl.rebuild(&pos, &r, &[], false);
            let brute = brute(&pos, &r, skin);
            assert!(brute.len() > n / 20, "alpha {alpha}, side {side}: a cloud this sparse tests nothing");
            assert_eq!(nl.pairs, brute, "alpha {alpha}, side {side}");
        }
    }

    /// The parallel passes' lists (several chunks, walls) are the same on 1 and on 3 threads, and
    /// the wall candidates are exactly the particles within reach, per particle in wall order.
    #[test]
    fn the_lists_do_not_depend_on_the_thread_count() {
        let mut rnd = uniform(11);
        let n = 5 * CHUNK + 37;
        let r: Vec<f64> = (0..n).map(|k| if k % 9 == 0 { 2.0 } else { 0.5 * (0.875 + 0.25 * rnd()) }).collect();
        let pos: Vec<DVec2> = (0..n).map(|_| DVec2::new(80.0 * rnd(), 60.0 * rnd())).collect();
        let walls = vec![Wall::<D2>::plane("bottom", 1, 1.0, 0.0), Wall::plane("left", 0, 1.0, 0.0), Wall::plane("right", 0, -1.0, 80.0)];
        let build = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut nl = NeighbourList::<D2>::new(&r, 0.1);
                nl.rebuild(&pos, &r, &walls, false);
                nl
            })
        };
        let (one, three) = (build(1), build(3));
        assert_eq!(one.pairs, brute(&pos, &r, 0.1));
        assert_eq!((&one.pairs, &one.pair_start, &one.gather_start, &one.gather), (&three.pairs, &three.pair_start, &three.gather_start, &three.gather));
        assert_eq!((&one.wall_pairs, &one.wall_start), (&three.wall_pairs, &three.wall_start));
        let mut expected = vec![];
        for i in 0..n {
            for (w, wall) in walls.iter().enumerate() {
                if wall.within_reach(pos[i], r[i], 0.1) {
                    expected.push((i as u32, w as u32));
                }
            }
        }
        assert!(!expected.is_empty());
        assert_eq!(one.wall_pairs, expected);
        for i in 0..n {
            let walls_of_i = &one.wall_pairs[one.wall_start[i] as usize..one.wall_start[i + 1] as usize];
            assert!(walls_of_i.iter().all(|&(p, _)| p as usize == i));
            let list = &one.gather[one.gather_start[i] as usize..one.gather_start[i + 1] as usize];
            let np = one.pairs.len() as u32;
            let tail: Vec<u32> = (one.wall_start[i]..one.wall_start[i + 1]).map(|k| k + np).collect();
            assert!(list.ends_with(&tail), "particle {i}: its walls' slots end its gather list");
        }
    }

    #[test]
    fn history_survives_a_rebuild() {
        let pos = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(5.0, 0.0)];
        let r = vec![0.5; 3];
        let mut nl = NeighbourList::<D2>::new(&r, 0.1);
        nl.rebuild(&pos, &r, &[], true);
        assert_eq!(nl.pairs, vec![(0, 1)]);
        nl.shear[0] = DVec2::new(0.0, 3.0);
        let pos2 = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0)];
        nl.rebuild(&pos2, &r, &[], true);
        assert_eq!(nl.pairs, vec![(0, 1), (1, 2)]);
        assert_eq!(nl.shear, vec![DVec2::new(0.0, 3.0), DVec2::ZERO]);
    }
}
