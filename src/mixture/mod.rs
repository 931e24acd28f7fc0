//! Binary mixtures: how many particles of each kind, their sizes, and a random non-overlapping
//! cloud to drop into the box.
//!
//! P is the content of large particles by mass; with one density that is by solid measure (area of
//! the disk in 2D, whatever the mass convention used for dynamics, so a 2D scene is the same
//! geometry for every code; volume in 3D). Diameters lie in D (1 +- deviation): uniform (the
//! default), uniform by mass, or a truncated normal (`mixture.distribution`).

pub mod table1;

use crate::dim::{Dim, Linear};
use crate::error::{BimixError, Result};
use crate::model::Kind;
use serde::{Deserialize, Serialize};
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Shape of the diameters inside D (1 +- deviation) (`mixture.distribution`).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SizeShape {
    #[default]
    Uniform,
    MassUniform,
    Normal,
}

/// How the particle count is chosen (`mixture.count_rule`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CountRule {
    Table1,
    Fill,
}

/// A seeded, portable random stream (ChaCha8, one stream per purpose).
pub struct Stream(ChaCha8Rng);

impl Stream {
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        r.set_stream(stream);
        Stream(r)
    }
    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// E[d^k] for d uniform in [a, b].
fn moment(a: f64, b: f64, k: i32) -> f64 {
    if b - a <= 0.0 {
        return a.powi(k);
    }
    (b.powi(k + 1) - a.powi(k + 1)) / ((k + 1) as f64 * (b - a))
}

