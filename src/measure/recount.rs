//! Coordination recounted from a packing's geometry under another reading of "contact" or of
//! "where": pairs within a gap of each other (PFC keeps contact objects for pairs closer than a
//! tolerance, so a count over contact objects includes them), and counts restricted to the
//! particles whose centres lie inside the measurement circle / sphere.
//!
//! With a zero gap the recount finds exactly the pairs with overlap > 0 that the engine reports
//! (tested against `bimix prepare`'s own counts).

use super::coordination::{coordination, Coordination};
use crate::engine::ContactRecord;
use crate::model::{ContactType, Kind};
use std::collections::HashMap;

/// A packing as the result files hold it: positions padded to 3 components, in a box
/// [0, width]^(d-1) x [0, height].
pub struct Packing<'a> {
    pub dim: usize,
    pub kind: &'a [Kind],
    pub radius: &'a [f64],
    pub pos: &'a [[f64; 3]],
    pub width: f64,
    pub height: f64,
}

impl Packing<'_> {
    /// Every particle-particle and particle-wall pair whose surfaces are closer than `gap` (or
    /// overlap), with `overlap` = gap + overlap, so that `overlap > 0` marks a counted contact.
    pub fn contacts_within(&self, gap: f64) -> Vec<ContactRecord> {
        let n = self.pos.len();
        let r_max = self.radius.iter().cloned().fold(0.0, f64::max);
        let cell = (2.0 * r_max + gap).max(f64::MIN_POSITIVE);
        let key = |p: &[f64; 3]| -> [i64; 3] { [0, 1, 2].map(|k| if k < self.dim { (p[k] / cell).floor() as i64 } else { 0 }) };
        let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for i in 0..n {
            grid.entry(key(&self.pos[i])).or_default().push(i);
        }
        // A cell is at least one contact range wide: the 3^d cells around i hold every partner.
        let span = |k: usize| if k < self.dim { -1i64..=1 } else { 0..=0 };
        let mut out = Vec::new();
        for i in 0..n {
            let c = key(&self.pos[i]);
            for dx in span(0) {
                for dy in span(1) {
                    for dz in span(2) {
                        let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else { continue };
                        for &j in list.iter().filter(|&&j| j > i) {
                            let d2: f64 = (0..self.dim).map(|k| (self.pos[i][k] - self.pos[j][k]).powi(2)).sum();
                            let reach = self.radius[i] + self.radius[j] + gap;
                            if d2 < reach * reach {
                                let overlap = reach - d2.sqrt();
                                if overlap > 0.0 {
                                    out.push(record(i, j, ContactType::of(self.kind[i], self.kind[j]), overlap));
                                }
                            }
                        }
                    }
                }
            }
            // Walls in the engine's order: bottom, top, then x = 0, x = B [, y = 0, y = B].
            let v = self.dim - 1;
            let mut planes = vec![(0usize, self.pos[i][v]), (1, self.height - self.pos[i][v])];
            for k in 0..v {
                planes.push((2 + 2 * k, self.pos[i][k]));
                planes.push((3 + 2 * k, self.width - self.pos[i][k]));
            }
            for (w, dist) in planes {
                let overlap = self.radius[i] + gap - dist;
                if overlap > 0.0 {
                    out.push(record(i, w, ContactType::PW, overlap));
                }
            }
        }
        out
    }

    /// Coordination over the whole sample with contacts within `gap`.
    pub fn coordination_within(&self, gap: f64, rattler_min_contacts: u32) -> Coordination {
        coordination(self.kind, &self.contacts_within(gap), rattler_min_contacts)
    }

    /// Z and ZL counted over the particles whose centres lie inside the ball (centre, radius):
    /// each such particle's particle contacts (within `gap`), with partners inside or out,
    /// divided by their number; ZL counts large partners of large particles.
    pub fn coordination_inside(&self, gap: f64, centre: [f64; 3], radius: f64) -> (f64, f64) {
        let inside: Vec<bool> = self
            .pos
            .iter()
            .map(|p| (0..self.dim).map(|k| (p[k] - centre[k]).powi(2)).sum::<f64>() < radius * radius)
            .collect();
        let (mut ends, mut ends_ll) = (0usize, 0usize);
        for c in self.contacts_within(gap).iter().filter(|c| c.kind != ContactType::PW) {
            for end in [c.i, c.j] {
                if inside[end] {
                    ends += 1;
                    if c.kind == ContactType::LL {
                        ends_ll += 1;
                    }
                }
            }
        }
        let n = inside.iter().filter(|&&x| x).count();
        let n_l = (0..inside.len()).filter(|&i| inside[i] && self.kind[i] == Kind::Large).count();
        let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f64 / b as f64 };
        (ratio(ends, n), ratio(ends_ll, n_l))
    }
}

fn record(i: usize, j: usize, kind: ContactType, overlap: f64) -> ContactRecord {
    ContactRecord { i, j, kind, overlap, fn_: 0.0, ft: 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three disks in a row, touching / 0.5 % apart / 2 % apart, resting on the floor.
    #[test]
    fn gaps_are_counted_from_the_surface() {
        let r = 0.5e-3;
        let kind = [Kind::Large, Kind::Large, Kind::Small];
        let radius = [r, r, r];
        let pos = [[r, r, 0.0], [3.0 * r - 1e-9, r, 0.0], [5.0 * r + 0.005 * 2.0 * r, r, 0.0]];
        let p = Packing { dim: 2, kind: &kind, radius: &radius, pos: &pos, width: 10e-3, height: 10e-3 };
        let pp = |g: f64| p.contacts_within(g).iter().filter(|c| c.kind != ContactType::PW).count();
        assert_eq!(pp(0.0), 1, "only the overlapping pair");
        assert_eq!(pp(0.001 * 2.0 * r), 1, "0.1 % of DS does not reach the pair 0.5 % apart (less the 1e-9 overlap)");
        assert_eq!(pp(0.01 * 2.0 * r), 2);
        // Floor: every disk rests at exactly y = r: not counted at gap 0 (no overlap), counted above.
        let pw = |g: f64| p.contacts_within(g).iter().filter(|c| c.kind == ContactType::PW).count();
        assert_eq!(pw(0.0), 0, "resting exactly on the floor and at x = 0 is no overlap");
        assert_eq!(pw(1e-9), 4, "three floor contacts and the x = 0 wall within any gap");
        let c = p.coordination_within(0.01 * 2.0 * r, 0);
        assert_eq!((c.c_ll, c.c_ls), (1, 1));
        assert!((c.zl - 1.0).abs() < 1e-12, "2 C_LL / N_L = 2 / 2");
        let (z_in, zl_in) = p.coordination_inside(0.01 * 2.0 * r, [r, r, 0.0], 0.1 * r);
        assert_eq!((z_in, zl_in), (1.0, 1.0), "only disk 0 inside: one contact, large");
    }
}
