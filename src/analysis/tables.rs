//! Tables 6 (2D) and 7 (3D) regenerated side by side with the paper's values.

use super::thresholds::{argmin, crossing, fit_power_law};
use crate::stats::mean_std;
use crate::quantity::{Reading, Side, Table};
use crate::error::{BimixError, Result};
use crate::io::write_atomic;
use crate::paper;
use crate::record::Summary;
use crate::scene::{units::Quantity, Scene};
use crate::sweep::curves::{charts, mean_curve, zl_levels, CurvePoint};
use crate::sweep::{run_sweeps_keeping, SweepSpec};
use crate::protocol::Silent;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Smaller boxes: minutes.
    Reduced,
    /// Table 1's boxes (2D); B = 12 Dmax (3D, the paper gives no 3D box).
    Paper,
}

/// The alphas each table covers.
pub fn alphas(table: Table) -> &'static [f64] {
    if table.dim() == 2 {
        &[1.0, 2.0, 5.0, 9.5]
    } else {
        &[1.0, 1.4, 2.0]
    }
}

/// Box side (mm) and measurement clearance (large diameters) of a table's sweep at a scale.
///
/// Reduced 2D keeps the paper's 4 DL clearance for alpha 1 and 2 (B = 25, 40 mm: B/Dmax 22, 18) and
/// relaxes it for the wide ratios, where 4 DL would leave no circle in a small box: alpha 5 at
/// B = 50 mm (B/Dmax 8.9) with 2 DL, alpha 9.5 at B = 64 mm (B/Dmax 6.0, above Jamiolkowski's
/// minimum of 5) with 1.5 DL. The paper scale uses Table 1 and 4 DL. 3D: B = 8 Dmax (reduced) or
/// 12 Dmax (paper; it gives no 3D box), clearance 2 DL (the paper reports no 3D porosity).
pub fn geometry(table: Table, alpha: f64, scale: Scale) -> (f64, f64) {
    let dmax = 1.125 * alpha;
    match (table.dim(), scale) {
        (2, Scale::Reduced) => match alpha {
            a if a <= 1.0 => (25.0, 4.0),
            a if a <= 2.0 => (40.0, 4.0),
            a if a <= 5.0 => (50.0, 2.0),
            _ => (64.0, 1.5),
        },
        (2, Scale::Paper) => (crate::mixture::table1::box_mm(alpha).unwrap_or((44.0 * dmax).ceil()), 4.0),
        (_, Scale::Reduced) => ((8.0 * dmax).ceil(), 2.0),
        (_, Scale::Paper) => ((12.0 * dmax).ceil(), 2.0),
    }
}

/// A table's sweeps after [`TablePlan::prepare_all`]: the specs, their folders, each sweep's
/// finished summaries and a line per case that stopped.
pub struct PreparedSweeps {
    pub specs: Vec<SweepSpec>,
    pub dirs: Vec<PathBuf>,
    pub summaries: Vec<Vec<Summary>>,
    pub stopped: Vec<String>,
}

/// What a table run covers: the scale's boxes, the seeds, the alphas and the P grid; a plan may
/// replace the scale's boxes by one box for every alpha (small test plans).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct TablePlan {
    pub scale: Scale,
    pub seeds: u64,
    pub alphas: Vec<f64>,
    /// P values (% by mass); the paper's grid is 0, 10, ..., 100.
    pub p_percent: Vec<f64>,
    /// One box side (mm) for every alpha instead of the scale's, with its circle clearance (DL).
    pub box_mm: Option<f64>,
    pub clearance_large_diameters: Option<f64>,
}

impl TablePlan {
    /// The table's alphas (or `only` of them) on the paper's P grid at a scale.
    pub fn new(table: Table, scale: Scale, seeds: u64, only: Option<&[f64]>) -> Result<TablePlan> {
        let list: Vec<f64> = alphas(table).iter().cloned().filter(|a| only.is_none_or(|o| o.contains(a))).collect();
        if list.is_empty() {
            return Err(BimixError::invalid("--alphas", format!("{only:?}"), &format!("Table {table} covers alpha {:?}", alphas(table))));
        }
        Ok(TablePlan { scale, seeds, alphas: list, p_percent: paper_p_grid(), box_mm: None, clearance_large_diameters: None })
    }

