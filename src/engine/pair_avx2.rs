//! The frictionless pair loop for disks and spheres in AVX2 intrinsics: four pairs per block,
//! every value of the block in one register per quantity. The compiler's own vectorisation of the generic
//! block ([`super::frictionless`]) moves each lane's scalars through the stack (a store, then a 256-bit
//! load that cannot be forwarded); here the separations are loaded as rows and transposed in
//! registers, and the forces transposed back and stored as rows.
//!
//! Per lane these are the generic loop's operations in its order, each an IEEE operation that
//! rounds the same in a vector lane (no multiply is fused with an add): the same bits, which the
//! test below checks against the generic chunk on random pairs.

use super::frictionless::{frictionless_pair, OverlapPeak};
use crate::model::PairNormal;
use crate::dim::{Dim, D2, D3};
use glam::{DVec2, DVec3};
use std::arch::x86_64::*;

/// Whether this CPU runs these kernels (std caches the answer).
pub fn available() -> bool {
    is_x86_feature_detected!("avx2")
}

/// One chunk of the frictionless pair pass for spheres: the force on i of every pair in `ps`
/// into `fs`, and the chunk's largest overlap, exactly as the generic chunk computes them.
///
/// # Safety
/// The CPU must have AVX2 ([`available`]), and every index in `ps` must be below `pos.len()`
/// and `radius.len()` (the neighbour list's rebuild guarantees it for the particles it was built
/// for; `pair_forces` asserts that).
#[target_feature(enable = "avx,avx2")]
pub unsafe fn frictionless_chunk_spheres(pos: &[DVec3], radius: &[f64], normal: PairNormal, ps: &[(u32, u32)], fs: &mut [DVec3]) -> OverlapPeak {
    debug_assert_eq!(ps.len(), fs.len());
    let mut peak = OverlapPeak::default();
    let p = pos.as_ptr() as *const f64;
    let r = radius.as_ptr();
    let first_three = _mm256_setr_epi64x(-1, -1, -1, 0);
    let zero = _mm256_setzero_pd();
    let k = Stiffness::new(normal);
    let blocks = ps.len() / 4 * 4;
    let out = fs.as_mut_ptr() as *mut f64;
    for b in (0..blocks).step_by(4) {
        let pb = ps.get_unchecked(b..b + 4);
        let (i0, j0, i1, j1) = (pb[0].0 as usize, pb[0].1 as usize, pb[1].0 as usize, pb[1].1 as usize);
        let (i2, j2, i3, j3) = (pb[2].0 as usize, pb[2].1 as usize, pb[3].0 as usize, pb[3].1 as usize);
        // Rows (dx, dy, dz, 0), one per pair: the masked loads stop at the vector's end.
        let row = |i: usize, j: usize| _mm256_sub_pd(_mm256_maskload_pd(p.add(3 * j), first_three), _mm256_maskload_pd(p.add(3 * i), first_three));
        let (d0, d1, d2, d3) = (row(i0, j0), row(i1, j1), row(i2, j2), row(i3, j3));
        // Transpose to (x0 x1 x2 x3), (y...), (z...).
        let (t0, t1) = (_mm256_unpacklo_pd(d0, d1), _mm256_unpackhi_pd(d0, d1)); // x0 x1 z0 z1 | y0 y1 0 0
        let (t2, t3) = (_mm256_unpacklo_pd(d2, d3), _mm256_unpackhi_pd(d2, d3));
        let x = _mm256_permute2f128_pd::<0x20>(t0, t2);
        let z = _mm256_permute2f128_pd::<0x31>(t0, t2);
        let y = _mm256_permute2f128_pd::<0x20>(t1, t3);
        // norm_sq's order: (x x + y y) + z z.
        let dd = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y)), _mm256_mul_pd(z, z));
        let block = block_scalars(dd, pb, r, &k, &mut peak);
        let (fx, fy, fz) = (block.force(x), block.force(y), block.force(z));
        // Back to rows (fx, fy, fz, 0) and stored 3 doubles apart: each full store's fourth lane
        // lands on the next row's first, which the next store overwrites; the last row is masked.
        let (u0, u1) = (_mm256_unpacklo_pd(fx, fy), _mm256_unpackhi_pd(fx, fy)); // fx0 fy0 fx2 fy2 | fx1 fy1 fx3 fy3
        let (u2, u3) = (_mm256_unpacklo_pd(fz, zero), _mm256_unpackhi_pd(fz, zero)); // fz0 0 fz2 0 | fz1 0 fz3 0
        let o = out.add(3 * b);
        _mm256_storeu_pd(o, _mm256_permute2f128_pd::<0x20>(u0, u2));
        _mm256_storeu_pd(o.add(3), _mm256_permute2f128_pd::<0x20>(u1, u3));
        _mm256_storeu_pd(o.add(6), _mm256_permute2f128_pd::<0x31>(u0, u2));
        _mm256_maskstore_pd(o.add(9), first_three, _mm256_permute2f128_pd::<0x31>(u1, u3));
    }
    tail::<D3>(pos, radius, normal, &ps[blocks..], &mut fs[blocks..], peak)
}

