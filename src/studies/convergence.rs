//! The box-convergence study: the thresholds of Tables 6 and 7 against the box width in large
//! diameters, from the report's reduced box to Table 1's (and beyond it where that is cheap),
//! several seeds a box. A box is converged for a threshold when the threshold's difference from
//! the largest box's lies within +-MARGIN_POINTS by an equivalence test (Welch's 90 % interval
//! over the two boxes' per-seed values, as the cross-check judges codes); with few seeds that
//! interval is wide and the verdict says `inconclusive`, which is the honest answer.
//!
//! Each (alpha, box) is one sweep folder under OUT/sweeps, so a stopped study resumes where it
//! was (finished cases are reused) and a `bimix tables --scale paper` sweep can be copied in.

use crate::analysis::tables::{alpha_rows, paper_p_grid, Scale, TablePlan, TableRow};
use crate::error::{BimixError, Result};
use crate::io::write_atomic;
use crate::plot::{Chart, LegendAt, Series};
use crate::record::Summary;
use crate::quantity::{Reading, Table};
use crate::stats::{mean_std, welch, Verdict};
use crate::sweep::{run_sweeps_keeping, SweepSpec};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The threshold shift (points of P) a box may leave against the largest box and count as
/// converged: well below the 3-8 points by which the reduced boxes differ from Table 1's.
pub const MARGIN_POINTS: f64 = 1.0;

/// One box of the study: a table's alpha at a box side (mm) with its circle clearance (DL).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BoxPoint {
    pub table: Table,
    pub alpha: f64,
    pub box_mm: f64,
    pub clearance_dl: f64,
}

impl BoxPoint {
    /// The box side in nominal large diameters (DS = 1 mm: DL = alpha mm).
    pub fn box_dl(&self) -> f64 {
        self.box_mm / self.alpha
    }
    fn dim(&self) -> u32 {
        self.table.dim()
    }
    fn folder(&self, out: &Path) -> PathBuf {
        out.join("sweeps").join(format!("{}d_alpha{}_b{}", self.dim(), self.alpha, self.box_mm))
    }
    fn sweep(&self, seeds: u64, p_percent: &[f64]) -> Result<SweepSpec> {
        let plan = TablePlan {
            scale: Scale::Paper,
            seeds,
            alphas: vec![self.alpha],
            p_percent: p_percent.to_vec(),
            box_mm: Some(self.box_mm),
            clearance_large_diameters: Some(self.clearance_dl),
        };
        plan.sweep_spec(self.table, self.alpha)
    }
}

/// The default boxes: per alpha the report's reduced box, Table 1's (2D) or 12 Dmax (3D), and one
/// between them where the two are far apart; beyond Table 1's at alpha 1 (2D, 100 mm) to ask
/// whether Table 1's box is itself converged. The clearance is the paper's 4 DL where the box
/// leaves a circle of at least 8 DL across, else the reduced table's (2 DL at alpha 5, 1.5 at 9.5);
/// 3D keeps the tables' 2 DL throughout.
pub fn default_points() -> Vec<BoxPoint> {
    let p = |table, alpha, box_mm, clearance_dl| BoxPoint { table, alpha, box_mm, clearance_dl };
    vec![
        p(Table::Six, 1.0, 25.0, 4.0),
        p(Table::Six, 1.0, 50.0, 4.0),
        p(Table::Six, 1.0, 100.0, 4.0),
        p(Table::Six, 2.0, 40.0, 4.0),
        p(Table::Six, 2.0, 100.0, 4.0),
        p(Table::Six, 5.0, 50.0, 2.0),
        p(Table::Six, 5.0, 80.0, 4.0),
        p(Table::Six, 5.0, 125.0, 4.0),
        p(Table::Six, 9.5, 64.0, 1.5),
        p(Table::Six, 9.5, 125.0, 4.0),
        p(Table::Six, 9.5, 250.0, 4.0),
        p(Table::Seven, 1.0, 9.0, 2.0),
        p(Table::Seven, 1.0, 14.0, 2.0),
        p(Table::Seven, 1.4, 13.0, 2.0),
        p(Table::Seven, 1.4, 19.0, 2.0),
        p(Table::Seven, 2.0, 18.0, 2.0),
        p(Table::Seven, 2.0, 27.0, 2.0),
    ]
}