    /// Box side (mm) and clearance (DL) of an alpha's sweep.
    pub fn geometry(&self, table: Table, alpha: f64) -> (f64, f64) {
        let (b, c) = geometry(table, alpha, self.scale);
        (self.box_mm.unwrap_or(b), self.clearance_large_diameters.unwrap_or(c))
    }

    pub fn sweep_spec(&self, table: Table, alpha: f64) -> Result<SweepSpec> {
        let mut s = Scene::default_for(table.dim(), alpha, 0.0);
        let (b, clearance) = self.geometry(table, alpha);
        s.box_.width = Quantity::new(b, "mm");
        s.measure.clearance_large_diameters = clearance;
        SweepSpec::new(s, self.p_percent.clone(), self.seeds)
    }

    /// Every alpha's sweep of `table` (6 and the shear tables: 2D, 7: 3D) prepared as one queue,
    /// the slowest cases first ([`run_sweeps_keeping`]): a case that stops does not stop the
    /// others, and the table is read from what finished, naming what did not.
    pub fn prepare_all(&self, table: Table, out: &Path, jobs: usize, label: &str) -> Result<PreparedSweeps> {
        let dim = table.dim();
        let specs: Vec<SweepSpec> = self.alphas.iter().map(|&a| self.sweep_spec(table, a)).collect::<Result<_>>()?;
        let dirs: Vec<PathBuf> = self.alphas.iter().map(|&a| TablePlan::sweep_dir(out, dim, a)).collect();
        let sweeps: Vec<(&SweepSpec, &Path)> = specs.iter().zip(&dirs).map(|(s, d)| (s, d.as_path())).collect();
        let outcome = run_sweeps_keeping(&sweeps, jobs, 1, label, &Silent)?;
        let stopped: Vec<String> = outcome.stopped.iter().map(|s| s.line(&sweeps)).collect();
        for line in &stopped {
            eprintln!("{label}: a case did not finish, the table is read without it: {line}");
        }
        Ok(PreparedSweeps { specs, dirs, summaries: outcome.summaries, stopped })
    }

    /// Where an alpha's sweep lives under a table's output folder.
    pub fn sweep_dir(out: &Path, dim: u32, alpha: f64) -> std::path::PathBuf {
        out.join("sweeps").join(format!("{dim}d_alpha{alpha}"))
    }
}

/// The paper's P grid: 0, 10, ..., 100 %.
pub fn paper_p_grid() -> Vec<f64> {
    (0..=10).map(|k| 10.0 * k as f64).collect()
}

#[derive(Clone, Debug, Serialize)]
pub struct TableRow {
    pub quantity: Reading,
    pub alpha: f64,
    pub paper_percent: Option<f64>,
    pub ours_percent: Option<f64>,
    pub diff_points: Option<f64>,
    /// Standard deviation over seeds of the per-seed value.
    pub seed_std_points: Option<f64>,
    pub seeds: usize,
    /// The per-seed values themselves (not in the table's CSV).
    #[serde(skip)]
    pub seed_values: Vec<f64>,
}

pub struct TableResult {
    pub rows: Vec<TableRow>,
    pub markdown: String,
    pub wall_seconds: f64,
}

fn per_seed(rows: &[Summary], f: impl Fn(&[f64], &[f64]) -> Option<f64>, y: fn(&Summary) -> f64) -> Vec<f64> {
    let mut seeds: Vec<u64> = rows.iter().map(|r| r.seed).collect();
    seeds.sort();
    seeds.dedup();
    seeds
        .iter()
        .filter_map(|&s| {
            let mut g: Vec<&Summary> = rows.iter().filter(|r| r.seed == s).collect();
            g.sort_by(|a, b| a.p_percent.partial_cmp(&b.p_percent).unwrap());
            let p: Vec<f64> = g.iter().map(|r| r.p_percent).collect();
            let v: Vec<f64> = g.iter().map(|r| y(r)).collect();
            f(&p, &v)
        })
        .collect()
}