/// [`frictionless_chunk_spheres`] for disks: rows (dx, dy) of two lanes per register.
///
/// # Safety
/// As for [`frictionless_chunk_spheres`].
#[target_feature(enable = "avx,avx2")]
pub unsafe fn frictionless_chunk_disks(pos: &[DVec2], radius: &[f64], normal: PairNormal, ps: &[(u32, u32)], fs: &mut [DVec2]) -> OverlapPeak {
    debug_assert_eq!(ps.len(), fs.len());
    let mut peak = OverlapPeak::default();
    let p = pos.as_ptr() as *const f64;
    let r = radius.as_ptr();
    let k = Stiffness::new(normal);
    let blocks = ps.len() / 4 * 4;
    let out = fs.as_mut_ptr() as *mut f64;
    for b in (0..blocks).step_by(4) {
        let pb = ps.get_unchecked(b..b + 4);
        let row = |l: usize| _mm_sub_pd(_mm_loadu_pd(p.add(2 * pb[l].1 as usize)), _mm_loadu_pd(p.add(2 * pb[l].0 as usize)));
        // (dx0 dy0 | dx2 dy2) and (dx1 dy1 | dx3 dy3), then (dx0 dx1 dx2 dx3) and (dy0 ...).
        let a = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(row(0)), row(2));
        let c = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(row(1)), row(3));
        let (x, y) = (_mm256_unpacklo_pd(a, c), _mm256_unpackhi_pd(a, c));
        // norm_sq's order: x x + y y.
        let dd = _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y));
        let block = block_scalars(dd, pb, r, &k, &mut peak);
        let (fx, fy) = (block.force(x), block.force(y));
        // Back to rows: (fx0 fy0 fx2 fy2), (fx1 fy1 fx3 fy3), then (fx0 fy0 fx1 fy1), (fx2 fy2 fx3 fy3).
        let (u0, u1) = (_mm256_unpacklo_pd(fx, fy), _mm256_unpackhi_pd(fx, fy));
        let o = out.add(2 * b);
        _mm256_storeu_pd(o, _mm256_permute2f128_pd::<0x20>(u0, u1));
        _mm256_storeu_pd(o.add(4), _mm256_permute2f128_pd::<0x31>(u0, u1));
    }
    tail::<D2>(pos, radius, normal, &ps[blocks..], &mut fs[blocks..], peak)
}

/// A chunk's last pairs (fewer than a block), one by one, the peak carried on. Safety: as for
/// the kernels (indices below the slices' lengths).
#[inline(always)]
unsafe fn tail<D: Dim>(pos: &[D::Vec], radius: &[f64], normal: PairNormal, ps: &[(u32, u32)], fs: &mut [D::Vec], mut peak: OverlapPeak) -> OverlapPeak {
    for (f, &(i, j)) in fs.iter_mut().zip(ps) {
        let (i, j) = (i as usize, j as usize);
        *f = frictionless_pair::<D>(*pos.get_unchecked(i), *pos.get_unchecked(j), *radius.get_unchecked(i), *radius.get_unchecked(j), i, j, normal, &mut peak);
    }
    peak
}

/// The stiffness rule of the pass, broadcast.
struct Stiffness {
    fixed: bool,
    kn_fixed: __m256d,
    kn_per_radius: __m256d,
}

impl Stiffness {
    #[inline(always)]
    unsafe fn new(normal: PairNormal) -> Self {
        match normal {
            PairNormal::Constant(k) => Stiffness { fixed: true, kn_fixed: _mm256_set1_pd(k), kn_per_radius: _mm256_setzero_pd() },
            PairNormal::PerRadius(c) => Stiffness { fixed: false, kn_fixed: _mm256_setzero_pd(), kn_per_radius: _mm256_set1_pd(c) },
        }
    }
}

/// A block's scalars: the touching mask, 1 / d and the normal force max(kn overlap, 0).
struct Block {
    touching: __m256d,
    inv_d: __m256d,
    fn_pos: __m256d,
}

impl Block {
    /// One component of the force on i: 0 - (dx (1 / d)) fn, zero where apart.
    #[inline(always)]
    unsafe fn force(&self, dx: __m256d) -> __m256d {
        _mm256_and_pd(self.touching, _mm256_sub_pd(_mm256_setzero_pd(), _mm256_mul_pd(_mm256_mul_pd(dx, self.inv_d), self.fn_pos)))
    }
}

