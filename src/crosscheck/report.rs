//! crosscheck.md and the overlay charts: the runs per code and the verdicts, for people to read.

use super::row::Row;
use super::verdict::Verdict;
use crate::quantity::Quantity;
use crate::code::Code;
use crate::error::Result;
use crate::plot::{Chart, Series};
use crate::stats::mean_std;
use std::fmt::Write as _;
use std::path::Path;

pub fn report(rows: &[Row], v: &[Verdict], title: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Cross-code check: {title}\n");
    let _ = writeln!(
        md,
        "Seed-means per P (± seed standard deviation); d = peer - bimix with its 90 % confidence interval (Welch); \
         `agree`: the interval inside ±margin (0.005 porosity, 0.1 ZL and Z), `differ`: wholly outside, `inconclusive`: \
         otherwise, with the seeds per code the observed spread says would decide.\n"
    );
    let _ = writeln!(md, "| P (%) | code | quantity | seeds (bimix/peer) | bimix | peer | d | 90 % CI | margin | verdict | seeds to decide |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for x in v {
        let d = if x.quantity == Quantity::Porosity { 4 } else { 3 };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {}/{} | {:.d$} ± {:.d$} | {:.d$} ± {:.d$} | {:+.d$} | [{:+.d$}, {:+.d$}] | ±{} | {} | {} |",
            x.p_percent,
            x.code,
            x.quantity,
            x.seeds_bimix,
            x.seeds_peer,
            x.bimix,
            x.bimix_sd,
            x.peer,
            x.peer_sd,
            x.diff,
            x.lo,
            x.hi,
            x.margin,
            x.verdict.name(),
            x.seeds_to_decide.map(|n| n.to_string()).unwrap_or_default(),
        );
    }
    let count = |k: crate::stats::Verdict| v.iter().filter(|x| x.verdict == k).count();
    let _ = writeln!(
        md,
        "\n{} comparisons: {} agree, {} differ, {} inconclusive.",
        v.len(),
        count(crate::stats::Verdict::Agree),
        count(crate::stats::Verdict::Differ),
        count(crate::stats::Verdict::Inconclusive)
    );
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).collect();
    codes.sort();
    codes.dedup();
    let _ = writeln!(md, "\n| code | cases | total wall s | mean particle-steps/s |");
    let _ = writeln!(md, "|---|---|---|---|");
    for c in codes {
        let g: Vec<&Row> = rows.iter().filter(|r| r.code == c).collect();
        let t: f64 = g.iter().map(|r| r.wall_seconds).sum();
        let rate = g.iter().map(|r| r.particle_steps_per_second).sum::<f64>() / g.len() as f64;
        let _ = writeln!(md, "| {c} | {} | {t:.1} | {rate:.3e} |", g.len());
    }
    md
}

pub fn charts(out: &Path, rows: &[Row], dim: u32, verdicts: &[Verdict]) -> Result<()> {
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).collect();
    codes.sort();
    codes.dedup();
    let series = |f: fn(&Row) -> f64| -> Vec<Series> {
        codes
            .iter()
            .map(|c| {
                let mut ps: Vec<f64> = rows.iter().filter(|r| r.code == *c).map(|r| r.p_percent).collect();
                ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
                ps.dedup();
                let pts = ps
                    .iter()
                    .map(|&p| {
                        let v: Vec<f64> = rows.iter().filter(|r| r.code == *c && r.p_percent == p).map(f).collect();
                        let (m, s) = mean_std(&v);
                        (p, m, s)
                    })
                    .collect();
                Series { name: c.to_string(), points: pts, line: true, hollow: *c != Code::Bimix }
            })
            .collect()
    };
    let (lv_l, lv_s) = crate::sweep::curves::zl_levels(dim);
    Chart {
        title: format!("{dim}D: ZL against P, {}", codes_named(rows)),
        x_label: "P (%)".into(),
        y_label: "ZL".into(),
        series: series(|r| r.zl),
        hlines: vec![(lv_l, format!("ZL = {lv_l}")), (lv_s, format!("ZL = {lv_s}"))],
        ..Default::default()
    }
    .save(&out.join("crosscheck_zl_vs_p"))?;
    Chart {
        title: format!("{dim}D: porosity against P, {}", codes_named(rows)),
        x_label: "P (%)".into(),
        y_label: format!("porosity (measurement {})", crate::measure::porosity::ball_name(dim)),
        series: series(|r| r.porosity),
        ..Default::default()
    }
    .save(&out.join("crosscheck_porosity_vs_p"))?;
    // The verdicts: each peer's difference from bimix with its 90 % interval, against the margins.
    let peers: Vec<Code> = codes.iter().copied().filter(|&c| c != Code::Bimix).collect();
    for q in Quantity::PACKING {
        let margin = q.margin();
        let series = peers
            .iter()
            .enumerate()
            .map(|(k, c)| {
                // Side by side: each code shifted a little in P so the bars do not cover each other.
                let shift = (k as f64 - (peers.len() as f64 - 1.0) / 2.0) * 1.5;
                let pts = verdicts.iter().filter(|v| v.code == *c && v.quantity == q).map(|v| (v.p_percent + shift, v.diff, 0.5 * (v.hi - v.lo))).collect();
                Series { name: format!("{c} - bimix (90 % CI)"), points: pts, line: false, hollow: k % 2 == 1 }
            })
            .collect();
        let name = q.label();
        Chart {
            title: format!("{dim}D: {name}, peer - bimix, against the margin +-{margin}"),
            x_label: "P (%)".into(),
            y_label: format!("difference in {name}"),
            series,
            hlines: vec![(margin, format!("+{margin}")), (-margin, format!("-{margin}")), (0.0, String::new())],
            // The legend in a band of its own below the lower margin and the lowest interval, so it
            // covers neither (an interval may reach past the margin).
            legend_at: crate::plot::LegendAt::LowerLeft,
            y_range: {
                let ivs = verdicts.iter().filter(|v| v.quantity == q);
                // An interval without finite ends (one seed) is drawn to the frame.
                let lo = ivs.clone().map(|v| v.lo).filter(|x| x.is_finite()).fold(-margin, f64::min);
                let hi = ivs.map(|v| v.hi).filter(|x| x.is_finite()).fold(margin, f64::max);
                Some((lo - 0.45 * (hi - lo), hi + 0.08 * (hi - lo)))
            },
            ..Default::default()
        }
        .save(&out.join(format!("crosscheck_diff_{q}")))?;
    }
    Ok(())
}

/// "bimix and yade" or "4 codes": how many codes a chart's rows hold.
fn codes_named(rows: &[Row]) -> String {
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).collect();
    codes.sort();
    codes.dedup();
    match codes.as_slice() {
        [a, b] => format!("{a} and {b}"),
        c => format!("{} codes", c.len()),
    }
}