fn row(quantity: Reading, alpha: f64, paper: Option<f64>, ours: Option<f64>, seeds: &[f64]) -> TableRow {
    let (_, sd) = mean_std(seeds);
    TableRow {
        quantity,
        alpha,
        paper_percent: paper,
        ours_percent: ours,
        diff_points: match (paper, ours) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        },
        seed_std_points: if seeds.len() > 1 { Some(sd) } else { None },
        seeds: seeds.len(),
        seed_values: seeds.to_vec(),
    }
}

/// One alpha's numbers of Table 6 or 7 from its finished cases, read as the paper reads them.
pub struct AlphaRows {
    pub rows: Vec<TableRow>,
    /// The mean curve's thresholds (the fits of Eqs. 5-6 take these).
    pub pl: Option<f64>,
    pub ps: Option<f64>,
    pub mean: Vec<CurvePoint>,
}

/// Table 6's (2D) or 7's (3D) rows for one alpha from its cases' summaries: the mean curve's
/// crossings of the ZL levels and its porosity minimum, with the per-seed spread. Any reading of
/// ZL (a recount, `analysis::calibration`) goes through the same rows.
pub fn alpha_rows(table: Table, alpha: f64, summaries: &[Summary]) -> Result<AlphaRows> {
    let dim = table.dim();
    let (lv_l, lv_s) = zl_levels(dim);
    let mean = mean_curve(summaries);
    let p: Vec<f64> = mean.iter().map(|c| c.p_percent).collect();
    let zl: Vec<f64> = mean.iter().map(|c| c.zl).collect();
    let por: Vec<f64> = mean.iter().map(|c| c.porosity).collect();
    let pl = crossing(&p, &zl, lv_l);
    let ps = crossing(&p, &zl, lv_s);
    let pl_seeds = per_seed(summaries, |p, y| crossing(p, y, lv_l), |r| r.zl);
    let ps_seeds = per_seed(summaries, |p, y| crossing(p, y, lv_s), |r| r.zl);
    let pmin_seeds = per_seed(summaries, |p, y| argmin(p, y).map(|x| x.1), |r| r.porosity);
    let pmin = argmin(&p, &por).map(|x| x.1);
    let large = Reading::ZlCrossing { side: Side::Large, dim };
    let small = Reading::ZlCrossing { side: Side::Small, dim };
    let readings: Vec<(Reading, Option<f64>, &[f64])> = if dim == 2 {
        // One size at alpha 1: porosity has no minimum in P to read (the paper's Eq. 4 gives 0).
        let (min, min_seeds): (Option<f64>, &[f64]) = if alpha > 1.0 { (pmin, &pmin_seeds) } else { (None, &[]) };
        vec![(large, pl, &pl_seeds), (Reading::MinPorosity, min, min_seeds), (small, ps, &ps_seeds)]
    } else {
        vec![(large, pl, &pl_seeds), (Reading::Fit(Side::Large), pl, &pl_seeds), (small, ps, &ps_seeds), (Reading::Fit(Side::Small), ps, &ps_seeds)]
    };
    let mut rows = vec![];
    for (reading, ours, seeds) in readings {
        rows.push(row(reading, alpha, paper::threshold(reading, alpha)?, ours, seeds));
    }
    Ok(AlphaRows { rows, pl, ps, mean })
}

