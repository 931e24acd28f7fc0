//! Curves over P: per-case rows, per-P means with seed spread, and their charts.

use crate::stats::mean_std;
use crate::error::Result;
use crate::paper;
use crate::plot::{Chart, Series};
use crate::record::Summary;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Mean and sample standard deviation over seeds at one P.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurvePoint {
    pub p_percent: f64,
    pub seeds: usize,
    pub porosity: f64,
    pub porosity_std: f64,
    pub porosity_bulk: f64,
    pub zl: f64,
    pub zl_std: f64,
    pub zl_nr: f64,
    pub zs: f64,
    pub z: f64,
    pub z_std: f64,
    pub z_nr: f64,
    pub n_particles: f64,
    pub wall_seconds: f64,
}

pub fn mean_curve(rows: &[Summary]) -> Vec<CurvePoint> {
    let mut ps: Vec<f64> = rows.iter().map(|r| r.p_percent).collect();
    ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ps.dedup();
    ps.iter()
        .map(|&p| {
            let g: Vec<&Summary> = rows.iter().filter(|r| r.p_percent == p).collect();
            let col = |f: fn(&Summary) -> f64| mean_std(&g.iter().map(|r| f(r)).collect::<Vec<_>>());
            let (por, por_s) = col(|r| r.porosity);
            let (zl, zl_s) = col(|r| r.zl);
            let (z, z_s) = col(|r| r.z);
            CurvePoint {
                p_percent: p,
                seeds: g.len(),
                porosity: por,
                porosity_std: por_s,
                porosity_bulk: col(|r| r.porosity_bulk).0,
                zl,
                zl_std: zl_s,
                zl_nr: col(|r| r.zl_nr).0,
                zs: col(|r| r.zs).0,
                z,
                z_std: z_s,
                z_nr: col(|r| r.z_nr).0,
                n_particles: col(|r| (r.n_small + r.n_large) as f64).0,
                wall_seconds: col(|r| r.wall_seconds).0,
            }
        })
        .collect()
}


pub use crate::quantity::zl_levels;

/// The paper's (PL, PS) for this case, if it tabulates the alpha: Table 6 (2D) or 7 (3D).
pub fn paper_thresholds(dim: u32, alpha: f64) -> Option<(f64, f64)> {
    use crate::quantity::{Reading, Side};
    let at = |side| paper::threshold(Reading::ZlCrossing { side, dim }, alpha).ok().flatten();
    Some((at(Side::Large)?, at(Side::Small)?))
}

pub fn write_curves(out: &Path, rows: &[Summary]) -> Result<()> {
    let mut rows = rows.to_vec();
    rows.sort_by(|a, b| (a.p_percent, a.seed).partial_cmp(&(b.p_percent, b.seed)).unwrap());
    crate::io::write_csv(&out.join("curves.csv"), &rows)?;
    let mean = mean_curve(&rows);
    crate::io::write_csv(&out.join("curve_mean.csv"), &mean)?;
    let Some(first) = rows.first() else { return Ok(()) };
    let (dim, alpha) = (first.dim, first.alpha);
    charts(out, dim, &[(alpha, mean)])
}

/// ZL vs P, porosity vs P and ZL vs porosity for one or several alphas (Figs. 6, 8, 9, 14).
pub fn charts(out: &Path, dim: u32, curves: &[(f64, Vec<CurvePoint>)]) -> Result<()> {
    let (lv_l, lv_s) = zl_levels(dim);
    let name = |a: f64| format!("alpha = {a}");
    let single = curves.len() == 1;
    let mut vl = vec![];
    if single {
        if let Some((pl, ps)) = paper_thresholds(dim, curves[0].0) {
            vl.push((pl, format!("paper P at ZL = {lv_l}: {pl}%")));
            vl.push((ps, format!("paper P at ZL = {lv_s}: {ps}%")));
        }
    }
    let mut zl_series: Vec<Series> = curves
        .iter()
        .map(|(a, c)| Series { name: name(*a), points: c.iter().map(|p| (p.p_percent, p.zl, p.zl_std)).collect(), line: true, hollow: false })
        .collect();
    // Several alphas: the paper's thresholds as hollow markers on their levels, each labelled
    // with its alpha (one alpha has them as vertical lines instead).
    let mut paper_labels = vec![];
    if !single {
        let mut pts = vec![];
        for (a, _) in curves {
            if let Some((pl, ps)) = paper_thresholds(dim, *a) {
                pts.extend([(pl, lv_l, 0.0), (ps, lv_s, 0.0)]);
                // Above the level line (a label's anchor is its top-left corner).
                let lift = 0.2;
                paper_labels.extend([(pl, lv_l + lift, format!("{a}")), (ps, lv_s + lift, format!("{a}"))]);
            }
        }
        if !pts.is_empty() {
            zl_series.push(Series { name: "paper's P at the levels (label: alpha)".into(), points: pts, line: false, hollow: true });
        }
    }
    let zl = Chart {
        title: format!("{dim}D: ZL against P"),
        x_label: "P, large content by mass (%)".into(),
        y_label: "ZL = 2 C_LL / N_L".into(),
        series: zl_series,
        hlines: vec![(lv_l, format!("ZL = {lv_l}")), (lv_s, format!("ZL = {lv_s}"))],
        vlines: vl.clone(),
        log_x: false,
        log_y: false,
        labels: paper_labels,
        // The curves climb through the middle right; below them, at large P, the plot is empty.
        legend_at: if single { crate::plot::LegendAt::MiddleRight } else { crate::plot::LegendAt::LowerRight },
        ..Default::default()
    };
    zl.save(&out.join("zl_vs_p"))?;
    let por = Chart {
        title: format!("{dim}D: porosity against P"),
        x_label: "P, large content by mass (%)".into(),
        y_label: format!("porosity in the measurement {}", crate::measure::porosity::ball_name(dim)),
        series: curves
            .iter()
            .map(|(a, c)| Series {
                name: name(*a),
                points: c.iter().map(|p| (p.p_percent, p.porosity, p.porosity_std)).collect(),
                line: true,
                hollow: false,
            })
            .collect(),
        hlines: vec![],
        vlines: vl,
        log_x: false,
        log_y: false,
        labels: vec![],
        // A mixture's porosity dips in the middle and rises again at P = 100 %: the lower left is
        // where no curve goes.
        legend_at: if single { crate::plot::LegendAt::MiddleRight } else { crate::plot::LegendAt::LowerLeft },
        ..Default::default()
    };
    por.save(&out.join("porosity_vs_p"))?;
    let zp = Chart {
        title: format!("{dim}D: ZL against porosity"),
        x_label: "porosity".into(),
        y_label: "ZL".into(),
        series: curves
            .iter()
            .map(|(a, c)| Series { name: name(*a), points: c.iter().map(|p| (p.porosity, p.zl, p.zl_std)).collect(), line: false, hollow: false })
            .collect(),
        hlines: vec![(lv_l, format!("ZL = {lv_l}")), (lv_s, format!("ZL = {lv_s}"))],
        vlines: vec![],
        log_x: false,
        log_y: false,
        labels: vec![],
        // High ZL comes with the one-size porosity at P = 100 %, at the right: the upper left is free.
        legend_at: crate::plot::LegendAt::UpperLeft,
        ..Default::default()
    };
    zp.save(&out.join("zl_vs_porosity"))
}
