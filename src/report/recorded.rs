//! Table 5 from the recorded several-seed shear tests, where this run shears one seed.
//!
//! One seed of Table 5 (the paper's design) cannot resolve an onset: one run's onset spreads by
//! several points of P. The report's own shear subset is one seed (24 tests: minutes); eight
//! seeds of it are 192 tests (most of an hour), so they are recorded
//! (reference/results_reduced/table5_seeds8/table4.csv) and the report re-reads them for its
//! Table 5 verdict, on one condition that makes the record this build's: every test this run made
//! (seed 1) is in the record with the same peak angle, bit for bit (the engine is deterministic,
//! so a record of another protocol, scene or build that changed the physics fails it). Otherwise
//! the report says why the record was not used and judges its own seed alone.

use crate::analysis::shear_tables::{tables_from_tests, ShearTables, Sheared, Table4Row};
use crate::analysis::tables::Scale;
use crate::error::Result;
use std::path::{Path, PathBuf};

/// The recorded tests' folder (under the reference folder).
pub fn record_dir() -> PathBuf {
    crate::paper::reference_dir().join("results_reduced").join("table5_seeds8")
}

/// What became of the record for this report.
pub enum Recorded {
    /// Used: its Tables 4-5 re-read (into the report's folder), and how many of its tests this
    /// run reproduced bit for bit.
    Used { tables: ShearTables, seeds: u64, matched: usize },
    /// Not used, and why (a sentence for the report).
    NotUsed(String),
}