/// Run (or reuse) the sweeps of Table 6 or 7 and write `table{N}.md`, `table{N}.csv` and charts.
pub fn run_table(table: Table, plan: &TablePlan, out: &Path, jobs: usize) -> Result<TableResult> {
    if table.is_shear() {
        return Err(BimixError::invalid("--table", table, "run_table regenerates Tables 6 and 7 (Tables 4 and 5: analysis::shear_tables)"));
    }
    let (scale, seeds) = (plan.scale, plan.seeds);
    let t0 = Instant::now();
    let dim = table.dim();
    let (lv_l, lv_s) = zl_levels(dim);
    let mut rows = Vec::new();
    let mut curves: Vec<(f64, Vec<CurvePoint>)> = Vec::new();
    let mut ours_pl = Vec::new();
    let mut ours_ps = Vec::new();
    let list = plan.alphas.clone();
    // Every alpha's cases in one queue, the slowest first: alpha 9.5's long deposits start at
    // once instead of each sweep's last case holding a core alone.
    let prepared = plan.prepare_all(table, out, jobs, &format!("Table {table}"))?;
    for (&alpha, summaries) in list.iter().zip(prepared.summaries) {
        let a = alpha_rows(table, alpha, &summaries)?;
        if let Some(v) = a.pl {
            ours_pl.push((alpha, v));
        }
        if let Some(v) = a.ps {
            ours_ps.push((alpha, v));
        }
        rows.extend(a.rows);
        curves.push((alpha, a.mean));
    }
    charts(out, dim, &curves)?;
    let wall_seconds = t0.elapsed().as_secs_f64();
    let mut md = String::new();
    let _ = writeln!(md, "# Table {table} ({dim}D), {scale:?} scale, {seeds} seed(s) per point\n");
    let geo: Vec<String> = list
        .iter()
        .map(|&a| {
            let (b, c) = plan.geometry(table, a);
            format!("alpha {a}: B = {b} mm, circle {c} DL from the walls")
        })
        .collect();
    let _ = writeln!(md, "Boxes: {}.\n", geo.join("; "));
    let _ = writeln!(md, "Thresholds read as the paper does: linear interpolation between the two points of the mean ZL(P) curve");
    let grid: Vec<String> = plan.p_percent.iter().map(|p| format!("{p}")).collect();
    let _ = writeln!(md, "that bracket the level (P = {} %). Spread: standard deviation over seeds of the per-seed value.\n", grid.join(", "));
    let _ = writeln!(md, "| quantity | alpha | paper (%) | bimix (%) | bimix - paper | seed std |");
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    let f = |v: Option<f64>| v.map(|x| format!("{x:.1}")).unwrap_or_else(|| "-".into());
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            r.quantity,
            r.alpha,
            f(r.paper_percent),
            f(r.ours_percent),
            r.diff_points.map(|x| format!("{x:+.1}")).unwrap_or_else(|| "-".into()),
            f(r.seed_std_points)
        );
    }
    // Fits of the Eqs. 5-6 form to our thresholds, with the paper's large-alpha limits.
    let fit = |pts: &[(f64, f64)], a: f64| {
        let al: Vec<f64> = pts.iter().map(|x| x.0).collect();
        let pv: Vec<f64> = pts.iter().map(|x| x.1 / 100.0).collect();
        fit_power_law(&al, &pv, Some(a))
    };
    let _ = writeln!(md, "\nFits of P = a - b / alpha^c to bimix's thresholds (a fixed at the paper's limit):\n");
    if let Some((a, b, c, rms)) = fit(&ours_pl, 0.70) {
        let _ = writeln!(md, "- PL (ZL = {lv_l}): a = {a}, b = {b:.3}, c = {c:.3}, rms {:.1} points (paper Eq. 5: b = 0.292, c = 1.007)", 100.0 * rms);
    } else {
        let _ = writeln!(md, "- PL: not enough thresholds below 70 % to fit");
    }
    if let Some((a, b, c, rms)) = fit(&ours_ps, 0.40) {
        let _ = writeln!(md, "- PS (ZL = {lv_s}): a = {a}, b = {b:.3}, c = {c:.3}, rms {:.1} points (paper Eq. 6: b = 0.195, c = 1.242)", 100.0 * rms);
    } else {
        let _ = writeln!(md, "- PS: not enough thresholds below 40 % to fit");
    }
    if !prepared.stopped.is_empty() {
        let _ = writeln!(md, "\nCases that did not finish (the mean curve and each seed's threshold are read from the P values that did):\n");
        for line in &prepared.stopped {
            let _ = writeln!(md, "- {line}");
        }
    }
    let _ = writeln!(md, "\nWall time: {wall_seconds:.0} s (sweeps reused from earlier runs count as zero).");
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| BimixError::Input { what: "csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join(format!("table{table}.csv")), &w.into_inner().unwrap())?;
    write_atomic(&out.join(format!("table{table}.md")), md.as_bytes())?;
    Ok(TableResult { rows, markdown: md, wall_seconds })
}