/// A block's scalars from its squared distances `dd`, the peak updated as the scalar loop would
/// (inlined into the kernels, whose AVX2 it then shares).
#[inline(always)]
unsafe fn block_scalars(dd: __m256d, pb: &[(u32, u32)], r: *const f64, k: &Stiffness, peak: &mut OverlapPeak) -> Block {
    let zero = _mm256_setzero_pd();
    let (i0, j0, i1, j1) = (pb[0].0 as usize, pb[0].1 as usize, pb[1].0 as usize, pb[1].1 as usize);
    let (i2, j2, i3, j3) = (pb[2].0 as usize, pb[2].1 as usize, pb[3].0 as usize, pb[3].1 as usize);
    let ri = _mm256_setr_pd(*r.add(i0), *r.add(i1), *r.add(i2), *r.add(i3));
    let rj = _mm256_setr_pd(*r.add(j0), *r.add(j1), *r.add(j2), *r.add(j3));
    let reach = _mm256_add_pd(ri, rj);
    // touching = !(d2 >= reach^2): "not greater or equal", true for NaN as the scalar test is.
    let touching = _mm256_cmp_pd::<_CMP_NGE_UQ>(dd, _mm256_mul_pd(reach, reach));
    let d = _mm256_sqrt_pd(dd);
    let inv_d = _mm256_div_pd(_mm256_set1_pd(1.0), d);
    let overlap = _mm256_sub_pd(reach, d);
    // minpd(a, b) is `if a < b { a } else { b }`, the scalar select.
    let r_min = _mm256_min_pd(ri, rj);
    let kn = if k.fixed { k.kn_fixed } else { _mm256_mul_pd(k.kn_per_radius, r_min) };
    // maxpd(a, 0) is `if a > 0 { a } else { 0 }` (NaN gives 0, as the scalar select does).
    let fn_pos = _mm256_max_pd(_mm256_mul_pd(kn, overlap), zero);
    // The peak: a lane passes the scalar test only if it passes it at the block's start value
    // (the test gets harder as the peak grows); then the block is redone lane by lane, in order.
    let passes = _mm256_and_pd(touching, _mm256_cmp_pd::<_CMP_GT_OQ>(overlap, _mm256_mul_pd(_mm256_set1_pd(peak.ratio), r_min)));
    if _mm256_movemask_pd(passes) != 0 {
        let (mut ov, mut rm, mut tm) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        _mm256_storeu_pd(ov.as_mut_ptr(), overlap);
        _mm256_storeu_pd(rm.as_mut_ptr(), r_min);
        _mm256_storeu_pd(tm.as_mut_ptr(), touching);
        for l in 0..4 {
            if tm[l].to_bits() != 0 && ov[l] > peak.ratio * rm[l] {
                *peak = OverlapPeak { ratio: ov[l] / rm[l], i: pb[l].0 as usize, j: pb[l].1 as usize };
            }
        }
    }
    Block { touching, inv_d, fn_pos }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::frictionless::frictionless_chunk;
    use crate::engine::frictionless::testing::{bits, random_pairs};

    type Kernel<D> = unsafe fn(&[<D as Dim>::Vec], &[f64], PairNormal, &[(u32, u32)], &mut [<D as Dim>::Vec]) -> OverlapPeak;

    /// The kernel and the generic chunk on random pairs, dense enough that most candidates
    /// touch, two of them at the same point (d = 0: a NaN normal in both alike): the same bits
    /// for the forces, the peak and its pair, for both stiffness rules and for chunk lengths
    /// with and without a remainder.
    fn compare<D: Dim>(kernel: Kernel<D>, n: usize, side: f64) {
        let (radius, pos, pairs) = random_pairs::<D>(7, n, side);
        for rule in [PairNormal::Constant(1.0e6), PairNormal::PerRadius(4.0e8)] {
            for len in [pairs.len(), pairs.len() - 1, pairs.len() - 2, pairs.len() - 3, 4, 3] {
                let ps = &pairs[pairs.len() - len..];
                let (mut a, mut b) = (vec![D::from_slice(&[7.0; 3]); len], vec![D::from_slice(&[-7.0; 3]); len]);
                let pa = unsafe { kernel(&pos, &radius, rule, ps, &mut a) };
                let pb = frictionless_chunk::<D>(&pos, &radius, rule, ps, &mut b);
                assert_eq!(bits::<D>(&a), bits::<D>(&b), "{} forces, rule {rule:?}, {len} pairs", D::NAME);
                assert_eq!((pa.ratio.to_bits(), pa.i, pa.j), (pb.ratio.to_bits(), pb.i, pb.j), "{} peak, rule {rule:?}, {len} pairs", D::NAME);
                assert!(len <= 4 || pa.ratio > 0.0, "no overlap among {len} pairs");
            }
        }
    }

    #[test]
    fn the_same_bits_as_the_generic_chunk() {
        if !available() {
            eprintln!("NOTE: no AVX2 on this CPU: the hand-vectorised pair kernels are not used here, nothing to compare");
            return;
        }
        compare::<D3>(frictionless_chunk_spheres, 600, 9.0);
        compare::<D2>(frictionless_chunk_disks, 600, 22.0);
    }
}
