//! One finished case counted under every count reading, and the report's rows (Z, thresholds,
//! distance to the paper) from a reading's cases.

use super::readings::*;
use crate::analysis::tables::alpha_rows;
use crate::error::Result;
use crate::record::Summary;
use crate::analysis::calibration::Case;
use crate::paper;
use crate::quantity::{Reading, Side, Table};
use crate::stats::mean_std;
use crate::sweep::curves::zl_levels;
use serde::Serialize;
use std::path::Path;
/// One finished case under every count reading: its summary as each `Count::all()` entry reads
/// it (Z and ZL recounted; the rest as recorded).
#[derive(Clone, Debug)]
pub(super) struct Counted {
    pub(super) readings: Vec<Summary>,
}

impl Counted {
    /// The case's own wall time (s), for the cost column.
    pub(super) fn wall_seconds(&self) -> f64 {
        self.readings[0].wall_seconds
    }
}

/// Count the finished case in `dir` whose summary is `sum` under every count reading (the
/// recounts are the report's: `analysis::calibration::Case`).
pub(super) fn count_case(dir: &Path, sum: &Summary) -> Result<Counted> {
    let case = Case::load(dir, sum)?;
    let readings = Count::all()
        .iter()
        .map(|c| match c {
            Count::Overlap => sum.clone(),
            Count::Gap(g) => case.within_gap(*g),
            Count::Circle => case.in_circle(),
            Count::NoRattlers => Summary { z: sum.z_nr, zl: sum.zl_nr, ..sum.clone() },
        })
        .collect();
    Ok(Counted { readings })
}

/// What a row of the study measures: Z at alpha 1 (against the Z the paper's PL implies) or a
/// ZL threshold. Written to deviations.csv as "Z", "PL" or "PS".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(into = "String")]
pub enum Number {
    Z,
    Threshold(Side),
}

impl Number {
    pub const PL: Number = Number::Threshold(Side::Large);
    pub const PS: Number = Number::Threshold(Side::Small);

    pub fn name(self) -> &'static str {
        match self {
            Number::Z => "Z",
            Number::Threshold(s) => s.name(),
        }
    }
}

impl From<Number> for String {
    fn from(n: Number) -> String {
        n.name().into()
    }
}

/// One number of the report: a reading's value against the paper's.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub run: String,
    pub count: String,
    pub quantity: Number,
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub paper: Option<f64>,
    /// From the mean curve (thresholds) or the mean over seeds (Z).
    pub value: Option<f64>,
    pub seed_std: Option<f64>,
    pub seeds: usize,
    /// value - paper (percentage points for thresholds).
    pub distance: Option<f64>,
}

/// The paper's value of a quantity: thresholds from Tables 6-7; Z at alpha 1 as their PL implies.
pub(super) fn paper_value(quantity: Number, dim: u32, alpha: f64) -> Option<f64> {
    let (lv_l, _) = zl_levels(dim);
    let at = |side, a| paper::threshold(Reading::ZlCrossing { side, dim }, a).ok().flatten();
    match quantity {
        Number::Z => at(Side::Large, 1.0).map(|p| lv_l / (p / 100.0)),
        Number::Threshold(side) => at(side, alpha),
    }
}

/// Z (alpha 1 only), PL and PS of one mixture's counted cases under count reading `k`: the
/// thresholds are Table 6's or 7's rows (`analysis::tables::alpha_rows`) of the cases as that
/// reading counts them.
pub(super) fn rows_for(run: &str, m: &Mixture, cases: &[Counted], k: usize) -> Result<Vec<Row>> {
    let count = Count::all()[k].name();
    let sums: Vec<Summary> = cases.iter().map(|c| c.readings[k].clone()).collect();
    let row = |quantity: Number, value: Option<f64>, per_seed: &[f64]| {
        let paper = paper_value(quantity, m.dim, m.alpha);
        Row {
            run: run.into(),
            count: count.clone(),
            quantity,
            dim: m.dim,
            alpha: m.alpha,
            box_mm: m.box_mm,
            paper,
            value,
            seed_std: (per_seed.len() > 1).then(|| mean_std(per_seed).1),
            seeds: per_seed.len(),
            distance: value.zip(paper).map(|(v, p)| v - p),
        }
    };
    let mut out = vec![];
    if m.alpha == 1.0 {
        // Z does not depend on P at alpha 1 (one size class): the mean over each seed's packings
        // with particles, then over seeds.
        let mut seeds: Vec<u64> = sums.iter().map(|c| c.seed).collect();
        seeds.sort();
        seeds.dedup();
        let per_seed: Vec<f64> =
            seeds.iter().map(|&s| mean_std(&sums.iter().filter(|c| c.seed == s).map(|c| c.z).collect::<Vec<_>>()).0).collect();
        out.push(row(Number::Z, Some(mean_std(&per_seed).0), &per_seed));
    }
    let table = alpha_rows(Table::thresholds_of(m.dim), m.alpha, &sums)?;
    for q in [Number::PL, Number::PS] {
        let Number::Threshold(side) = q else { unreachable!() };
        let reading = Reading::ZlCrossing { side, dim: m.dim };
        let r = table.rows.iter().find(|r| r.quantity == reading).expect("alpha_rows reads both ZL crossings");
        out.push(row(q, r.ours_percent, &r.seed_values));
    }
    Ok(out)
}
