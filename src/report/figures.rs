//! The report's figures that the table runs do not draw themselves: the size distributions as
//! generated (Fig. 2), ZL against P with the paper's thresholds as markers and the recorded peers
//! (Figs. 6, 8, 14), ZL after the deposition (Fig. 13) and the thresholds against alpha with
//! Eqs. 5-6 (Fig. 10).

use crate::analysis::thresholds::fit_power_law;
use crate::error::Result;
use crate::io::read_particles;
use crate::paper;
use crate::plot::{Chart, LegendAt, Series};
use crate::record::Summary;
use crate::stats::mean_std;
use crate::sweep::curves::{mean_curve, paper_thresholds, zl_levels};
use std::path::Path;

/// One alpha's sweep as the report sees it: its summaries and the folder of each seed-1 case.
pub struct AlphaRun {
    pub dim: u32,
    pub alpha: f64,
    pub box_mm: f64,
    pub summaries: Vec<Summary>,
    /// Each summary's case folder.
    pub dirs: Vec<std::path::PathBuf>,
    /// (P, case folder) of seed 1.
    pub seed1: Vec<(f64, std::path::PathBuf)>,
}

/// Mean and seed spread per P of (P, value) rows, in increasing P.
fn per_p(rows: &[(f64, f64)]) -> Vec<(f64, f64, f64)> {
    let mut ps: Vec<f64> = rows.iter().map(|r| r.0).collect();
    ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ps.dedup();
    ps.iter()
        .map(|&p| {
            let v: Vec<f64> = rows.iter().filter(|r| r.0 == p).map(|r| r.1).collect();
            let (m, s) = mean_std(&v);
            (p, m, s)
        })
        .collect()
}

/// Fig. 2: mass passing against diameter, as generated (seed 1), for the paper's two panels
/// (2D alpha 2 and 9.5; any 2D alpha the plan has when it has neither) at P = 20, 50, 80 % (or
/// the plan's P strictly between 0 and 100, when it has none of those).
pub fn size_distributions(runs: &[AlphaRun], stem: &Path) -> Result<()> {
    let mut series = vec![];
    let two_d: Vec<&AlphaRun> = runs.iter().filter(|r| r.dim == 2).collect();
    let panels: Vec<&AlphaRun> = two_d.iter().copied().filter(|r| r.alpha == 2.0 || r.alpha == 9.5).collect();
    for run in if panels.is_empty() { two_d } else { panels } {
        let inner: Vec<&(f64, std::path::PathBuf)> = run.seed1.iter().filter(|(p, _)| *p > 0.0 && *p < 100.0).collect();
        let wanted: Vec<&(f64, std::path::PathBuf)> = inner.iter().copied().filter(|(p, _)| [20.0, 50.0, 80.0].contains(p)).collect();
        for (p, dir) in if wanted.is_empty() { inner } else { wanted } {
            let rows = read_particles(&dir.join("particles.csv"))?;
            let power = run.dim as i32; // mass ~ d^2 (disks of unit thickness) or d^3 (spheres)
            let mut d: Vec<f64> = rows.iter().map(|r| 2e3 * r.radius).collect();
            d.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let total: f64 = d.iter().map(|x| x.powi(power)).sum();
            let mut acc = 0.0;
            let mut pts = vec![];
            let every = (d.len() / 80).max(1);
            for (k, x) in d.iter().enumerate() {
                acc += x.powi(power);
                if k % every == 0 || k + 1 == d.len() {
                    pts.push((*x, 100.0 * acc / total, 0.0));
                }
            }
            series.push(Series { name: format!("{}D alpha {}, P {} %", run.dim, run.alpha, p), points: pts, line: true, hollow: false });
        }
    }
    Chart {
        title: "Fig. 2: particle size distributions as generated (seed 1)".into(),
        x_label: "particle diameter (mm)".into(),
        y_label: "mass passing (%)".into(),
        curves: series,
        log_x: true,
        legend_at: LegendAt::LowerRight,
        ..Default::default()
    }
    .save(stem)
}

/// A peer's recorded curve: (P, mean, std) per P, and the fewest seeds behind any of its points.
pub struct RecordedCurve {
    pub code: crate::code::Peer,
    pub points: Vec<(f64, f64, f64)>,
    pub seeds: usize,
}

