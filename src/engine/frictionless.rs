//! The frictionless linear pair kernel: the normal spring of [`crate::model::NormalOnly`] with
//! the stiffness constants the law hands it ([`PairNormal`]), written for throughput (no bounds
//! checks, four pairs a block, branch-free), and the overlap peak every force pass reports. The
//! generic block here and its hand-vectorised AVX2 form (`super::pair_avx2`) both build on these
//! scalars; `super::forces` picks one per pass.

use crate::dim::{Dim, Linear};
use crate::model::PairNormal;

/// The largest overlap seen, relative to the smaller radius, with where it happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OverlapPeak {
    pub ratio: f64,
    pub i: usize,
    pub j: usize,
}

impl OverlapPeak {
    /// Deterministic max: larger ratio wins, ties go to the smaller pair.
    pub(super) fn max(a: Self, b: Self) -> Self {
        if b.ratio > a.ratio || (b.ratio == a.ratio && (b.i, b.j) < (a.i, a.j)) {
            b
        } else {
            a
        }
    }
}

/// One pair of the frictionless loop, scalar (a chunk's last pairs, fewer than a block): the force
/// on i, the peak updated. The blocks do these operations lane by lane.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn frictionless_pair<D: Dim>(xi: D::Vec, xj: D::Vec, ri: f64, rj: f64, i: usize, j: usize, normal: PairNormal, peak: &mut OverlapPeak) -> D::Vec {
    let dx = xj - xi;
    let d2 = dx.norm_sq();
    let reach = ri + rj;
    if d2 >= reach * reach {
        return D::Vec::ZERO;
    }
    let d = d2.sqrt();
    let n = dx * (1.0 / d);
    let overlap = reach - d;
    // Radii are positive and finite: a compare is min's result without its NaN rules.
    let r_min = if ri < rj { ri } else { rj };
    if overlap > peak.ratio * r_min {
        *peak = OverlapPeak { ratio: overlap / r_min, i, j };
    }
    let kn = match normal {
        PairNormal::Constant(k) => k,
        PairNormal::PerRadius(c) => c * r_min,
    };
    // NormalOnly: fn = max(kn overlap, 0); the force on i is 0 - n fn.
    let fn_mag = kn * overlap;
    D::Vec::ZERO - n * if fn_mag > 0.0 { fn_mag } else { 0.0 }
}

/// Pairs per block of the frictionless pair loop: one AVX2 register's worth of f64 lanes.
const LANES: usize = 4;

