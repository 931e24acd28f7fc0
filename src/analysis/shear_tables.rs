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
use crate::stats::mean_std;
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

/// The P at which an angle-difference curve first reaches `ONSET_DEG`, linear between the two
/// sheared P that bracket it ([`onset_range`]'s bracket): one seed's onset as a number, so that the
/// seeds' onsets have a mean and a spread.
pub fn onset_crossing(p: &[f64], diff: &[f64]) -> Option<f64> {
    let r = onset_range(p, diff)?;
    let k = p.iter().position(|&x| x == r.hi)?;
    let (d0, d1) = (diff[k - 1], diff[k]);
    // d0 < ONSET_DEG <= d1 (up to the 1e-9 of the rule): d1 > d0.
    Some(if d1 > d0 { r.lo + ((ONSET_DEG - d0) / (d1 - d0)).clamp(0.0, 1.0) * (r.hi - r.lo) } else { r.hi })
}

/// Serde default of Table4Row::seed (files written when only seed 1 was sheared).
fn seed_one() -> u64 {
    1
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
    /// The assembly's seed (1: the paper's one assembly per case).
    #[serde(default = "seed_one")]
    pub seed: u64,
}

/// Tables 4 and 5 from one set of shear tests (they are written together).
pub struct ShearTables {
    pub table4: TableResult,
    pub table5: TableResult,
}

/// Run (or reuse) the preparations of Table 6's plan and the four shear tests of each case of
/// seeds 1..=`shear_seeds` whose P is in `shear_p` (all of the plan's when None), then write
/// table4.{md,csv}, table5.{md,csv} and the Fig. 4-5 charts; both tables come back as data (rows
/// and Markdown). One seed is the paper's design; with more, Table 4's cells are seed means and
/// Table 5's onset is read on the seeds' mean difference curve, with each seed's onset beside it.
pub fn run_shear_tables(plan: &TablePlan, shear_p: Option<&[f64]>, shear_seeds: u64, out: &Path, jobs: usize) -> Result<ShearTables> {
    if !(1..=plan.seeds).contains(&shear_seeds) {
        return Err(BimixError::invalid("shear_seeds", shear_seeds, &format!("shears prepared assemblies: 1 to the plan's {} seed(s)", plan.seeds)));
    }
    let t0 = Instant::now();
    let scale = plan.scale;
    let list = plan.alphas.clone();
    let t4 = paper_table4()?;
    let mut all: Vec<Table4Row> = vec![];
    let mut failures: Vec<Stopped> = vec![];
    // Every alpha's preparations in one queue, then every shear test in one queue, the most
    // expensive first (both cores busy to the end).
    let prepared = plan.prepare_all(Table::Six, out, jobs, "prepare")?;
    let (specs, dirs) = (&prepared.specs, &prepared.dirs);
    // One assembly per case and seed (the paper: one, seed 1).
    let mut tasks: Vec<(usize, Case, u32)> = vec![];
    for (a, spec) in specs.iter().enumerate() {
        for c in spec.cases().into_iter().filter(|c| c.seed <= shear_seeds && shear_p.is_none_or(|ps| ps.contains(&c.p_percent))) {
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
        let what = format!("alpha {alpha}, P = {}%, case {k}, seed {}", c.p_percent, c.seed);
        let s = match r {
            Ok(s) => s,
            // A test the guard stopped is a result too: its cell says so, the table goes on.
            Err(e @ BimixError::Unstable { cause, .. }) => {
                failures.push(Stopped { what: format!("{what}: {e}"), cause });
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
            seed: c.seed,
        });
    }
    let ps: Vec<f64> = shear_p.map(|p| p.to_vec()).unwrap_or_else(|| plan.p_percent.clone());
    tables_from_tests(all, &failures, &Sheared { alphas: list, p_percent: ps, seeds: shear_seeds, scale }, t0.elapsed().as_secs_f64(), out)
}

/// A shear test the stability guard stopped: which, with the guard's message, and why.
#[derive(Clone, Debug)]
pub struct Stopped {
    pub what: String,
    pub cause: crate::error::Instability,
}

/// What a set of shear tests covers: the alphas, the sheared P and the seeds 1..=seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Sheared {
    pub alphas: Vec<f64>,
    pub p_percent: Vec<f64>,
    pub seeds: u64,
    pub scale: super::tables::Scale,
}