/// Standard normal density.
fn phi(z: f64) -> f64 {
    (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// E[d^k] for d drawn from `shape` on [a, b] (Simpson's rule on 2,000 intervals for the
/// shapes without a closed form; exact for the uniform, whose results stay bit for bit).
fn shape_moment(shape: SizeShape, dim: u32, a: f64, b: f64, k: i32) -> f64 {
    if shape == SizeShape::Uniform || b - a <= 0.0 {
        return moment(a, b, k);
    }
    let (m, n) = (0.5 * (a + b), 2000);
    let h = (b - a) / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..=n {
        let x = a + i as f64 * h;
        let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
        let f = match shape {
            SizeShape::Uniform => 1.0,
            SizeShape::MassUniform => x.powi(-(dim as i32)),
            SizeShape::Normal => phi((x - m) / (0.25 * (b - a))),
        };
        num += w * f * x.powi(k);
        den += w * f;
    }
    num / den
}

/// Mean solid measure (area in 2D, volume in 3D) of a ball whose diameter is uniform in
/// dn (1 +- deviation).
pub fn mean_measure(dim: u32, dn: f64, deviation: f64) -> f64 {
    mean_measure_of(SizeShape::Uniform, dim, dn, deviation)
}

/// Mean solid measure of a ball whose diameter follows `shape` on dn (1 +- deviation).
pub fn mean_measure_of(shape: SizeShape, dim: u32, dn: f64, deviation: f64) -> f64 {
    let e = shape_moment(shape, dim, dn * (1.0 - deviation), dn * (1.0 + deviation), dim as i32);
    if dim == 2 {
        std::f64::consts::PI / 4.0 * e
    } else {
        std::f64::consts::PI / 6.0 * e
    }
}

#[derive(Clone, Debug)]
pub struct MixturePlan {
    pub n_small: usize,
    pub n_large: usize,
    pub d_small: f64,
    pub d_large: f64,
    pub deviation: f64,
    pub shape: SizeShape,
    pub dim: u32,
}

/// One diameter factor in [1 - dev, 1 + dev] from `shape`: uniform in D (one draw), uniform by
/// mass (inverse of the mass-passing curve, one draw), or a normal of sd dev / 2 truncated at
/// +-2 sd (Box-Muller pairs, rejected outside).
fn size_factor(rng: &mut Stream, shape: SizeShape, dim: u32, dev: f64) -> f64 {
    let (a, b) = (1.0 - dev, 1.0 + dev);
    match shape {
        SizeShape::Uniform => rng.range(a, b),
        SizeShape::MassUniform => {
            if dev == 0.0 {
                return 1.0;
            }
            let e = 1.0 - dim as f64;
            let (fa, fb) = (a.powf(e), b.powf(e));
            (fa - rng.uniform() * (fa - fb)).powf(1.0 / e)
        }
        SizeShape::Normal => loop {
            let (u1, u2) = (1.0 - rng.uniform(), rng.uniform());
            let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
            if z.abs() <= 2.0 {
                return 1.0 + 0.5 * dev * z;
            }
        },
    }
}

impl MixturePlan {
    /// Kinds and radii, large first, drawn from the size stream.
    pub fn draw(&self, seed: u64) -> Vec<(Kind, f64)> {
        let mut rng = Stream::new(seed, 0);
        let mut v = Vec::with_capacity(self.n_small + self.n_large);
        for _ in 0..self.n_large {
            v.push((Kind::Large, 0.5 * self.d_large * size_factor(&mut rng, self.shape, self.dim, self.deviation)));
        }
        for _ in 0..self.n_small {
            v.push((Kind::Small, 0.5 * self.d_small * size_factor(&mut rng, self.shape, self.dim, self.deviation)));
        }
        v
    }
}

/// Large content by solid measure of an actual sample, percent.
pub fn mass_percent<D: Dim>(kinds: &[Kind], radii: &[f64]) -> f64 {
    let (mut l, mut t) = (0.0, 0.0);
    for (k, &r) in kinds.iter().zip(radii) {
        let m = D::ball_measure(r);
        t += m;
        if *k == Kind::Large {
            l += m;
        }
    }
    100.0 * l / t
}

/// Place balls at random without overlap in the column [0, width]^(d-1) x [0, height], height
/// chosen so the cloud's solid fraction is `fraction`. Returns positions in the input order.
pub fn random_cloud<D: Dim>(radii: &[f64], width: f64, fraction: f64, seed: u64) -> Result<(Vec<D::Vec>, f64)> {
    let d = D::D;
    let solid: f64 = radii.iter().map(|&r| D::ball_measure(r)).sum();
    let height = solid / (fraction * width.powi(d as i32 - 1));
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let r_min = radii.iter().cloned().fold(f64::INFINITY, f64::min);
    // Two grids: one for balls up to 2 r_min ("small"), one for the rest, so a large ball does not
    // make the cell huge for everyone.
    let split = 2.0 * r_min;
    let mut grids = [PlaceGrid::new(d, width, height, 2.0 * split.min(r_max)), PlaceGrid::new(d, width, height, 2.0 * r_max)];
    let mut rng = Stream::new(seed, 1);
    let mut pos = vec![D::Vec::ZERO; radii.len()];
    // Largest first: they are hardest to fit.
    let mut order: Vec<usize> = (0..radii.len()).collect();
    order.sort_by(|&a, &b| radii[b].partial_cmp(&radii[a]).unwrap().then(a.cmp(&b)));
    const ATTEMPTS: usize = 20_000;
    for &i in &order {
        let r = radii[i];
        let mut placed = false;
        for _ in 0..ATTEMPTS {
            let mut x = D::Vec::ZERO;
            for k in 0..d {
                let hi = if k == d - 1 { height } else { width };
                *x.comp_mut(k) = rng.range(r, (hi - r).max(r));
            }
            let free = grids.iter().all(|g| g.free::<D>(x, r, &pos, radii));
            if free {
                pos[i] = x;
                grids[(r > split) as usize].insert::<D>(x, i);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(BimixError::invalid(
                "box.generation_fraction",
                fraction,
                &format!("could not place particle {i} (radius {r:.3e} m) without overlap after {ATTEMPTS} attempts; lower it"),
            ));
        }
    }
    Ok((pos, height))
}

struct PlaceGrid {
    d: usize,
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
    r_max: f64,
}

impl PlaceGrid {
    fn new(d: usize, width: f64, height: f64, cell: f64) -> Self {
        let mut dims = [1usize; 3];
        for k in 0..d {
            let ext = if k == d - 1 { height } else { width };
            dims[k] = (ext / cell).ceil().max(1.0) as usize;
        }
        PlaceGrid { d, cell, dims, cells: vec![Vec::new(); dims.iter().product()], r_max: 0.0 }
    }
    fn coord(&self, x: f64, k: usize) -> usize {
        ((x / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
    }
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    fn insert<D: Dim>(&mut self, x: D::Vec, i: usize) {
        let mut c = [0; 3];
        for k in 0..self.d {
            c[k] = self.coord(x.comp(k), k);
        }
        let f = self.flat(c);
        self.cells[f].push(i as u32);
        self.r_max = self.r_max.max(self.cell / 2.0);
    }
    fn free<D: Dim>(&self, x: D::Vec, r: f64, pos: &[D::Vec], radii: &[f64]) -> bool {
        let reach = r + self.cell / 2.0;
        let mut c0 = [0; 3];
        let mut c1 = [0; 3];
        for k in 0..self.d {
            c0[k] = self.coord(x.comp(k) - reach, k);
            c1[k] = self.coord(x.comp(k) + reach, k);
        }
        for cz in c0[2]..=c1[2] {
            for cy in c0[1]..=c1[1] {
                for cx in c0[0]..=c1[0] {
                    for &j in &self.cells[self.flat([cx, cy, cz])] {
                        let j = j as usize;
                        let cut = r + radii[j];
                        if (pos[j] - x).norm_sq() < cut * cut {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dim::D2;

    #[test]
    fn every_size_shape_stays_in_its_bounds_and_matches_its_mean_measure() {
        let dev = 0.125;
        for shape in [SizeShape::Uniform, SizeShape::MassUniform, SizeShape::Normal] {
            for dim in [2u32, 3] {
                let mut rng = Stream::new(7, 0);
                let n = 200_000;
                let draws: Vec<f64> = (0..n).map(|_| size_factor(&mut rng, shape, dim, dev)).collect();
                assert!(draws.iter().all(|f| (1.0 - dev..=1.0 + dev).contains(f)), "{shape:?}");
                let mean_dd = draws.iter().map(|f| f.powi(dim as i32)).sum::<f64>() / n as f64;
                let c = if dim == 2 { std::f64::consts::PI / 4.0 } else { std::f64::consts::PI / 6.0 };
                let expected = mean_measure_of(shape, dim, 1.0, dev) / c;
                // Monte Carlo error of the mean of f^d over 2e5 draws: < 0.1 %.
                assert!((mean_dd / expected - 1.0).abs() < 1e-3, "{shape:?} {dim}D: {mean_dd} vs {expected}");
                // The shapes differ where they should: the normal's spread is half the uniform's
                // sd-wise (sd 0.0625 x 0.88 for the +-2 sd cut vs 0.0722); mass-uniform leans small.
                let mean = draws.iter().sum::<f64>() / n as f64;
                let sd = (draws.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
                match shape {
                    SizeShape::Uniform => assert!((sd - dev / 3f64.sqrt()).abs() < 1e-3 && (mean - 1.0).abs() < 1e-3),
                    SizeShape::Normal => assert!((sd - 0.5 * dev * 0.7737f64.sqrt()).abs() < 1e-3 && (mean - 1.0).abs() < 1e-3),
                    SizeShape::MassUniform => assert!(mean < 1.0 - 0.005, "{dim}D mean {mean}"),
                }
            }
        }
        // The uniform's moment is the closed form (the default's numbers stay bit for bit).
        assert_eq!(mean_measure_of(SizeShape::Uniform, 2, 1e-3, dev), mean_measure(2, 1e-3, dev));
    }

    #[test]
    fn cloud_has_no_overlap_and_is_reproducible() {
        let radii: Vec<f64> = (0..400).map(|k| if k % 10 == 0 { 2.0 } else { 0.5 }).collect();
        let (a, h) = random_cloud::<D2>(&radii, 30.0, 0.35, 9).unwrap();
        let (b, _) = random_cloud::<D2>(&radii, 30.0, 0.35, 9).unwrap();
        assert_eq!(a, b);
        for i in 0..a.len() {
            assert!(a[i].x >= radii[i] && a[i].x <= 30.0 - radii[i] && a[i].y <= h);
            for j in i + 1..a.len() {
                assert!((a[i] - a[j]).length() >= radii[i] + radii[j]);
            }
        }
    }
}