/// The peers' recorded curves for this alpha and box, if reference/crosscheck holds a set there,
/// for `quantity` "zl" or "porosity".
pub fn recorded_peers(dim: u32, alpha: f64, box_mm: f64, quantity: &str) -> Vec<RecordedCurve> {
    let path = paper::reference_dir().join("crosscheck").join(format!("{dim}d_alpha{alpha}_b{box_mm}")).join("crosscheck_runs.csv");
    let Ok(mut r) = csv::Reader::from_path(&path) else { return vec![] };
    let Ok(headers) = r.headers().cloned() else { return vec![] };
    let (Some(ic), Some(ip), Some(iq)) = (headers.iter().position(|h| h == "code"), headers.iter().position(|h| h == "p_percent"), headers.iter().position(|h| h == quantity)) else {
        return vec![];
    };
    let rows: Vec<(String, f64, f64)> = r
        .records()
        .filter_map(|x| x.ok())
        .filter_map(|x| Some((x.get(ic)?.to_string(), x.get(ip)?.parse().ok()?, x.get(iq)?.parse().ok()?)))
        .collect();
    let mut out = vec![];
    for code in [crate::code::Peer::Yade, crate::code::Peer::Liggghts, crate::code::Peer::Lammps] {
        let mine: Vec<(f64, f64)> = rows.iter().filter(|r| r.0 == code.name()).map(|r| (r.1, r.2)).collect();
        let points = per_p(&mine);
        if !points.is_empty() {
            let seeds = points.iter().map(|p| mine.iter().filter(|r| r.0 == p.0).count()).min().unwrap_or(0);
            out.push(RecordedCurve { code, points, seeds });
        }
    }
    out
}

/// ZL (or porosity) against P for every alpha of a table, seed spread as error bars, the paper's
/// thresholds as hollow markers on their levels, and the recorded peers where they exist.
pub fn against_p(runs: &[AlphaRun], quantity: &str, title: &str, stem: &Path) -> Result<()> {
    let Some(dim) = runs.first().map(|r| r.dim) else { return Ok(()) };
    let (lv_l, lv_s) = zl_levels(dim);
    let zl = quantity == "zl";
    let mut series = vec![];
    let mut paper_pts = vec![];
    for run in runs {
        let mean = mean_curve(&run.summaries);
        let points = mean.iter().map(|c| if zl { (c.p_percent, c.zl, c.zl_std) } else { (c.p_percent, c.porosity, c.porosity_std) }).collect();
        series.push(Series { name: format!("bimix alpha {}", run.alpha), points, line: true, hollow: false });
        for c in recorded_peers(dim, run.alpha, run.box_mm, quantity) {
            series.push(Series { name: format!("{} alpha {} (recorded, B {} mm)", c.code, run.alpha, run.box_mm), points: c.points, line: false, hollow: true });
        }
        if let (true, Some((pl, ps))) = (zl, paper_thresholds(dim, run.alpha)) {
            paper_pts.push((pl, lv_l, 0.0));
            paper_pts.push((ps, lv_s, 0.0));
        }
    }
    if !paper_pts.is_empty() {
        series.push(Series { name: "paper: P at the ZL levels (all alphas)".into(), points: paper_pts, line: false, hollow: true });
    }
    let hlines = if zl { vec![(lv_l, format!("ZL = {lv_l}")), (lv_s, format!("ZL = {lv_s}"))] } else { vec![] };
    Chart {
        title: title.into(),
        x_label: "P, large content by mass (%)".into(),
        y_label: if zl { "ZL = 2 C_LL / N_L".into() } else { "porosity in the measurement circle".into() },
        series,
        hlines,
        legend_at: if zl { LegendAt::UpperLeft } else { LegendAt::UpperRight },
        x_range: Some((0.0, 100.0)),
        ..Default::default()
    }
    .save(stem)
}