impl Sheared {
    /// What the rows of a table4.csv cover (alphas, P and seeds as they appear in it).
    pub fn of_rows(rows: &[Table4Row], scale: super::tables::Scale) -> Sheared {
        let mut alphas: Vec<f64> = rows.iter().map(|r| r.alpha).collect();
        let mut p_percent: Vec<f64> = rows.iter().map(|r| r.p_percent).collect();
        for v in [&mut alphas, &mut p_percent] {
            v.sort_by(f64::total_cmp);
            v.dedup();
        }
        Sheared { alphas, p_percent, seeds: rows.iter().map(|r| r.seed).max().unwrap_or(1), scale }
    }
}

/// Tables 4 and 5 from finished shear tests (`all`, and the tests the guard stopped, as
/// sentences): table4.{md,csv}, table5.{md,csv} and the Fig. 4-5 charts into `out`, and both
/// tables as data. The reading [`run_shear_tables`] applies to the tests it ran, and the report to
/// a recorded table4.csv.
pub fn tables_from_tests(mut all: Vec<Table4Row>, failures: &[Stopped], what: &Sheared, wall_seconds: f64, out: &Path) -> Result<ShearTables> {
    std::fs::create_dir_all(out).map_err(|e| BimixError::io(out, e))?;
    let (t4, t5) = (paper_table4()?, paper_table5()?);
    let Sheared { alphas: list, p_percent: ps, seeds: shear_seeds, scale } = what.clone();
    all.sort_by(|a, b| (a.alpha, a.case, a.p_percent, a.seed).partial_cmp(&(b.alpha, b.case, b.p_percent, b.seed)).unwrap());
    let seeds: Vec<u64> = (1..=shear_seeds).collect();
    // A cell's tests over the seeds, and their mean angle.
    let cell = |alpha: f64, k: u32, p: f64| -> Vec<&Table4Row> { all.iter().filter(|r| r.alpha == alpha && r.case == k && r.p_percent == p).collect() };
    let cost: f64 = all.iter().map(|r| r.wall_seconds).sum();

    // Table 4 as Markdown: per alpha, one line per case, "bimix (paper)" per P.
    let mut md4 = String::new();
    let _ = writeln!(md4, "# Table 4 (2D): peak friction angle phi_max (deg), bimix (paper), {scale:?} scale\n");
    let _ = writeln!(md4, "Boxes as Table 6 at this scale; shear displacement shear.displacement_fraction x B (default 6 %); a `*` marks a peak at the end of the run.");
    if shear_seeds > 1 {
        let _ = writeln!(md4, "Each cell: the mean over seeds 1-{shear_seeds} +- their standard deviation [the seeds that finished].");
    }
    let _ = writeln!(md4);
    let _ = writeln!(md4, "| alpha | case | {} |", ps.iter().map(|p| format!("P {p}")).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(md4, "|---|---|{}", "---|".repeat(ps.len()));
    for &alpha in &list {
        for k in 1..=4 {
            let cells: Vec<String> = ps
                .iter()
                .map(|&p| {
                    let c = cell(alpha, k, p);
                    let Some(first) = c.first() else { return "stopped".into() };
                    let (m, sd) = mean_std(&c.iter().map(|r| r.bimix_deg).collect::<Vec<_>>());
                    let spread = if shear_seeds > 1 { format!(" +-{sd:.1} [{}]", c.len()) } else { String::new() };
                    format!(
                        "{m:.1}{spread}{} ({})",
                        if c.iter().any(|r| r.peak_at_end) { "*" } else { "" },
                        first.paper_deg.map(|x| format!("{x:.1}")).unwrap_or("-".into())
                    )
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
        for f in failures {
            let _ = writeln!(md4, "- {}", f.what);
        }
        if failures.iter().any(|f| f.cause == crate::error::Instability::Overlap) {
            // Measured, not inferred: reference/results_reduced/guard_table3/.
            let _ = writeln!(
                md4,
                "\nAn overlap stop is the N/m reading of Table 3's stiffness (1.5e7 N/m: the overlaps of large disks on small ones under \
                 100 kPa). Read as printed, kN/m (x1000), the overlaps are 1,000 times smaller and such a test finishes, at ~32x the steps and \
                 on a stiffer prepared state (`--set 'material.kn=\"1.5e7 kN/m\"'` and the same for ks, wall_kn, wall_ks, prepared anew): \
                 measured on alpha 9.5 P 80 % case 2 in reference/results_reduced/guard_table3/."
            );
        }
    }
    let _ = writeln!(md4, "\nShear tests: {} ({cost:.0} s of test time; this run {wall_seconds:.0} s wall, reused tests count zero).", all.len());

    // Table 5: onset ranges of dPS and dPL.
    let mut md5 = String::new();
    let _ = writeln!(md5, "# Table 5 (2D): threshold ranges from the angle differences, {scale:?} scale\n");
    let _ = writeln!(md5, "dPS = phi2 - phi1 (Eq. 1), dPL = phi3 - phi4 (Eq. 2); a range is [last P with d < {ONSET_DEG} deg, first P with d >= {ONSET_DEG} deg),");
    let _ = writeln!(md5, "the rule that turns the paper's Table 4 into its Table 5 exactly.\n");
    let grid: Vec<String> = ps.iter().map(|p| format!("{p}")).collect();
    if shear_seeds > 1 {
        let _ = writeln!(
            md5,
            "Seeds 1-{shear_seeds}: bimix's range is read on the seeds' mean difference curve (d below: mean +- sd); each seed's onset, linear between \
             its bracketing P, gives the onset's mean +- sd over the seeds that reach it.\n"
        );
    }
    let _ = writeln!(md5, "| threshold | alpha | paper | bimix | onset P per seed (%) | d (deg) at P = {} |", grid.join(", "));
    let _ = writeln!(md5, "|---|---|---|---|---|---|");
    let mut rows5: Vec<TableRow> = vec![];
    let mut fig4 = vec![];
    let mut fig5 = vec![];
    let fmt = |r: Option<Range>| r.map(|r| format!("{} <= P < {}", r.lo, r.hi)).unwrap_or_else(|| "-".into());
    for &alpha in &list {
        let phi = |k: u32, seed: u64| -> Vec<Option<f64>> {
            ps.iter().map(|&p| all.iter().find(|r| r.alpha == alpha && r.case == k && r.p_percent == p && r.seed == seed).map(|r| r.bimix_deg)).collect()
        };
        let paper = t5.row.iter().find(|r| r.alpha == alpha);
        for (side, ka, kb, paper_range, fig) in [(Side::Small, 2, 1, paper.map(|r| r.ps), &mut fig4), (Side::Large, 3, 4, paper.map(|r| r.pl), &mut fig5)] {
            let name = side.name();
            // Each seed's difference curve over the P where both its tests finished.
            let curves: Vec<Vec<(f64, f64)>> = seeds
                .iter()
                .map(|&seed| {
                    let (a, b) = (phi(ka, seed), phi(kb, seed));
                    ps.iter().zip(a.iter().zip(b.iter())).filter_map(|(&p, (x, y))| Some((p, (*x)? - (*y)?))).collect()
                })
                .collect();
            // The mean curve: at each P, the seeds that have it.
            let mean: Vec<(f64, f64, f64)> = ps
                .iter()
                .filter_map(|&p| {
                    let d: Vec<f64> = curves.iter().filter_map(|c| c.iter().find(|x| x.0 == p).map(|x| x.1)).collect();
                    (!d.is_empty()).then(|| {
                        let (m, sd) = mean_std(&d);
                        (p, m, if d.len() > 1 { sd } else { 0.0 })
                    })
                })
                .collect();
            let pv: Vec<f64> = mean.iter().map(|x| x.0).collect();
            let dv: Vec<f64> = mean.iter().map(|x| x.1).collect();
            let ours = onset_range(&pv, &dv);
            let onsets: Vec<f64> = curves
                .iter()
                .filter_map(|c| onset_crossing(&c.iter().map(|x| x.0).collect::<Vec<_>>(), &c.iter().map(|x| x.1).collect::<Vec<_>>()))
                .collect();
            let with_curve = curves.iter().filter(|c| !c.is_empty()).count();
            let per_seed = match onsets.len() {
                0 => "-".to_string(),
                1 => format!("{:.1} ({} of {with_curve})", onsets[0], 1),
                n => {
                    let (m, sd) = mean_std(&onsets);
                    format!("{m:.1} +- {sd:.1} ({n} of {with_curve})")
                }
            };
            let d_cells: Vec<String> =
                mean.iter().map(|&(_, m, sd)| if shear_seeds > 1 { format!("{m:.1}+-{sd:.1}") } else { format!("{m:.1}") }).collect();
            let _ = writeln!(md5, "| {name} | {alpha} | {} | {} | {per_seed} | {} |", fmt(paper_range), fmt(ours), d_cells.join(", "));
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
                seed_std_points: (onsets.len() > 1).then(|| mean_std(&onsets).1),
                seeds: onsets.len().max(1),
                // Each seed's own onset (linear between its bracketing P): the verdict's interval.
                seed_values: onsets.clone(),
            });
            fig.push(Series { name: format!("alpha = {alpha}"), points: mean.clone(), line: true, hollow: false });
            if let Some(r) = t4.row.iter().find(|r| r.alpha == alpha) {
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
            // Where it hides no point or seed bar (the middle right sat on P 100 %'s bar).
            legend_at: crate::plot::LegendAt::Auto,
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
    // Table 4's rows: one per cell, the mean over its seeds.
    let mut rows4: Vec<TableRow> = vec![];
    for &alpha in &list {
        for k in 1..=4 {
            for &p in &ps {
                let c = cell(alpha, k, p);
                let Some(first) = c.first() else { continue };
                let v: Vec<f64> = c.iter().map(|r| r.bimix_deg).collect();
                let (m, sd) = mean_std(&v);
                rows4.push(TableRow {
                    quantity: Reading::PhiMax { case: k, p_percent: p },
                    alpha,
                    paper_percent: first.paper_deg,
                    ours_percent: Some(m),
                    diff_points: first.paper_deg.map(|x| m - x),
                    seed_std_points: (v.len() > 1).then_some(sd),
                    seeds: v.len(),
                    seed_values: v,
                });
            }
        }
    }
    Ok(ShearTables {
        table4: TableResult { rows: rows4, markdown: md4, wall_seconds },
        table5: TableResult { rows: rows5, markdown: md5, wall_seconds },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seeds_onset_is_linear_between_its_bracketing_p() {
        let p = [0.0, 10.0, 20.0, 30.0];
        // Crosses 1 deg between 10 % (0.6) and 20 % (1.4): at 15 %.
        assert_eq!(onset_crossing(&p, &[0.2, 0.6, 1.4, 2.0]), Some(15.0));
        assert_eq!(onset_range(&p, &[0.2, 0.6, 1.4, 2.0]), Some(Range { lo: 10.0, hi: 20.0 }));
        // Exactly at a sheared P: that P; never reached, or already at the first P: none.
        assert_eq!(onset_crossing(&p, &[0.2, 1.0, 1.4, 2.0]), Some(10.0));
        assert_eq!(onset_crossing(&p, &[0.2, 0.3, 0.4, 0.5]), None);
        assert_eq!(onset_crossing(&p, &[1.2, 1.3, 1.4, 1.5]), None);
    }

    /// A test the guard stopped leaves its cell `stopped`, is listed with the guard's message, and,
    /// when an overlap stopped it, the table names the reading of Table 3 that lets it finish.
    #[test]
    fn a_stopped_test_is_named_in_its_cell_and_an_overlap_stop_gets_the_table_3_note() {
        let row = |case: u32, p: f64| Table4Row {
            alpha: 9.5,
            case,
            p_percent: p,
            paper_deg: None,
            bimix_deg: 30.0 + case as f64,
            diff_deg: None,
            peak_at_end: false,
            displacement_at_peak_mm: 1.0,
            wall_seconds: 1.0,
            seed: 1,
        };
        // P 0 and 50: every case but case 2 at 50 finished.
        let rows: Vec<Table4Row> = [0.0, 50.0].iter().flat_map(|&p| (1..=4).map(move |k| (k, p))).filter(|&(k, p)| !(k == 2 && p == 50.0)).map(|(k, p)| row(k, p)).collect();
        let what = Sheared { alphas: vec![9.5], p_percent: vec![0.0, 50.0], seeds: 1, scale: super::super::tables::Scale::Reduced };
        let out = tempfile::tempdir().unwrap();
        let stop = |cause| vec![Stopped { what: "alpha 9.5, P = 50%, case 2, seed 1: unstable run at step 7".into(), cause }];
        let t = tables_from_tests(rows.clone(), &stop(crate::error::Instability::Overlap), &what, 0.0, out.path()).unwrap();
        let md = &t.table4.markdown;
        assert!(md.contains("| 9.5 | 2 | 32.0 (-) | stopped |"), "{md}");
        assert!(md.contains("1 test(s) stopped") && md.contains("- alpha 9.5, P = 50%, case 2, seed 1: unstable run at step 7"), "{md}");
        assert!(md.contains("kN/m") && md.contains("guard_table3"), "{md}");
        // A speed stop is not the stiffness's reading: no Table 3 note.
        let t = tables_from_tests(rows, &stop(crate::error::Instability::Speed), &what, 0.0, out.path()).unwrap();
        assert!(t.table4.markdown.contains("1 test(s) stopped") && !t.table4.markdown.contains("kN/m"), "{}", t.table4.markdown);
    }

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