/// One threshold at one box, and how it compares with the same threshold at the alpha's largest box.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Row {
    pub table: Table,
    pub alpha: f64,
    pub box_mm: f64,
    pub box_dl: f64,
    pub clearance_dl: f64,
    pub quantity: Reading,
    pub paper_percent: Option<f64>,
    /// The mean curve's threshold (the tables' reading).
    pub bimix_percent: Option<f64>,
    pub seed_mean_percent: Option<f64>,
    pub seed_std_points: Option<f64>,
    pub seeds: usize,
    /// Per-seed thresholds, `;`-separated.
    pub per_seed: String,
    /// Against the largest box: seed-mean difference (this - largest) and its 90 % interval.
    pub vs_largest_points: Option<f64>,
    pub vs_largest_lo: Option<f64>,
    pub vs_largest_hi: Option<f64>,
    /// `agree` (within +-MARGIN_POINTS), `differ`, `inconclusive`, or `largest` for the reference box.
    pub verdict: String,
    pub particles_at_p50: Option<usize>,
    /// Sum of the cases' own wall times (s): the box's cost.
    pub case_seconds: f64,
}

/// What a finished study returns.
pub struct Outcome {
    pub rows: Vec<Row>,
    pub markdown: String,
}

/// Run (or resume) the study's sweeps, `jobs` cases at a time, and write OUT/convergence.csv,
/// convergence.md and one chart per alpha (convergence_{dim}d_alpha{a}.png/svg).
pub fn run(points: &[BoxPoint], seeds: u64, jobs: usize, out: &Path) -> Result<Outcome> {
    if points.is_empty() {
        return Err(BimixError::invalid("--points", "(none)", "the study needs at least one box"));
    }
    if !(2..=1000).contains(&seeds) {
        return Err(BimixError::invalid("--seeds", seeds, "must lie in [2, 1000]: a box's seed spread needs two seeds at least"));
    }
    let grid = paper_p_grid();
    let specs: Vec<SweepSpec> = points.iter().map(|p| p.sweep(seeds, &grid)).collect::<Result<_>>()?;
    let dirs: Vec<PathBuf> = points.iter().map(|p| p.folder(out)).collect();
    let sweeps: Vec<(&SweepSpec, &Path)> = specs.iter().zip(&dirs).map(|(s, d)| (s, d.as_path())).collect();
    // A case the guard stopped (the paper's soft stiffness at alpha 9.5, P 90 %): the boxes are
    // judged from the cases that finished, and the page names the ones that did not.
    let outcome = run_sweeps_keeping(&sweeps, jobs, 1, "convergence", &crate::protocol::Silent)?;
    let unfinished: Vec<String> = outcome
        .stopped
        .iter()
        .map(|s| {
            let p = &points[s.sweep];
            format!("Table {} alpha {} B {} mm: P {} % seed {} did not finish: {}", p.table, p.alpha, p.box_mm, s.case.p_percent, s.case.seed, s.error)
        })
        .collect();
    if !unfinished.is_empty() {
        eprintln!("convergence: {} case(s) did not finish; the boxes are judged from the cases that did", unfinished.len());
    }
    let summaries = outcome.summaries;
    let rows = judge(points, &summaries)?;
    let mut markdown = render(&rows, seeds);
    if !unfinished.is_empty() {
        markdown += "\nCases that did not finish (each seed's threshold is read from the P values it has):\n\n";
        for u in &unfinished {
            markdown += &format!("- {u}\n");
        }
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| BimixError::Input { what: "convergence.csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("convergence.csv"), &w.into_inner().map_err(|e| BimixError::Input { what: "convergence.csv".into(), detail: e.to_string() })?)?;
    write_atomic(&out.join("convergence.md"), markdown.as_bytes())?;
    charts(&rows, out)?;
    Ok(Outcome { rows, markdown })
}

/// The rows of every box, each threshold judged against the same threshold at its alpha's
/// largest box. The Eq. 5-6 rows of Table 7 repeat the ZL readings and are left out.
pub fn judge(points: &[BoxPoint], summaries: &[Vec<Summary>]) -> Result<Vec<Row>> {
    let mut rows = vec![];
    let mut all: Vec<(BoxPoint, Vec<TableRow>, &Vec<Summary>)> = vec![];
    for (p, s) in points.iter().zip(summaries) {
        let a = alpha_rows(p.table, p.alpha, s)?;
        let kept = a.rows.into_iter().filter(|r| !matches!(r.quantity, Reading::Fit(_))).collect();
        all.push((*p, kept, s));
    }
    for (p, table_rows, s) in &all {
        let largest = all.iter().filter(|(q, _, _)| q.table == p.table && q.alpha == p.alpha).max_by(|a, b| a.0.box_mm.total_cmp(&b.0.box_mm)).expect("p itself");
        let is_largest = largest.0.box_mm == p.box_mm;
        let particles_at_p50 = s.iter().find(|x| x.p_percent == 50.0).map(|x| x.n_small + x.n_large);
        let case_seconds = s.iter().map(|x| x.wall_seconds.max(0.0)).sum();
        // A threshold this alpha has no reading of (the porosity minimum at alpha 1) is left out.
        for r in table_rows.iter().filter(|r| r.ours_percent.is_some() || !r.seed_values.is_empty()) {
            let reference = largest.1.iter().find(|x| x.quantity == r.quantity);
            let (mean, sd) = if r.seed_values.is_empty() { (None, None) } else { let (m, s) = mean_std(&r.seed_values); (Some(m), (r.seed_values.len() > 1).then_some(s)) };
            let (diff, lo, hi, verdict) = match (is_largest, reference) {
                (true, _) => (None, None, None, "largest".to_string()),
                (false, Some(x)) if r.seed_values.len() > 1 && x.seed_values.len() > 1 => {
                    let e = welch(&x.seed_values, &r.seed_values, MARGIN_POINTS);
                    (Some(e.diff), Some(e.lo), Some(e.hi), e.verdict.name().to_string())
                }
                _ => (None, None, None, "no threshold".to_string()),
            };
            rows.push(Row {
                table: p.table,
                alpha: p.alpha,
                box_mm: p.box_mm,
                box_dl: p.box_dl(),
                clearance_dl: p.clearance_dl,
                quantity: r.quantity,
                paper_percent: r.paper_percent,
                bimix_percent: r.ours_percent,
                seed_mean_percent: mean,
                seed_std_points: sd,
                seeds: r.seed_values.len(),
                per_seed: r.seed_values.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(";"),
                vs_largest_points: diff,
                vs_largest_lo: lo,
                vs_largest_hi: hi,
                verdict,
                particles_at_p50,
                case_seconds,
            });
        }
    }
    Ok(rows)
}

/// The smallest box of each (table, alpha, threshold) whose verdict against the largest is
/// `agree`, if any.
pub fn smallest_converged(rows: &[Row]) -> Vec<(Table, f64, Reading, Option<f64>)> {
    let mut out = vec![];
    for (t, a, q, of) in by_threshold(rows) {
        if of.len() < 2 {
            continue;
        }
        let agree = of.iter().filter(|r| r.verdict == Verdict::Agree.name()).map(|r| r.box_mm).fold(f64::INFINITY, f64::min);
        out.push((t, a, q, agree.is_finite().then_some(agree)));
    }
    out
}

/// The rows grouped by (table, alpha, threshold), the groups in the order they first appear.
pub fn by_threshold(rows: &[Row]) -> Vec<(Table, f64, Reading, Vec<&Row>)> {
    let mut groups: Vec<(Table, f64, Reading, Vec<&Row>)> = vec![];
    for r in rows {
        match groups.iter_mut().find(|g| g.0 == r.table && g.1 == r.alpha && g.2 == r.quantity) {
            Some(g) => g.3.push(r),
            None => groups.push((r.table, r.alpha, r.quantity, vec![r])),
        }
    }
    groups
}

fn render(rows: &[Row], seeds: u64) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Box convergence of the thresholds of Tables 6 and 7\n");
    let _ = writeln!(
        md,
        "{seeds} seeds per box, the paper's P grid (0, 10, ..., 100 %). Thresholds read as the tables read them (the mean curve's crossing; \
         per seed the same reading of that seed's curve). Each box against the largest box of its alpha: the seed-mean difference \
         and Welch's 90 % interval, `agree` when the interval lies within +-{MARGIN_POINTS} point of P, `differ` when it excludes that band, \
         `inconclusive` otherwise (more seeds would narrow it). DS = 1 mm, so B/DL = B / alpha mm.\n"
    );
    let _ = writeln!(md, "| table | alpha | B (mm) | B/DL | circle (DL) | threshold | paper (%) | bimix (%) | seed mean +- sd | vs largest box [90 % CI] | verdict | N at P 50 % | case time (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let f = |v: Option<f64>| v.map(|x| format!("{x:.1}")).unwrap_or_else(|| "-".into());
    for r in rows {
        let ci = match (r.vs_largest_points, r.vs_largest_lo, r.vs_largest_hi) {
            (Some(d), Some(lo), Some(hi)) => format!("{d:+.1} [{lo:+.1}, {hi:+.1}]"),
            _ => "-".into(),
        };
        let spread = match (r.seed_mean_percent, r.seed_std_points) {
            (Some(m), Some(s)) => format!("{m:.1} +- {s:.1}"),
            (Some(m), None) => format!("{m:.1}"),
            _ => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {spread} | {ci} | {} | {} | {:.0} |",
            r.table,
            r.alpha,
            r.box_mm,
            r.box_dl,
            r.clearance_dl,
            r.quantity,
            f(r.paper_percent),
            f(r.bimix_percent),
            r.verdict,
            r.particles_at_p50.map(|n| n.to_string()).unwrap_or_else(|| "-".into()),
            r.case_seconds
        );
    }
    let _ = writeln!(md, "\nThe smallest box that agrees with the largest (within +-{MARGIN_POINTS} point; alphas with one box left out):\n");
    for (t, a, q, b) in smallest_converged(rows) {
        let _ = writeln!(md, "- Table {t}, alpha {a}, {q}: {}", b.map(|b| format!("B = {b} mm")).unwrap_or_else(|| "none of the smaller boxes (not shown converged)".into()));
    }
    md
}

/// One chart per (table, alpha): each threshold against B/DL with its seed standard deviation as
/// bars, the paper's values as labelled horizontal lines.
fn charts(rows: &[Row], out: &Path) -> Result<()> {
    let mut keys: Vec<(Table, f64)> = rows.iter().map(|r| (r.table, r.alpha)).collect();
    keys.dedup();
    for (t, a) in keys {
        let of: Vec<&Row> = rows.iter().filter(|r| r.table == t && r.alpha == a).collect();
        // In the order of their labels (the charts' series order).
        let mut quantities: Vec<Reading> = vec![];
        for r in &of {
            if !quantities.contains(&r.quantity) {
                quantities.push(r.quantity);
            }
        }
        quantities.sort_by_key(|q| q.label());
        let mut series = vec![];
        let mut hlines = vec![];
        let mut labels = vec![];
        let xs: Vec<f64> = of.iter().map(|r| r.box_dl).collect();
        let (x0, x1) = (xs.iter().cloned().fold(f64::INFINITY, f64::min), xs.iter().cloned().fold(0.0, f64::max));
        let pad = 0.08 * (x1 - x0).max(1.0);
        for q in &quantities {
            let pts: Vec<(f64, f64, f64)> = of.iter().filter(|r| &r.quantity == q).filter_map(|r| Some((r.box_dl, r.seed_mean_percent?, r.seed_std_points.unwrap_or(0.0)))).collect();
            if pts.is_empty() {
                continue;
            }
            series.push(Series { name: format!("bimix {q}"), points: pts, line: true, hollow: false });
            if let Some(p) = of.iter().find(|r| &r.quantity == q).and_then(|r| r.paper_percent) {
                if !hlines.iter().any(|(y, _): &(f64, String)| *y == p) {
                    let short = q.parts().0;
                    let name = if *q == Reading::MinPorosity { format!("paper {short} (Eq. 4) = {p}") } else { format!("paper {short} = {p}") };
                    // Each line labelled where it is, at the left: the lines share one colour.
                    labels.push((x0 - 0.5 * pad, p + 0.6, name.clone()));
                    hlines.push((p, name));
                }
            }
        }
        if series.is_empty() {
            continue;
        }
        let dim = t.dim();
        Chart {
            title: format!("Table {t} ({dim}D) alpha {a}: thresholds against the box (seed mean +- sd)"),
            x_label: "box side B / DL".into(),
            y_label: "threshold P (% large by mass)".into(),
            series,
            hlines,
            labels,
            legend_at: LegendAt::Auto,
            x_range: Some((x0 - pad, x1 + pad)),
            ..Default::default()
        }
        .save(&out.join(format!("convergence_{dim}d_alpha{a}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(seed: u64, p: f64, zl: f64, porosity: f64) -> Summary {
        Summary { seed, p_percent: p, zl, porosity, n_small: 100, n_large: 10, wall_seconds: 1.0, ..Summary::default() }
    }

    /// Three seeds per box whose ZL(P) lines cross ZL = 2 at known P: 50, 50.1, 50.2 % at the
    /// large box, 60-60.2 % at the small one (10 points apart: `differ`), 50.2-50.4 % at the
    /// middle one (0.2 apart, interval +-0.17: within the 1-point margin, `agree`).
    #[test]
    fn boxes_are_judged_against_the_largest_by_their_seed_thresholds() {
        let line = |seed: u64, at: f64| -> Vec<Summary> { paper_p_grid().into_iter().map(|p| summary(seed, p, 2.0 + (p - at) / 20.0, 0.2)).collect() };
        let boxes = [(64.0, 60.0), (125.0, 50.2), (250.0, 50.0)];
        let points: Vec<BoxPoint> = boxes.iter().map(|&(b, _)| BoxPoint { table: Table::Six, alpha: 9.5, box_mm: b, clearance_dl: 4.0 }).collect();
        let summaries: Vec<Vec<Summary>> = boxes.iter().map(|&(_, at)| (1..=3).flat_map(|s| line(s, at + 0.1 * (s - 1) as f64)).collect()).collect();
        let rows = judge(&points, &summaries).unwrap();
        let zl2: Vec<&Row> = rows.iter().filter(|r| r.quantity == Reading::ZlCrossing { side: crate::quantity::Side::Large, dim: 2 }).collect();
        assert_eq!(zl2.len(), 3);
        assert_eq!(zl2[2].verdict, "largest");
        approx::assert_abs_diff_eq!(zl2[2].seed_mean_percent.unwrap(), 50.1, epsilon = 1e-9);
        assert_eq!(zl2[0].verdict, "differ", "{:?}", zl2[0]);
        approx::assert_abs_diff_eq!(zl2[0].vs_largest_points.unwrap(), 10.0, epsilon = 1e-9);
        assert_eq!(zl2[1].verdict, "agree", "{:?}", zl2[1]);
        let smallest = smallest_converged(&rows);
        let pl = smallest.iter().find(|s| s.2 == Reading::ZlCrossing { side: crate::quantity::Side::Large, dim: 2 }).unwrap();
        assert_eq!(pl.3, Some(125.0));
    }

    #[test]
    fn one_seed_is_refused_by_name() {
        let e = run(&default_points()[..1], 1, 1, Path::new("/nonexistent")).err().unwrap().to_string();
        assert!(e.contains("--seeds"), "{e}");
    }
}
