//! The equivalence verdicts: per P and quantity, each peer's seed-mean against bimix's, the 90 %
//! interval of the difference against the margin.

use super::row::Row;
use crate::code::Code;
use crate::error::{BimixError, Result};
use crate::quantity::{Packing, Quantity};
use crate::stats::mean_std;
use serde::{Deserialize, Serialize};


/// One row of crosscheck.csv: one quantity at one P, one peer against bimix.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Verdict {
    pub p_percent: f64,
    pub code: crate::code::Code,
    pub quantity: Quantity,
    pub seeds_bimix: usize,
    pub seeds_peer: usize,
    pub bimix: f64,
    pub bimix_sd: f64,
    pub peer: f64,
    pub peer_sd: f64,
    /// peer - bimix, and its 90 % confidence interval.
    pub diff: f64,
    pub lo: f64,
    pub hi: f64,
    pub margin: f64,
    pub verdict: crate::stats::Verdict,
    /// Seeds per code that the observed spreads say would decide (empty once decided, or when the
    /// difference sits on the margin).
    pub seeds_to_decide: Option<usize>,
}

/// Each peer against bimix, per P and quantity.
pub fn verdicts(rows: &[Row]) -> Vec<Verdict> {
    let mut ps: Vec<f64> = rows.iter().map(|r| r.p_percent).collect();
    ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ps.dedup();
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).filter(|&c| c != Code::Bimix).collect();
    codes.sort();
    codes.dedup();
    let mut out = vec![];
    for &p in &ps {
        let col = |code: Code, q: Quantity| -> Vec<f64> { rows.iter().filter(|r| r.p_percent == p && r.code == code).filter_map(|r| r.value(q)).collect() };
        for c in &codes {
            for q in Quantity::PACKING {
                let margin = q.margin();
                let (b, x) = (col(Code::Bimix, q), col(*c, q));
                if b.is_empty() || x.is_empty() {
                    continue;
                }
                let e = crate::stats::welch(&b, &x, margin);
                let ((mb, sb), (mx, sx)) = (mean_std(&b), mean_std(&x));
                out.push(Verdict {
                    p_percent: p,
                    code: *c,
                    quantity: q,
                    seeds_bimix: b.len(),
                    seeds_peer: x.len(),
                    bimix: mb,
                    bimix_sd: sb,
                    peer: mx,
                    peer_sd: sx,
                    diff: e.diff,
                    lo: e.lo,
                    hi: e.hi,
                    margin,
                    verdict: e.verdict,
                    seeds_to_decide: if e.verdict == crate::stats::Verdict::Inconclusive { e.seeds_to_decide } else { None },
                });
            }
        }
    }
    out
}

/// The verdicts as crosscheck.csv.
pub fn verdicts_csv(v: &[Verdict]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for x in v {
        w.serialize(x).map_err(|e| BimixError::Input { what: "crosscheck.csv".into(), detail: e.to_string() })?;
    }
    w.into_inner().map_err(|e| BimixError::Input { what: "crosscheck.csv".into(), detail: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(code: Code, p: f64, seed: u64, por: f64, zl: f64) -> Row {
        Row {
            case: 0,
            p_percent: p,
            seed,
            code,
            porosity: por,
            porosity_bulk: por,
            zl,
            zs: 0.0,
            z: 4.0,
            stress_top_pa: 1e5,
            steps: 1,
            wall_seconds: 1.0,
            particle_steps_per_second: 1.0,
            version: "t".into(),
        }
    }

    fn verdict(v: &[Verdict], q: Quantity) -> &Verdict {
        v.iter().find(|x| x.quantity == q).unwrap()
    }

    #[test]
    fn two_seeds_with_todays_spread_are_inconclusive_not_agree() {
        // The spreads of the recorded 2D alpha 2 runs at P = 50 % (porosity sd ~0.005, ZL ~0.06):
        // the old 99 % t-tolerance called this "within"; the 90 % interval spans +-0.016 and
        // +-0.2, wider than the margins, so nothing can be concluded from two seeds.
        let rows = vec![
            row(Code::Bimix, 50.0, 1, 0.115, 1.45),
            row(Code::Bimix, 50.0, 2, 0.123, 1.55),
            row(Code::Yade, 50.0, 1, 0.116, 1.50),
            row(Code::Yade, 50.0, 2, 0.122, 1.58),
        ];
        let v = verdicts(&rows);
        assert_eq!(v.len(), 3, "porosity, ZL and Z");
        for q in [Quantity::Porosity, Quantity::Zl] {
            let x = verdict(&v, q);
            assert_eq!(x.verdict, crate::stats::Verdict::Inconclusive, "{q}: {x:?}");
            assert!(x.seeds_to_decide.unwrap() > 2, "{q}: {x:?}");
            assert!(x.lo < -x.margin || x.hi > x.margin, "{q}: the interval must cross the margin");
        }
        // Z is identical in all four (4.0): a zero spread decides at once.
        assert_eq!(verdict(&v, Quantity::Z).verdict, crate::stats::Verdict::Agree);
    }

    #[test]
    fn enough_seeds_decide_agree_and_a_clear_offset_differs() {
        // 16 seeds each, porosity spread 0.003, a difference of 0.001: the interval (+-0.0018)
        // lies inside +-0.005.
        let mut rows = vec![];
        for k in 0..16u64 {
            let e = if k % 2 == 0 { 0.003 } else { -0.003 };
            rows.push(row(Code::Bimix, 0.0, k, 0.120 + e, 0.0));
            rows.push(row(Code::Liggghts, 0.0, k, 0.121 - e, 0.0));
        }
        let v = verdicts(&rows);
        let x = verdict(&v, Quantity::Porosity);
        assert_eq!(x.verdict, crate::stats::Verdict::Agree, "{x:?}");
        assert!((x.diff - 0.001).abs() < 1e-12 && x.hi < 0.005 && x.lo > -0.005, "{x:?}");
        assert_eq!(x.seeds_to_decide, None);
        // The same spreads 0.02 apart: the whole interval beyond the margin.
        for r in rows.iter_mut().filter(|r| r.code == Code::Liggghts) {
            r.porosity += 0.019;
        }
        let x = verdict(&verdicts(&rows), Quantity::Porosity).clone();
        assert_eq!(x.verdict, crate::stats::Verdict::Differ, "{x:?}");
        assert!(x.lo > 0.005, "{x:?}");
    }
}
