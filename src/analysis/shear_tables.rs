//! Tables 4 and 5 regenerated side by side with the paper's: the peak friction angle of the four
//! Table 2 cases over P (Table 4), and the threshold ranges read off the angle differences
//! dPS = phi2 - phi1 (Eq. 1, Fig. 4) and dPL = phi3 - phi4 (Eq. 2, Fig. 5) (Table 5).
//!
//! The 2D assemblies are Table 6's (same sweep folders under `out/sweeps`, so Tables 4-6 share
//! one preparation per case); each is sheared four times, resumably (`shear_caseK/summary.json`
//! marks a finished test).

use super::tables::{TablePlan, TableResult, TableRow};
use crate::error::{BimixError, Result};
use crate::io::{read_shear_summary, write_atomic, write_shear};
use crate::plot::{Chart, Series};
use crate::protocol::shear::{shear_prepared_on_current_pool, ShearSummary};
use crate::protocol::{longest_first, run_jobs_in_order, Silent};
use crate::quantity::{Reading, Side, Table};
use crate::sweep::Case;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The paper's Table 4 (reference/paper/table4.toml).
#[derive(Clone, Debug, Deserialize)]
pub struct PaperTable4 {
    pub row: Vec<PaperTable4Row>,
    pub meta: PaperMeta,
}
#[derive(Clone, Debug, Deserialize)]
pub struct PaperMeta {
    pub p_percent: Vec<f64>,
}
#[derive(Clone, Debug, Deserialize)]
pub struct PaperTable4Row {
    pub alpha: f64,
    pub case1: Vec<f64>,
    pub case2: Vec<f64>,
    pub case3: Vec<f64>,
    pub case4: Vec<f64>,
}

impl PaperTable4Row {
    pub fn case(&self, k: u32) -> &[f64] {
        match k {
            1 => &self.case1,
            2 => &self.case2,
            3 => &self.case3,
            _ => &self.case4,
        }
    }
}

/// The paper's Table 5 (reference/paper/table5.toml): ranges lo <= P < hi.
#[derive(Clone, Debug, Deserialize)]
pub struct PaperTable5 {
    pub row: Vec<PaperTable5Row>,
}
#[derive(Clone, Debug, Deserialize)]
pub struct PaperTable5Row {
    pub alpha: f64,
    pub ps: Range,
    pub pl: Range,
}
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
}

fn load<T: serde::de::DeserializeOwned>(name: &str) -> Result<T> {
    let path = crate::paper::reference_dir().join("paper").join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| BimixError::io(&path, e))?;
    toml::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })
}

pub fn paper_table4() -> Result<PaperTable4> {
    load("table4.toml")
}
pub fn paper_table5() -> Result<PaperTable5> {
    load("table5.toml")
}

/// The angle difference (deg) at which a contact type counts as contributing.
pub use crate::quantity::ONSET_DEG;

/// Read a threshold range off an angle-difference curve the way Table 5 reads Figs. 4-5: the
/// threshold lies between the last P below `ONSET_DEG` and the first P at or above it. Applied to
/// the paper's own Table 4 this gives its Table 5 exactly (a test).
pub fn onset_range(p: &[f64], diff: &[f64]) -> Option<Range> {
    // (1e-9: the paper's one-decimal angles differ by exactly 1.0 at alpha 5, P 40 %.)
    let k = diff.iter().position(|&d| d >= ONSET_DEG - 1e-9)?;
    (k > 0).then(|| Range { lo: p[k - 1], hi: p[k] })
}

/// One row of table4.csv.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Table4Row {
    pub alpha: f64,
    pub case: u32,
    pub p_percent: f64,
    pub paper_deg: Option<f64>,
    pub bimix_deg: f64,
    pub diff_deg: Option<f64>,
    /// bimix's peak was the last row of the run (a lower bound).
    pub peak_at_end: bool,
    pub displacement_at_peak_mm: f64,
    pub wall_seconds: f64,
}

/// Tables 4 and 5 from one set of shear tests (they are written together).
pub struct ShearTables {
    pub table4: TableResult,
    pub table5: TableResult,
}