/// The record's Tables 4-5 if it covers the plan's shear subset with more seeds than this run and
/// holds this run's tests (`this_run`, from its table4.csv) bit for bit; written into `out`.
pub fn recorded_shear(record: &Path, scale: Scale, shear_alphas: &[f64], shear_p: &[f64], this_run: &[Table4Row], out: &Path) -> Result<Recorded> {
    let file = record.join("table4.csv");
    if scale != Scale::Reduced {
        return Ok(Recorded::NotUsed("the recorded several-seed shear tests are of the reduced scale".into()));
    }
    if !file.exists() {
        return Ok(Recorded::NotUsed(format!("no recorded several-seed shear tests at {}", file.display())));
    }
    let rows: Vec<Table4Row> = crate::io::read_csv(&file)?;
    let covers = Sheared::of_rows(&rows, scale);
    let this_seeds = this_run.iter().map(|r| r.seed).max().unwrap_or(0);
    if covers.alphas != shear_alphas || covers.p_percent != shear_p {
        return Ok(Recorded::NotUsed(format!(
            "the record covers alpha {:?} at P {:?} %, this report's shear subset alpha {shear_alphas:?} at P {shear_p:?} %",
            covers.alphas, covers.p_percent
        )));
    }
    if covers.seeds <= this_seeds {
        return Ok(Recorded::NotUsed(format!("the record holds {} seed(s), this run {this_seeds}", covers.seeds)));
    }
    for t in this_run {
        let twin = rows.iter().find(|r| (r.alpha, r.case, r.p_percent, r.seed) == (t.alpha, t.case, t.p_percent, t.seed));
        match twin {
            Some(r) if r.bimix_deg == t.bimix_deg => {}
            Some(r) => {
                return Ok(Recorded::NotUsed(format!(
                    "the record's alpha {} P {} % case {} seed {} peaks at {:.6} deg, this run's at {:.6} deg: it was made with other physics, \
                     so it is not this build's",
                    t.alpha, t.p_percent, t.case, t.seed, r.bimix_deg, t.bimix_deg
                )))
            }
            None => return Ok(Recorded::NotUsed(format!("the record lacks alpha {} P {} % case {} seed {}", t.alpha, t.p_percent, t.case, t.seed))),
        }
    }
    let tables = tables_from_tests(rows, &[], &covers, 0.0, out)?;
    Ok(Recorded::Used { tables, seeds: covers.seeds, matched: this_run.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: u32, p: f64, seed: u64, deg: f64) -> Table4Row {
        Table4Row { alpha: 2.0, case, p_percent: p, paper_deg: None, bimix_deg: deg, diff_deg: None, peak_at_end: false, displacement_at_peak_mm: 1.0, wall_seconds: 1.0, seed }
    }

    /// A record of 3 seeds at P 0, 50, 100 whose difference curves cross 1 deg at known P; this
    /// run's seed 1 is in it (or is not, or differs in one angle).
    fn record(dir: &Path) -> Vec<Table4Row> {
        let mut rows = vec![];
        for seed in 1..=3u64 {
            for &p in &[0.0, 50.0, 100.0] {
                // dPS = phi2 - phi1 = 0, 0.5 + 0.1 seed, 2 over P; dPL = phi3 - phi4 likewise.
                let d = if p == 0.0 { 0.0 } else if p == 50.0 { 0.5 + 0.1 * seed as f64 } else { 2.0 };
                rows.push(row(1, p, seed, 30.0));
                rows.push(row(2, p, seed, 30.0 + d));
                rows.push(row(3, p, seed, 31.0 + d));
                rows.push(row(4, p, seed, 31.0));
            }
        }
        let mut w = csv::Writer::from_path(dir.join("table4.csv")).unwrap();
        for r in &rows {
            w.serialize(r).unwrap();
        }
        w.flush().unwrap();
        rows
    }

    #[test]
    fn the_record_is_used_only_when_it_holds_this_runs_tests_bit_for_bit() {
        let rec = tempfile::tempdir().unwrap();
        let out = tempfile::tempdir().unwrap();
        let rows = record(rec.path());
        let ps = [0.0, 50.0, 100.0];
        let seed1: Vec<Table4Row> = rows.iter().filter(|r| r.seed == 1).cloned().collect();
        match recorded_shear(rec.path(), Scale::Reduced, &[2.0], &ps, &seed1, out.path()).unwrap() {
            Recorded::Used { tables, seeds, matched } => {
                assert_eq!((seeds, matched), (3, 12));
                // Each seed's onset: d = 0.5 + 0.1 s at 50 %, 2 at 100 %: 1 deg at 50 + 50 (0.5 - 0.1 s) / (1.5 - 0.1 s).
                let want: Vec<f64> = (1..=3).map(|s| 50.0 + 50.0 * (0.5 - 0.1 * s as f64) / (1.5 - 0.1 * s as f64)).collect();
                for r in &tables.table5.rows {
                    assert_eq!(r.seed_values.len(), 3, "{r:?}");
                    for (a, b) in r.seed_values.iter().zip(&want) {
                        approx::assert_abs_diff_eq!(*a, *b, epsilon = 1e-9);
                    }
                }
                assert!(out.path().join("table5.md").exists() && out.path().join("fig5_dpl.png").exists());
            }
            Recorded::NotUsed(why) => panic!("should be used: {why}"),
        }
        // One angle of this run differs from the record's: another protocol; not used, saying where.
        let mut changed = seed1.clone();
        changed[5].bimix_deg += 1e-9;
        let Recorded::NotUsed(why) = recorded_shear(rec.path(), Scale::Reduced, &[2.0], &ps, &changed, out.path()).unwrap() else { panic!("a changed angle must void the record") };
        assert!(why.contains("other physics") && why.contains("case 2"), "{why}");
        // Another P grid, the paper scale, as many seeds as the record: not used.
        assert!(matches!(recorded_shear(rec.path(), Scale::Reduced, &[2.0], &[0.0, 100.0], &seed1, out.path()).unwrap(), Recorded::NotUsed(_)));
        assert!(matches!(recorded_shear(rec.path(), Scale::Paper, &[2.0], &ps, &seed1, out.path()).unwrap(), Recorded::NotUsed(_)));
        let all3: Vec<Table4Row> = rows.clone();
        assert!(matches!(recorded_shear(rec.path(), Scale::Reduced, &[2.0], &ps, &all3, out.path()).unwrap(), Recorded::NotUsed(_)));
    }
}
