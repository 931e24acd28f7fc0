//! The report's other readings of "contact" beside bimix's own (overlap > 0 anywhere in the box):
//! pairs within a gap g calibrated on one number (the Z at alpha 1 that the paper's PL at alpha 1
//! implies; 2D and 3D each their own g), and the contacts of the particles in the measurement
//! circle only (no parameter). Every other number of Tables 6-7 is a prediction of the reading.

use super::figures::AlphaRun;
use super::verdict::{judge, Decision, Judgement, Verdict};
use crate::analysis::calibration::{calibrate_gap, paper_z_alpha1, Case};
use crate::analysis::tables::{alpha_rows, TableRow};
use crate::error::Result;
use crate::quantity::Table;
use crate::record::Summary;

/// One table's readings: the calibrated gap (fraction of DS; None where no alpha-1 run or no gap
/// reaches the paper's Z), and each reading's rows as Table 6 or 7 reads them.
pub struct Readings {
    pub table: Table,
    pub target_z: f64,
    pub gap: Option<f64>,
    pub gap_rows: Vec<TableRow>,
    pub circle_rows: Vec<TableRow>,
}

pub(super) fn readings(table: Table, runs: &[AlphaRun]) -> Result<Readings> {
    let dim = table.dim();
    let cases: Vec<Vec<Case>> = runs.iter().map(|r| r.summaries.iter().zip(&r.dirs).map(|(s, d)| Case::load(d, s)).collect::<Result<_>>()).collect::<Result<_>>()?;
    let target_z = paper_z_alpha1(dim)?;
    let gap = runs.iter().position(|r| r.alpha == 1.0).and_then(|k| calibrate_gap(&cases[k], target_z));
    let (mut gap_rows, mut circle_rows) = (vec![], vec![]);
    for (run, cs) in runs.iter().zip(&cases) {
        if let Some(g) = gap {
            let s: Vec<Summary> = cs.iter().map(|c| c.within_gap(g)).collect();
            gap_rows.extend(alpha_rows(table, run.alpha, &s)?.rows);
        }
        let s: Vec<Summary> = cs.iter().map(|c| c.in_circle()).collect();
        circle_rows.extend(alpha_rows(table, run.alpha, &s)?.rows);
    }
    Ok(Readings { table, target_z, gap, gap_rows, circle_rows })
}

/// Whether `j` is the number the gap was fitted to (the P at the large level at alpha 1, and in
/// 3D Eq. 5 at alpha 1, which reads the same bimix number): in sample, not a prediction.
pub fn is_calibration_number(j: &Judgement) -> bool {
    use crate::quantity::{Reading, Side};
    j.alpha == 1.0 && matches!(j.quantity, Reading::ZlCrossing { side: Side::Large, .. } | Reading::Fit(Side::Large))
}

impl Readings {
    /// Fill `j`'s reading columns from the rows of the same number.
    pub(super) fn fill(&self, j: &mut Judgement) {
        let find = |rows: &[TableRow]| rows.iter().find(|r| r.quantity == j.quantity && r.alpha == j.alpha).map(|r| judge(self.table, r));
        if let Some(g) = find(&self.gap_rows) {
            j.gap_percent = g.bimix_percent;
            j.gap_verdict = Some(if is_calibration_number(j) { Verdict::new(Decision::None, "fitted", Some("the calibration's number".into())) } else { g.verdict });
        }
        if let Some(c) = find(&self.circle_rows) {
            j.circle_percent = c.bimix_percent;
            j.circle_verdict = Some(c.verdict);
        }
    }
}