/// Run (or reuse) the preparations of Table 6's plan and the four shear tests of each seed-1 case
/// whose P is in `shear_p` (all of the plan's when None), then write table4.{md,csv},
/// table5.{md,csv} and the Fig. 4-5 charts; both tables come back as data (rows and Markdown).
pub fn run_shear_tables(plan: &TablePlan, shear_p: Option<&[f64]>, out: &Path, jobs: usize) -> Result<ShearTables> {
    let t0 = Instant::now();
    let scale = plan.scale;
    let list = plan.alphas.clone();
    let t4 = paper_table4()?;
    let t5 = paper_table5()?;
    let mut all: Vec<Table4Row> = vec![];
    let mut failures: Vec<String> = vec![];
    // Every alpha's preparations in one queue, then every shear test in one queue, the most
    // expensive first (both cores busy to the end).
    let prepared = plan.prepare_all(Table::Six, out, jobs, "prepare")?;
    let (specs, dirs) = (&prepared.specs, &prepared.dirs);
    // One assembly per case, as the paper: seed 1.
    let mut tasks: Vec<(usize, Case, u32)> = vec![];
    for (a, spec) in specs.iter().enumerate() {
        for c in spec.cases().into_iter().filter(|c| c.seed == 1 && shear_p.is_none_or(|ps| ps.contains(&c.p_percent))) {
            tasks.extend((1..=4).map(|k| (a, c.clone(), k)));
        }
    }
    let cost: Vec<f64> = tasks.iter().map(|(a, c, _)| specs[*a].case_scene(c).estimated_cost()).collect();
    let template = "shear [{elapsed_precise}] {bar:30} {pos}/{len} tests (eta {eta})";
    let results: Vec<Result<ShearSummary>> = run_jobs_in_order(&tasks, &longest_first(&cost), jobs, template, |(a, c, k)| {
        let case_dir = specs[*a].case_dir(&dirs[*a], c);
        let sdir = case_dir.join(format!("shear_case{k}"));
        match read_shear_summary(&sdir.join("summary.json")) {
            Ok(s) => Ok(s),
            Err(_) => shear_prepared_on_current_pool(&case_dir, *k, None, &Silent).and_then(|o| write_shear(&sdir, &o).map(|_| o.summary)),
        }
    })?;
    for ((a, c, k), r) in tasks.iter().zip(results) {
        let alpha = list[*a];
        let paper_row = t4.row.iter().find(|r| r.alpha == alpha);
        let what = format!("alpha {alpha}, P = {}%, case {k}", c.p_percent);
        let s = match r {
            Ok(s) => s,
            // A test the guard stopped is a result too: its cell says so, the table goes on.
            Err(e @ BimixError::Unstable { .. }) => {
                failures.push(format!("{what}: {e}"));
                continue;
            }
            Err(e) => return Err(BimixError::Input { what, detail: e.to_string() }),
        };
        let paper = paper_row.and_then(|r| {
            let k = t4.meta.p_percent.iter().position(|&p| p == s.p_percent)?;
            r.case(s.case).get(k).copied()
        });
        all.push(Table4Row {
            alpha,
            case: s.case,
            p_percent: s.p_percent,
            paper_deg: paper,
            bimix_deg: s.phi_max_deg,
            diff_deg: paper.map(|p| s.phi_max_deg - p),
            peak_at_end: s.peak_at_end,
            displacement_at_peak_mm: s.displacement_at_peak_m * 1e3,
            wall_seconds: s.wall_seconds,
        });
    }
    all.sort_by(|a, b| (a.alpha, a.case, a.p_percent).partial_cmp(&(b.alpha, b.case, b.p_percent)).unwrap());
    let wall_seconds = t0.elapsed().as_secs_f64();
    let cost: f64 = all.iter().map(|r| r.wall_seconds).sum();

    // Table 4 as Markdown: per alpha, one line per case, "bimix (paper)" per P.
    let ps: Vec<f64> = shear_p.map(|p| p.to_vec()).unwrap_or_else(|| plan.p_percent.clone());
    let mut md4 = String::new();
    let _ = writeln!(md4, "# Table 4 (2D): peak friction angle phi_max (deg), bimix (paper), {scale:?} scale\n");
    let _ = writeln!(md4, "Boxes as Table 6 at this scale; shear displacement shear.displacement_fraction x B (default 6 %); a `*` marks a peak at the end of the run.\n");
    let _ = writeln!(md4, "| alpha | case | {} |", ps.iter().map(|p| format!("P {p}")).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(md4, "|---|---|{}", "---|".repeat(ps.len()));
    for &alpha in &list {
        for k in 1..=4 {
            let cells: Vec<String> = ps
                .iter()
                .map(|&p| match all.iter().find(|r| r.alpha == alpha && r.case == k && r.p_percent == p) {
                    Some(r) => format!(
                        "{:.1}{} ({})",
                        r.bimix_deg,
                        if r.peak_at_end { "*" } else { "" },
                        r.paper_deg.map(|x| format!("{x:.1}")).unwrap_or("-".into())
                    ),
                    None => "stopped".into(),
                })
                .collect();
            let _ = writeln!(md4, "| {alpha} | {k} | {} |", cells.join(" | "));
        }
    }
    let diffs: Vec<f64> = all.iter().filter_map(|r| r.diff_deg).collect();
    if !diffs.is_empty() {
        let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
        let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
        let _ = writeln!(md4, "\nbimix - paper over {} cells: mean {mean:+.1} deg, rms {rms:.1} deg.", diffs.len());
    }
    if !failures.is_empty() {
        let _ = writeln!(md4, "\n{} test(s) stopped by the stability guard (cells `stopped`; rerunning repeats them):\n", failures.len());
        for f in &failures {
            let _ = writeln!(md4, "- {f}");
        }
    }
    let _ = writeln!(md4, "\nShear tests: {} ({cost:.0} s of test time; this run {wall_seconds:.0} s wall, reused tests count zero).", all.len());

    // Table 5: onset ranges of dPS and dPL.
    let mut md5 = String::new();
    let _ = writeln!(md5, "# Table 5 (2D): threshold ranges from the angle differences, {scale:?} scale\n");
    let _ = writeln!(md5, "dPS = phi2 - phi1 (Eq. 1), dPL = phi3 - phi4 (Eq. 2); a range is [last P with d < {ONSET_DEG} deg, first P with d >= {ONSET_DEG} deg),");
    let _ = writeln!(md5, "the rule that turns the paper's Table 4 into its Table 5 exactly.\n");
    let grid: Vec<String> = ps.iter().map(|p| format!("{p}")).collect();
    let _ = writeln!(md5, "| threshold | alpha | paper | bimix | d (deg) at P = {} |", grid.join(", "));
    let _ = writeln!(md5, "|---|---|---|---|---|");
    let mut rows5: Vec<TableRow> = vec![];
    let mut fig4 = vec![];
    let mut fig5 = vec![];
    let fmt = |r: Option<Range>| r.map(|r| format!("{} <= P < {}", r.lo, r.hi)).unwrap_or_else(|| "-".into());
    for &alpha in &list {
        let phi = |k: u32| -> Vec<Option<f64>> {
            ps.iter().map(|&p| all.iter().find(|r| r.alpha == alpha && r.case == k && r.p_percent == p).map(|r| r.bimix_deg)).collect()
        };
        let (c1, c2, c3, c4) = (phi(1), phi(2), phi(3), phi(4));
        let paper = t5.row.iter().find(|r| r.alpha == alpha);
        for (side, a, b, paper_range, fig) in [(Side::Small, &c2, &c1, paper.map(|r| r.ps), &mut fig4), (Side::Large, &c3, &c4, paper.map(|r| r.pl), &mut fig5)] {
            let name = side.name();
            let pts: Vec<(f64, f64)> = ps.iter().zip(a.iter().zip(b.iter())).filter_map(|(&p, (x, y))| Some((p, (*x)? - (*y)?))).collect();
            let pv: Vec<f64> = pts.iter().map(|x| x.0).collect();
            let dv: Vec<f64> = pts.iter().map(|x| x.1).collect();
            let ours = onset_range(&pv, &dv);
            let _ = writeln!(
                md5,
                "| {name} | {alpha} | {} | {} | {} |",
                fmt(paper_range),
                fmt(ours),
                dv.iter().map(|d| format!("{d:.1}")).collect::<Vec<_>>().join(", ")
            );
            let mid = |r: Option<Range>| r.map(|r| 0.5 * (r.lo + r.hi));
            rows5.push(TableRow {
                quantity: Reading::RangeMidpoint(side),
                alpha,
                paper_percent: mid(paper_range),
                ours_percent: mid(ours),
                diff_points: match (mid(paper_range), mid(ours)) {
                    (Some(x), Some(y)) => Some(y - x),
                    _ => None,
                },
                seed_std_points: None,
                seeds: 1,
                seed_values: vec![],
            });
            fig.push(Series { name: format!("alpha = {alpha}"), points: pts.iter().map(|&(p, d)| (p, d, 0.0)).collect(), line: true, hollow: false });
            if let Some(r) = t4.row.iter().find(|r| r.alpha == alpha) {
                let (ka, kb) = if side == Side::Small { (2, 1) } else { (3, 4) };
                let pp: Vec<(f64, f64, f64)> = t4.meta.p_percent.iter().enumerate().map(|(i, &p)| (p, r.case(ka)[i] - r.case(kb)[i], 0.0)).collect();
                fig.push(Series { name: format!("paper alpha = {alpha}"), points: pp, line: false, hollow: true });
            }
        }
    }
    for (stem, name, series) in [("fig4_dps", "dPS = phi2 - phi1 (deg)", fig4), ("fig5_dpl", "dPL = phi3 - phi4 (deg)", fig5)] {
        Chart {
            title: format!("{name} against P (Fig. {})", if stem.starts_with("fig4") { 4 } else { 5 }),
            x_label: "P, large content by mass (%)".into(),
            y_label: name.into(),
            series,
            hlines: vec![(ONSET_DEG, format!("onset {ONSET_DEG} deg"))],
            vlines: vec![],
            log_x: false,
            log_y: false,
            labels: vec![],
            ..Default::default()
        }
        .save(&out.join(stem))?;
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &all {
        w.serialize(r).map_err(|e| BimixError::Input { what: "csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("table4.csv"), &w.into_inner().expect("in memory"))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows5 {
        w.serialize(r).map_err(|e| BimixError::Input { what: "csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("table5.csv"), &w.into_inner().expect("in memory"))?;
    write_atomic(&out.join("table4.md"), md4.as_bytes())?;
    write_atomic(&out.join("table5.md"), md5.as_bytes())?;
    let rows4 = all.iter()
                .map(|r| TableRow {
                    quantity: Reading::PhiMax { case: r.case, p_percent: r.p_percent },
                    alpha: r.alpha,
                    paper_percent: r.paper_deg,
                    ours_percent: Some(r.bimix_deg),
                    diff_points: r.diff_deg,
                    seed_std_points: None,
                    seeds: 1,
                    seed_values: vec![],
                })
                .collect();
    Ok(ShearTables {
        table4: TableResult { rows: rows4, markdown: md4, wall_seconds },
        table5: TableResult { rows: rows5, markdown: md5, wall_seconds },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_onset_rule_turns_the_papers_table_4_into_its_table_5() {
        let t4 = paper_table4().unwrap();
        let t5 = paper_table5().unwrap();
        for r5 in &t5.row {
            let r4 = t4.row.iter().find(|r| r.alpha == r5.alpha).unwrap();
            let d = |a: u32, b: u32| -> Vec<f64> { r4.case(a).iter().zip(r4.case(b)).map(|(x, y)| x - y).collect() };
            assert_eq!(onset_range(&t4.meta.p_percent, &d(2, 1)), Some(r5.ps), "PS alpha {}", r5.alpha);
            assert_eq!(onset_range(&t4.meta.p_percent, &d(3, 4)), Some(r5.pl), "PL alpha {}", r5.alpha);
        }
    }
}
