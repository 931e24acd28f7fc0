//! tradeoff.csv, the terminal table and the speed-accuracy charts.

use super::options::{TradeoffOptions, TradeoffRow};
use crate::error::Result;
use crate::plot::{Chart, Series};

/// The rows as the terminal table `bimix tradeoff` prints (one line per choice, * on the ZL Pareto front).
pub fn table_text(rows: &[TradeoffRow]) -> String {
    let mut s = format!("{:10} {:36} {:>9} {:>8} {:>9} {:>8} {:>9} {:>7}  pareto(ZL)\n", "family", "choice", "time (s)", "porosity", "err", "ZL", "err", "phi");
    for r in rows {
        s += &format!(
            "{:10} {:36} {:9.2} {:8.4} {:9.2e} {:8.3} {:9.2e} {:7.2}  {}{}\n",
            r.family,
            r.label,
            r.wall_seconds,
            r.porosity,
            r.err_porosity,
            r.zl,
            r.err_zl,
            r.phi_max_deg,
            if r.pareto_zl { "*" } else { "" },
            if r.failed.is_empty() { String::new() } else { format!(" FAILED: {}", r.failed) }
        );
    }
    s
}

pub(super) fn write(rows: &[TradeoffRow], o: &TradeoffOptions) -> Result<()> {
    crate::io::write_csv(&o.out.join("tradeoff.csv"), rows)?;
    let s = &o.base;
    let case = format!("{}D alpha {} P {} %, B {} mm, {} seeds", s.dim, s.mixture.alpha, s.mixture.p_percent, s.box_.width.value() * 1e3, o.seeds);
    let r0 = &rows[0];
    let mut charts: Vec<(&str, &str, Box<dyn Fn(&TradeoffRow) -> (f64, f64)>, Box<dyn Fn(&TradeoffRow) -> bool>, f64)> = vec![
        ("zl", "|ZL - ZL(reference)|", Box::new(|r| (r.err_zl, r.err_zl_se)), Box::new(|r| r.pareto_zl), r0.zl_sd / (r0.seeds as f64).sqrt()),
        (
            "porosity",
            "|porosity - porosity(reference)|",
            Box::new(|r| (r.err_porosity, r.err_porosity_se)),
            Box::new(|r| r.pareto_porosity),
            r0.porosity_sd / (r0.seeds as f64).sqrt(),
        ),
    ];
    if o.shear_case.is_some() {
        charts.push(("phi", "|phi_max - phi_max(reference)| (deg)", Box::new(|r| (r.err_phi, r.err_phi_se)), Box::new(|_| false), r0.phi_max_sd / (r0.seeds as f64).sqrt()));
    }
    for (name, ylabel, err, pareto, noise) in charts {
        let mut families: Vec<&str> = vec![];
        for r in &rows[1..] {
            if !families.contains(&r.family.as_str()) {
                families.push(&r.family);
            }
        }
        // Errors of exactly zero (bit-identical results: skin, threads) sit at a floor, labelled.
        let floor = noise.max(1e-12) * 1e-2;
        let mut series: Vec<Series> = families
            .iter()
            .map(|f| Series {
                name: f.to_string(),
                // (A row without this quantity, e.g. a peer's phi_max: no shear, is not drawn.)
                points: rows[1..].iter().filter(|r| r.family == *f && r.failed.is_empty() && err(r).0.is_finite()).map(|r| (r.wall_seconds, err(r).0.max(floor), err(r).1)).collect(),
                line: false,
                hollow: *f == "peer",
            })
            .collect();
        let mut front: Vec<(f64, f64, f64)> = rows[1..].iter().filter(|r| pareto(r)).map(|r| (r.wall_seconds, err(r).0.max(floor), 0.0)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        if !front.is_empty() {
            series.push(Series { name: "Pareto front".into(), points: front, line: true, hollow: true });
        }
        // Two dozen choices crowd a decade of wall time: each point carries its number, the key
        // beside the plot its name (the same numbers on every chart of the study).
        let drawn: Vec<&TradeoffRow> = rows[1..].iter().filter(|r| r.failed.is_empty()).collect();
        let labels = drawn.iter().enumerate().filter(|(_, r)| err(r).0.is_finite()).map(|(k, r)| (r.wall_seconds, err(r).0.max(floor), (k + 1).to_string())).collect();
        let mut key: Vec<String> = drawn.iter().enumerate().map(|(k, r)| format!("{:>2}  {}", k + 1, r.label)).collect();
        key.extend(rows[1..].iter().filter(|r| !r.failed.is_empty()).map(|r| format!(" -  {} (stopped)", r.label)));
        let times: Vec<f64> = drawn.iter().map(|r| r.wall_seconds).filter(|t| *t > 0.0).collect();
        let x_range = (!times.is_empty()).then(|| (times.iter().cloned().fold(f64::INFINITY, f64::min) / 1.3, times.iter().cloned().fold(0.0, f64::max) * 1.3));
        Chart {
            title: format!("Speed against accuracy: {case}"),
            x_label: "wall time of one run, s (1 thread unless marked)".into(),
            y_label: ylabel.into(),
            series,
            hlines: vec![(noise, "seed noise (reference s.e.)".into())],
            labels,
            key,
            x_range,
            log_x: true,
            // phi_max errors run from hundredths of a degree to several degrees around a noise
            // line near 1: read on a linear axis (a log one crossing 1 lost its lower labels).
            log_y: name != "phi",
            x_ticks: Some(14),
            legend_at: crate::plot::LegendAt::Auto,
            ..Default::default()
        }
        .save(&o.out.join(format!("tradeoff_{name}")))?;
    }
    Ok(())
}