/// Fig. 13: ZL of the whole sample at the end of the deposition (before the pressure), against P.
/// False when no summary carries the post-deposition measurement.
pub fn after_deposition(runs: &[&AlphaRun], stem: &Path) -> Result<bool> {
    let mut series = vec![];
    for run in runs {
        let pts = per_p(&run.summaries.iter().filter_map(|s| Some((s.p_percent, s.zl_deposit?))).collect::<Vec<_>>());
        if !pts.is_empty() {
            series.push(Series { name: format!("after deposition, alpha {}", run.alpha), points: pts, line: true, hollow: false });
        }
        let mean = mean_curve(&run.summaries);
        series.push(Series {
            name: format!("after 100 kPa, alpha {}", run.alpha),
            points: mean.iter().map(|c| (c.p_percent, c.zl, c.zl_std)).collect(),
            line: false,
            hollow: true,
        });
    }
    if !series.iter().any(|s| !s.hollow) {
        return Ok(false);
    }
    Chart {
        title: "Fig. 13: 3D ZL after deposition (before the pressure)".into(),
        x_label: "P, large content by mass (%)".into(),
        y_label: "ZL = 2 C_LL / N_L".into(),
        series,
        hlines: vec![(3.0, "ZL = 3".into()), (1.5, "ZL = 1.5".into())],
        legend_at: LegendAt::UpperLeft,
        x_range: Some((0.0, 100.0)),
        ..Default::default()
    }
    .save(stem)?;
    Ok(true)
}

/// A threshold per alpha: (alpha, mean P %, seed std).
pub type Thresholds = Vec<(f64, f64, f64)>;

/// Fig. 10: PS and PL against alpha: Eqs. 5-6, the paper's Table 6 values, bimix's 2D thresholds
/// (seed spread as error bars) and the Eq. 5-6 form fitted to them (a fixed at 0.70 and 0.40).
pub fn thresholds_against_alpha(pl: &Thresholds, ps: &Thresholds, stem: &Path) -> Result<()> {
    let grid: Vec<f64> = (0..=90).map(|k| 1.0 + 0.1 * k as f64).collect();
    let curve = |f: &dyn Fn(f64) -> f64| grid.iter().map(|&a| (a, 100.0 * f(a), 0.0)).collect::<Vec<_>>();
    let mut curves = vec![
        Series { name: "paper Eq. 5: PL".into(), points: curve(&paper::eq5_pl), line: true, hollow: false },
        Series { name: "paper Eq. 6: PS".into(), points: curve(&paper::eq6_ps), line: true, hollow: false },
    ];
    let mut series = vec![];
    if let Ok(t) = paper::table6() {
        series.push(Series { name: "paper Table 6: PLm (ZL = 2)".into(), points: t.alpha.iter().zip(&t.plm_zl2).map(|(&a, &p)| (a, p, 0.0)).collect(), line: false, hollow: true });
        series.push(Series { name: "paper Table 6: PSm (ZL = 1)".into(), points: t.alpha.iter().zip(&t.psm_zl1).map(|(&a, &p)| (a, p, 0.0)).collect(), line: false, hollow: true });
    }
    for (name, pts, limit) in [("PLm (ZL = 2)", pl, 0.70), ("PSm (ZL = 1)", ps, 0.40)] {
        if pts.is_empty() {
            continue;
        }
        series.push(Series { name: format!("bimix {name}"), points: pts.clone(), line: false, hollow: false });
        let al: Vec<f64> = pts.iter().map(|x| x.0).collect();
        let pv: Vec<f64> = pts.iter().map(|x| x.1 / 100.0).collect();
        if let Some((a, b, c, _)) = fit_power_law(&al, &pv, Some(limit)) {
            curves.push(Series {
                name: format!("bimix fit {a:.2} - {b:.3} / alpha^{c:.2}"),
                points: grid.iter().map(|&x| (x, 100.0 * (a - b / x.powf(c)), 0.0)).collect(),
                line: true,
                hollow: true,
            });
        }
    }
    Chart {
        title: "Fig. 10: thresholds against the size ratio (2D)".into(),
        x_label: "size ratio alpha = DL / DS".into(),
        y_label: "P (%)".into(),
        series,
        curves,
        legend_at: LegendAt::LowerRight,
        x_range: Some((1.0, 10.0)),
        ..Default::default()
    }
    .save(stem)
}
