//! Readings of "contact" applied to finished cases, and the one calibrated on a single number.
//!
//! The deviation study (reference/deviations/) found that counting as contacts the pairs within a
//! gap of ~10 % DS brings bimix's Z at alpha 1 to the Z the paper's PL at alpha 1 implies. As a
//! test, not a fit: the gap g is found from that one number (2D and 3D separately: do the two g
//! agree?), and every other number of Tables 6-7 is then predicted with it. "In the circle only"
//! (contacts of the particles whose centres lie in the measurement circle) has no parameter at all.

use crate::error::{BimixError, Result};
use crate::io::read_particles;
use crate::measure::recount::Packing;
use crate::model::Kind;
use crate::paper;
use crate::record::Summary;
use crate::sweep::curves::zl_levels;
use std::path::Path;

/// Largest gap searched, fraction of DS.
pub const MAX_GAP: f64 = 0.5;

/// A finished case: its summary and the packing its particles.csv holds.
pub struct Case {
    pub summary: Summary,
    kind: Vec<Kind>,
    radius: Vec<f64>,
    pos: Vec<[f64; 3]>,
    d_small: f64,
}

impl Case {
    /// The case in `dir` (a prepare output: particles.csv, scene.toml) whose summary is `summary`.
    pub fn load(dir: &Path, summary: &Summary) -> Result<Case> {
        let rows = read_particles(&dir.join("particles.csv"))?;
        let d_small = crate::scene::Scene::from_toml(&crate::io::read_text(&dir.join("scene.toml"))?)?.mixture.d_small.value();
        Ok(Case {
            summary: summary.clone(),
            kind: rows.iter().map(|r| r.kind).collect(),
            radius: rows.iter().map(|r| r.radius).collect(),
            pos: rows.iter().map(|r| [r.x, r.y, r.z.unwrap_or(0.0)]).collect(),
            d_small,
        })
    }

    fn packing(&self) -> Packing<'_> {
        let s = &self.summary;
        Packing { dim: s.dim as usize, kind: &self.kind, radius: &self.radius, pos: &self.pos, width: s.box_mm * 1e-3, height: s.sample_height_mm * 1e-3 }
    }

    /// The summary with Z and ZL counted over the pairs within `gap` x DS (rattlers as the engine
    /// counts them: fewer than d + 1 contacts).
    pub fn within_gap(&self, gap: f64) -> Summary {
        let k = self.packing().coordination_within(gap * self.d_small, self.summary.dim + 1);
        Summary { z: k.z, zl: k.zl, ..self.summary.clone() }
    }

    /// The summary with Z and ZL counted over the particles whose centres lie in the measurement
    /// circle (sphere) only.
    pub fn in_circle(&self) -> Summary {
        let s = &self.summary;
        let (w, h) = (s.box_mm * 1e-3, s.sample_height_mm * 1e-3);
        let dim = s.dim as usize;
        let mut centre = [0.5 * w, 0.5 * w, 0.0];
        centre[dim - 1] = 0.5 * h;
        let (z, zl) = self.packing().coordination_inside(0.0, centre, s.measure_radius_mm * 1e-3);
        Summary { z, zl, ..s.clone() }
    }
}

/// The Z the paper's PL at alpha 1 implies (ZL = Z x_L there, so Z = level / PL): 2D from Table
/// 6's PLm (ZL = 2), 3D from Table 7's PL (ZL = 3).
pub fn paper_z_alpha1(dim: u32) -> Result<f64> {
    let (level, _) = zl_levels(dim);
    let pl = paper::threshold(crate::quantity::Reading::ZlCrossing { side: crate::quantity::Side::Large, dim }, 1.0)?;
    pl.map(|p| level / (p / 100.0)).ok_or_else(|| BimixError::invalid("table", dim, "the paper's table has no alpha 1 row"))
}

/// Mean Z over the mixed cases (0 < P < 100) at alpha 1, counted within `gap` x DS.
pub fn mean_z_within(cases: &[Case], gap: f64) -> f64 {
    let z: Vec<f64> = cases.iter().filter(|c| c.summary.p_percent > 0.0 && c.summary.p_percent < 100.0).map(|c| c.within_gap(gap).z).collect();
    crate::stats::mean_std(&z).0
}

/// The gap (fraction of DS) at which the alpha-1 `cases`' mean Z equals `target`: bisection (Z
/// does not fall as the gap grows). None where even `MAX_GAP` falls short, or there is nothing to count.
pub fn calibrate_gap(cases: &[Case], target: f64) -> Option<f64> {
    let f = |g: f64| mean_z_within(cases, g) - target;
    let (mut lo, mut hi) = (0.0, MAX_GAP);
    let (flo, fhi) = (f(lo), f(hi));
    if !(flo.is_finite() && fhi.is_finite()) || fhi < 0.0 {
        return None;
    }
    if flo >= 0.0 {
        return Some(0.0);
    }
    // 30 halvings: 5e-10 DS, far below any gap that changes a count.
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square lattice of equal disks with a known spacing: below the spacing gap nothing touches
    /// (Z 0), above it every disk has its 4 neighbours (fewer at the walls): the calibration on the
    /// Z of the lattice recovers the spacing.
    #[test]
    fn the_calibration_recovers_the_gap_of_a_known_lattice() {
        let (n, d, spacing) = (12usize, 1e-3, 0.07);
        let pitch = d * (1.0 + spacing);
        let mut pos = vec![];
        for i in 0..n {
            for j in 0..n {
                pos.push([pitch * (i as f64 + 0.5) + 0.5 * d * spacing, pitch * (j as f64 + 0.5) + 0.5 * d * spacing, 0.0]);
            }
        }
        let width = pitch * n as f64 + d * spacing;
        let kind: Vec<Kind> = (0..n * n).map(|k| if k % 2 == 0 { Kind::Large } else { Kind::Small }).collect();
        let summary = Summary { dim: 2, p_percent: 50.0, box_mm: width * 1e3, sample_height_mm: width * 1e3, ..Default::default() };
        let case = Case { summary, kind, radius: vec![0.5 * d; n * n], pos, d_small: d };
        let cases = [case];
        assert_eq!(mean_z_within(&cases, 0.5 * spacing), 0.0);
        let full = mean_z_within(&cases, 1.5 * spacing);
        assert!(full > 3.5 && full <= 4.0 + 1e-12, "{full}");
        // Any Z between the two is reached exactly at the spacing (the count jumps there).
        let g = calibrate_gap(&cases, 0.5 * full).unwrap();
        assert!((g - spacing).abs() < 1e-6, "{g}");
        // Out of reach: None, not a wrong gap.
        assert_eq!(calibrate_gap(&cases, 10.0), None);
    }
}
