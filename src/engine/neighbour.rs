//! Neighbour search: a hierarchical cell grid (one level per factor 2 in radius, as MercuryDPM's
//! HGrid) feeding Verlet lists with a skin, with contact history carried across rebuilds.
//!
//! Why a hierarchy: with alpha = 9.5 a uniform grid sized by the largest particle holds ~100 small
//! particles per cell (2D), so every small particle would test ~900 candidates. Here a particle
//! is binned in its own level, tests its own level with a 3^d stencil (j > i) and every finer level
//! over the box its reach covers, so each pair is found once, by its larger member.
//!
//! The lists are directed and full (LAMMPS' `newton off`): row i of the CSR holds every candidate
//! neighbour j of i, sorted by j, so that one pass over the particles computes each particle's
//! whole force from its own row and writes nothing but that particle's state: no force slots
//! to gather, no write shared between threads. Each contact is evaluated from both sides, with
//! the same arithmetic on negated geometry, which IEEE rounding makes exactly antisymmetric:
//! j's force and spring are bit for bit the negatives of i's. A row is summed in increasing j
//! whatever the thread count, so results are the same bits for any number of threads.

use crate::dim::{Dim, Linear};
use crate::engine::walls::Wall;
use rayon::prelude::*;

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

#[derive(Clone, Debug)]
pub struct NeighbourList<D: Dim> {
    /// CSR rows: nbr[start[i]..start[i+1]] are the candidates j of i (within r_i + r_j + skin at
    /// the last rebuild), increasing; every pair appears in both rows.
    pub start: Vec<u32>,
    pub nbr: Vec<u32>,
    /// Tangential spring per directed entry (the force on the row's particle); empty when the
    /// law keeps no history. Entry (j, i) holds the exact negative of entry (i, j).
    pub shear: Vec<D::Vec>,
    /// Particle-wall candidates (particle, wall), sorted by particle then wall.
    pub wall_pairs: Vec<(u32, u32)>,
    pub wall_shear: Vec<D::Vec>,
    pub wall_start: Vec<u32>,
    /// Positions at the last rebuild (Verlet displacement test).
    pub ref_pos: Vec<D::Vec>,
    pub ref_wall: Vec<D::Vec>,
    pub skin: f64,
    pub rebuilds: u64,
    level_of: Vec<u8>,
    levels: Vec<Level>,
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
        NeighbourList {
            start: vec![0; radius.len() + 1],
            nbr: vec![],
            shear: vec![],
            wall_pairs: vec![],
            wall_shear: vec![],
            wall_start: vec![0; radius.len() + 1],
            ref_pos: vec![],
            ref_wall: vec![],
            skin,
            rebuilds: 0,
            level_of,
            levels,
            keep_history: false,
        }
    }

    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// Candidate pairs (each once).
    pub fn n_pairs(&self) -> usize {
        self.nbr.len() / 2
    }

    /// The row of particle i: its candidates and the range of their entries.
    #[inline]
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }

    /// Every candidate pair once, as (i, j, entry of j in i's row) with i < j, in (i, j) order.
    pub fn pairs(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..self.start.len() - 1).flat_map(move |i| {
            self.row(i).filter_map(move |e| {
                let j = self.nbr[e] as usize;
                (j > i).then_some((i, j, e))
            })
        })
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
        self.bin(pos);
        let skin = self.skin;
        let this = &*self;
        let mut pairs: Vec<(u32, u32)> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .flat_map_iter(|i| {
                let mut out = Vec::new();
                this.search(i, pos, radius, skin, &mut out);
                out.into_iter()
            })
            .collect();
        pairs.par_sort_unstable();

        // Rows in pair order: pairs (a, b) sorted by a then b fill row a with increasing b, and
        // row b with every a < b before any c > b, so every row comes out sorted.
        let mut start = vec![0u32; n + 1];
        for &(a, b) in &pairs {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut nbr = vec![0u32; 2 * pairs.len()];
        for &(a, b) in &pairs {
            nbr[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            nbr[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        // Carry tangential springs over, row by row (a merge join of two sorted rows).
        let shear = if keep_history && self.keep_history && self.shear.len() == self.nbr.len() && self.start.len() == n + 1 {
            let mut out = vec![D::Vec::ZERO; nbr.len()];
            for i in 0..n {
                let (old, new) = (self.row(i), start[i] as usize..start[i + 1] as usize);
                let mut k = old.start;
                for e in new {
                    while k < old.end && self.nbr[k] < nbr[e] {
                        k += 1;
                    }
                    if k < old.end && self.nbr[k] == nbr[e] {
                        out[e] = self.shear[k];
                    }
                }
            }
            out
        } else if keep_history {
            vec![D::Vec::ZERO; nbr.len()]
        } else {
            Vec::new()
        };

        // Wall candidates: every particle within reach of a wall it can touch.
        let mut wall_pairs = Vec::new();
        let mut wall_start = vec![0u32; n + 1];
        for i in 0..n {
            for (w, wall) in walls.iter().enumerate() {
                if wall.within_reach(pos[i], radius[i], skin) {
                    wall_pairs.push((i as u32, w as u32));
                }
            }
            wall_start[i + 1] = wall_pairs.len() as u32;
        }
        let wall_shear = if keep_history {
            carry(&self.wall_pairs, &self.wall_shear, &wall_pairs, self.keep_history)
        } else {
            Vec::new()
        };

        self.start = start;
        self.nbr = nbr;
        self.shear = shear;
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
            self.shear = vec![D::Vec::ZERO; self.nbr.len()];
            self.wall_shear = vec![D::Vec::ZERO; self.wall_pairs.len()];
            self.keep_history = true;
        }
    }

    fn bin(&mut self, pos: &[D::Vec]) {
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
        let n_levels = self.levels.len();
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); n_levels];
        for (i, &l) in self.level_of.iter().enumerate() {
            members[l as usize].push(i as u32);
        }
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
            let cells: Vec<usize> = members[l]
                .iter()
                .map(|&i| {
                    let p = pos[i as usize];
                    let mut c = [0usize; 3];
                    for k in 0..d {
                        c[k] = level.coord(p.comp(k), k);
                    }
                    level.flat(c)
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
            level.start = start;
            level.items = items;
        }
    }

    fn search(&self, i: usize, pos: &[D::Vec], radius: &[f64], skin: f64, out: &mut Vec<(u32, u32)>) {
        let d = D::D;
        let li = self.level_of[i] as usize;
        let xi = pos[i];
        let ri = radius[i];
        for lj in 0..=li {
            let level = &self.levels[lj];
            let reach = ri + level.r_max + skin;
            let mut c0 = [0usize; 3];
            let mut c1 = [0usize; 3];
            for k in 0..d {
                c0[k] = level.coord(xi.comp(k) - reach, k);
                c1[k] = level.coord(xi.comp(k) + reach, k);
            }
            for cz in c0[2]..=c1[2] {
                for cy in c0[1]..=c1[1] {
                    for cx in c0[0]..=c1[0] {
                        let c = level.flat([cx, cy, cz]);
                        for &j in &level.items[level.start[c] as usize..level.start[c + 1] as usize] {
                            let j = j as usize;
                            if lj == li && j <= i {
                                continue;
                            }
                            let cut = ri + radius[j] + skin;
                            if (pos[j] - xi).norm_sq() < cut * cut {
                                out.push(if i < j { (i as u32, j as u32) } else { (j as u32, i as u32) });
                            }
                        }
                    }
                }
            }
        }
    }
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

    /// Brute-force reference: every pair within r_i + r_j + skin.
    fn brute(pos: &[DVec2], r: &[f64], skin: f64) -> Vec<(u32, u32)> {
        let mut v = vec![];
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if (pos[i] - pos[j]).length() < r[i] + r[j] + skin {
                    v.push((i as u32, j as u32));
                }
            }
        }
        v
    }

    #[test]
    fn hierarchical_grid_finds_exactly_the_brute_force_pairs() {
        let mut s: u64 = 7;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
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
            let pairs: Vec<(u32, u32)> = nl.pairs().map(|(i, j, _)| (i as u32, j as u32)).collect();
            assert_eq!(pairs, brute(&pos, &r, skin), "alpha {alpha}");
            // Every pair appears in both rows, and every row is sorted.
            assert_eq!(nl.nbr.len(), 2 * pairs.len());
            for i in 0..pos.len() {
                let row = &nl.nbr[nl.row(i)];
                assert!(row.windows(2).all(|w| w[0] < w[1]), "row {i} sorted");
                for &j in row {
                    assert!(nl.nbr[nl.row(j as usize)].contains(&(i as u32)), "{i}-{j} in both rows");
                }
            }
        }
    }

    #[test]
    fn history_survives_a_rebuild() {
        let pos = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(5.0, 0.0)];
        let r = vec![0.5; 3];
        let mut nl = NeighbourList::<D2>::new(&r, 0.1);
        nl.rebuild(&pos, &r, &[], true);
        assert_eq!(nl.pairs().collect::<Vec<_>>(), vec![(0, 1, 0)]);
        // Entry 0 is 1 in row 0, entry 1 is 0 in row 1: the same spring from both sides.
        nl.shear[0] = DVec2::new(0.0, 3.0);
        nl.shear[1] = DVec2::new(0.0, -3.0);
        let pos2 = vec![DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0)];
        nl.rebuild(&pos2, &r, &[], true);
        assert_eq!(nl.nbr, vec![1, 0, 2, 1]);
        assert_eq!(nl.shear, vec![DVec2::new(0.0, 3.0), DVec2::new(0.0, -3.0), DVec2::ZERO, DVec2::ZERO]);
    }
}
