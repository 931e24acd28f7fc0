//! The frictionless stages' contacts in lanes: a particle's row entries evaluated `LANES` at a
//! time with the normal-only linear law and no dashpot (the deposition and the compression, where
//! nearly every step of a preparation is spent), written so that the compiler turns the square
//! roots and divisions, which dominate a contact's cost, into vector instructions.
//!
//! The arithmetic is, operation for operation, that of [`crate::engine::forces::pair_contact`]
//! with [`crate::model::NormalOnly`] (IEEE square root, division, products and sums are correctly
//! rounded in vector registers as in scalar ones, and nothing is fused), and the lanes' forces
//! are summed in row order afterwards: the result is the same bits as the scalar path, which a
//! unit test checks on random packings.

use crate::dim::{Dim, Linear};
use crate::model::StiffnessRule;

pub const LANES: usize = 8;

/// The lanes of one batch: up to LANES row entries of particle i.
pub struct Batch {
    pub len: usize,
    /// Force on i from each entry (0 where the pair does not touch), per component.
    pub f: [[f64; LANES]; 3],
    pub overlap: [f64; LANES],
    pub r_min: [f64; LANES],
    pub touching: [bool; LANES],
}

/// Evaluate entries `js` (at most LANES) of particle i at `xi` with radius `ri`.
#[inline(always)]
pub fn normal_batch<D: Dim>(xi: D::Vec, ri: f64, rule: &StiffnessRule, js: &[u32], pos: &[D::Vec], radius: &[f64]) -> Batch {
    let len = js.len();
    debug_assert!(len <= LANES);
    // Gather; idle lanes get a neighbour far away with radius 0, which never touches.
    let mut xj = [[f64::INFINITY; LANES]; 3];
    let mut rj = [0.0f64; LANES];
    for (l, &j) in js.iter().enumerate() {
        let x = pos[j as usize];
        for k in 0..D::D {
            xj[k][l] = x.comp(k);
        }
        rj[l] = radius[j as usize];
    }
    let mut xs = [0.0f64; 3];
    for k in 0..D::D {
        xs[k] = xi.comp(k);
    }
    let mut b = Batch { len, f: [[0.0; LANES]; 3], overlap: [0.0; LANES], r_min: [0.0; LANES], touching: [false; LANES] };
    let (per_particle, ec4) = match *rule {
        StiffnessRule::Particle { kn, .. } => (Some(0.5 * kn), 0.0),
        StiffnessRule::ContactModulus { ec, .. } => (None, 4.0 * ec),
    };
    for l in 0..LANES {
        let mut dx = [0.0f64; 3];
        let mut d2 = 0.0;
        for k in 0..D::D {
            dx[k] = xj[k][l] - xs[k];
        }
        // glam's length_squared: ((x x) + (y y)) + (z z)
        d2 += dx[0] * dx[0];
        for k in 1..D::D {
            d2 += dx[k] * dx[k];
        }
        let reach = ri + rj[l];
        let touch = d2 < reach * reach;
        let d = d2.sqrt();
        let inv = 1.0 / d;
        let overlap = reach - d;
        let r_min = ri.min(rj[l]);
        let kn = match per_particle {
            Some(k) => k,
            None => ec4 * r_min,
        };
        let fn_mag = (kn * overlap).max(0.0);
        for k in 0..D::D {
            let n = dx[k] * inv;
            let f = 0.0 - n * fn_mag;
            b.f[k][l] = if touch { f } else { 0.0 };
        }
        b.overlap[l] = overlap;
        b.r_min[l] = r_min;
        b.touching[l] = touch;
    }
    b
}