crate::engine::hot::hot_loop! {
    /// One chunk of the frictionless pair pass (`forces::pair_forces`): the hot loop of a preparation. The pairs go
    /// through in blocks of [`LANES`], each block's arithmetic without branches, lane by lane on
    /// small arrays, so that the compiler does the 4 square roots and divisions of a block in one
    /// vector instruction each; a lane apart gets the zero force by a select. Per lane these are
    /// the scalar loop's operations in its order: the same bits.
    /// Contract (hence engine-private): every index in `ps` is below `pos.len()` and `radius.len()`.
    pub(super) fn frictionless_chunk<D: Dim>(pos: &[D::Vec], radius: &[f64], normal: PairNormal, ps: &[(u32, u32)], fs: &mut [D::Vec]) -> OverlapPeak {
        let mut peak = OverlapPeak::default();
        let (fixed, kn_fixed, kn_from_radius) = match normal {
            PairNormal::Constant(k) => (true, k, 0.0),
            PairNormal::PerRadius(c) => (false, 0.0, c),
        };
        let blocks = ps.len() / LANES * LANES;
        for (fb, pb) in fs[..blocks].chunks_exact_mut(LANES).zip(ps[..blocks].chunks_exact(LANES)) {
            // The vectors stay as they are (one register per lane); the scalars go four wide.
            let mut dx = [D::Vec::ZERO; LANES];
            let (mut ri, mut rj, mut d2) = ([0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
            for l in 0..LANES {
                let (i, j) = (pb[l].0 as usize, pb[l].1 as usize);
                // SAFETY: pair indices are below n_particles (rebuild), which is p.len() (asserted by pair_forces).
                let (xi, xj) = unsafe { (*pos.get_unchecked(i), *pos.get_unchecked(j)) };
                (ri[l], rj[l]) = unsafe { (*radius.get_unchecked(i), *radius.get_unchecked(j)) };
                dx[l] = xj - xi;
                d2[l] = dx[l].norm_sq();
            }
            // `touching` is a lane mask (all ones or zero) so that the selects below are bitwise
            // ands, not branches (the compiler turned bool selects into a jump per lane).
            let (mut touching, mut overlap, mut r_min, mut fn_pos, mut inv_d) =
                ([0u64; LANES], [0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
            for l in 0..LANES {
                let reach = ri[l] + rj[l];
                touching[l] = lane_mask(!(d2[l] >= reach * reach));
                let d = d2[l].sqrt();
                inv_d[l] = 1.0 / d;
                overlap[l] = reach - d;
                // Radii are positive and finite: a compare is min's result without its NaN rules.
                r_min[l] = if ri[l] < rj[l] { ri[l] } else { rj[l] };
                let kn = if fixed { kn_fixed } else { kn_from_radius * r_min[l] };
                // NormalOnly: fn = max(kn overlap, 0).
                let fn_mag = kn * overlap[l];
                fn_pos[l] = select(lane_mask(fn_mag > 0.0), fn_mag);
            }
            // The peak, as the scalar loop keeps it: its test only gets harder as the peak grows,
            // so a block none of whose lanes passes it at the block's start leaves it alone.
            let mut any = false;
            for l in 0..LANES {
                any |= (touching[l] != 0) & (overlap[l] > peak.ratio * r_min[l]);
            }
            if any {
                for l in 0..LANES {
                    if touching[l] != 0 && overlap[l] > peak.ratio * r_min[l] {
                        peak = OverlapPeak { ratio: overlap[l] / r_min[l], i: pb[l].0 as usize, j: pb[l].1 as usize };
                    }
                }
            }
            for l in 0..LANES {
                // The force on i is 0 - n fn, n = dx (1 / d); a lane apart gets the zero vector.
                let f = D::Vec::ZERO - dx[l] * inv_d[l] * fn_pos[l];
                fb[l] = f.map2(f, |fc, _| select(touching[l], fc));
            }
        }
        for (f, &(i, j)) in fs[blocks..].iter_mut().zip(&ps[blocks..]) {
            let (i, j) = (i as usize, j as usize);
            // SAFETY: as above.
            let (xi, xj, ri, rj) = unsafe { (*pos.get_unchecked(i), *pos.get_unchecked(j), *radius.get_unchecked(i), *radius.get_unchecked(j)) };
            *f = frictionless_pair::<D>(xi, xj, ri, rj, i, j, normal, &mut peak);
        }
        peak
    }
}

/// All ones for true, zero for false.
#[inline(always)]
fn lane_mask(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

/// `x` where the mask is all ones, +0.0 where it is zero (a bitwise and: no branch).
#[inline(always)]
fn select(mask: u64, x: f64) -> f64 {
    f64::from_bits(x.to_bits() & mask)
}

/// Random candidate pairs for the kernels' tests: `n` particles of radius 0.5-1.4 in a box of
/// `side`, particle 5 on particle 4 (d = 0: a NaN normal, which every kernel must give alike),
/// the pairs within reach + 0.3 (most of them touching); and a force list's bits.
#[cfg(test)]
pub(super) mod testing {
    use crate::dim::{Dim, Linear};
    use crate::mixture::Stream;

    pub fn random_pairs<D: Dim>(seed: u64, n: usize, side: f64) -> (Vec<f64>, Vec<D::Vec>, Vec<(u32, u32)>) {
        let mut rng = Stream::new(seed, D::D as u64);
        let radius: Vec<f64> = (0..n).map(|_| rng.range(0.5, 1.4)).collect();
        let mut pos: Vec<D::Vec> = (0..n).map(|_| D::from_slice(&[rng.range(0.0, side), rng.range(0.0, side), rng.range(0.0, side)])).collect();
        pos[5] = pos[4];
        let mut pairs = vec![];
        for i in 0..n {
            for j in i + 1..n {
                if (pos[j] - pos[i]).norm() < radius[i] + radius[j] + 0.3 {
                    pairs.push((i as u32, j as u32));
                }
            }
        }
        let touching = pairs.iter().filter(|&&(i, j)| (pos[j as usize] - pos[i as usize]).norm() < radius[i as usize] + radius[j as usize]).count();
        assert!(touching > pairs.len() / 3 && touching < pairs.len(), "{touching} of {} touch", pairs.len());
        assert!(pairs.contains(&(4, 5)));
        (radius, pos, pairs)
    }

    pub fn bits<D: Dim>(v: &[D::Vec]) -> Vec<u64> {
        v.iter().flat_map(|f| (0..D::Vec::N).map(|c| f.comp(c).to_bits())).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use super::testing::{bits, random_pairs};
    use crate::dim::{D2, D3};
    use crate::model::StiffnessRule;

    /// The portable block loop against the scalar pair, on every machine (the AVX2 kernels have
    /// their own comparison with this block, which says when it is skipped): the same bits for the
    /// forces and the peak, for both stiffness forms, with and without a remainder; and the
    /// scalar's spring is the law's (kn from `StiffnessRule::pair`).
    fn blocks_match_the_scalar_pair<D: Dim>(side: f64) {
        let (radius, pos, pairs) = random_pairs::<D>(7, 400, side);
        let rules = [StiffnessRule::Particle { kn: 2.0e6, ks: 1.0e6, wall_kn: 2.0e6, wall_ks: 1.0e6 }, StiffnessRule::ContactModulus { ec: 1.0e8, kn_ks_ratio: 2.0 }];
        for rule in rules {
            let normal = rule.pair_normal();
            for len in [pairs.len(), pairs.len() - 1, pairs.len() - 3, 5] {
                let ps = &pairs[..len];
                let mut blocks = vec![D::Vec::ZERO; len];
                let pb = frictionless_chunk::<D>(&pos, &radius, normal, ps, &mut blocks);
                let mut scalar = vec![D::Vec::ZERO; len];
                let mut peak = OverlapPeak::default();
                for (f, &(i, j)) in scalar.iter_mut().zip(ps) {
                    let (i, j) = (i as usize, j as usize);
                    *f = frictionless_pair::<D>(pos[i], pos[j], radius[i], radius[j], i, j, normal, &mut peak);
                }
                assert_eq!(bits::<D>(&blocks), bits::<D>(&scalar), "{} forces, {rule:?}, {len} pairs", D::NAME);
                assert_eq!((pb.ratio.to_bits(), pb.i, pb.j), (peak.ratio.to_bits(), peak.i, peak.j), "{} peak, {rule:?}, {len} pairs", D::NAME);
            }
            // The spring: |F| = kn overlap with the law's kn for the pair.
            let touch = |&&(i, j): &&(u32, u32)| {
                let d = (pos[j as usize] - pos[i as usize]).norm();
                d > 0.0 && d < radius[i as usize] + radius[j as usize]
            };
            let &(i, j) = pairs.iter().find(touch).unwrap();
            let (i, j) = (i as usize, j as usize);
            let f = frictionless_pair::<D>(pos[i], pos[j], radius[i], radius[j], i, j, normal, &mut OverlapPeak::default());
            let overlap = radius[i] + radius[j] - (pos[j] - pos[i]).norm();
            let kn = rule.pair(radius[i], radius[j]).0;
            assert!((f.norm() - kn * overlap).abs() <= 1e-12 * kn * overlap, "{} |F| {} against kn overlap {}", D::NAME, f.norm(), kn * overlap);
        }
    }

    #[test]
    fn the_portable_block_loop_is_the_scalar_pair_bit_for_bit() {
        blocks_match_the_scalar_pair::<D2>(20.0);
        blocks_match_the_scalar_pair::<D3>(8.0);
    }
}
