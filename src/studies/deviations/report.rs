//! deviations.md (singles table, run x count matrix, cost) and the chart.

use super::count::{paper_value, Number, Row};
use super::readings::*;
use crate::error::Result;
use std::fmt::Write as _;
use std::path::Path;
/// The columns of the report: (quantity, dim, alpha) with a short header.
fn columns() -> Vec<(Number, u32, f64, String)> {
    vec![
        (Number::Z, 2, 1.0, "Z 2D a1".into()),
        (Number::Z, 3, 1.0, "Z 3D a1".into()),
        (Number::PL, 2, 1.0, "PLm a1".into()),
        (Number::PL, 2, 2.0, "PLm a2".into()),
        (Number::PL, 2, 5.0, "PLm a5".into()),
        (Number::PS, 2, 1.0, "PSm a1".into()),
        (Number::PS, 2, 2.0, "PSm a2".into()),
        (Number::PS, 2, 5.0, "PSm a5".into()),
        (Number::PL, 3, 1.4, "PL 3D a1.4".into()),
        (Number::PS, 3, 1.4, "PS 3D a1.4".into()),
    ]
}

fn find<'a>(rows: &'a [Row], run: &str, count: &str, q: Number, dim: u32, alpha: f64) -> Option<&'a Row> {
    rows.iter().find(|r| r.run == run && r.count == count && r.quantity == q && r.dim == dim && r.alpha == alpha)
}

/// Mean |value - paper| over the thresholds a reading has (points).
fn mean_distance(rows: &[Row], run: &str, count: &str) -> Option<f64> {
    let d: Vec<f64> = rows
        .iter()
        .filter(|r| r.run == run && r.count == count && r.quantity != Number::Z)
        .filter_map(|r| r.distance.map(f64::abs))
        .collect();
    (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
}

fn cell(r: Option<&Row>) -> String {
    match r.and_then(|r| r.value.map(|v| (v, r))) {
        None => "-".into(),
        Some((v, r)) => {
            let prec = if r.quantity == Number::Z { 2 } else { 1 };
            let sd = r.seed_std.map(|s| format!(" ±{s:.prec$}")).unwrap_or_default();
            let d = r.distance.map(|d| format!(" ({d:+.prec$})")).unwrap_or_default();
            format!("{v:.prec$}{sd}{d}")
        }
    }
}

pub(super) fn render(rows: &[Row], complete: &[&RunReading], cost: &[(&str, u64, usize, f64)], seeds: u64, wall_seconds: f64) -> String {
    let mut md = String::new();
    let cols = columns();
    let _ = writeln!(md, "# Deviations: each reading of the paper against its Tables 6-7\n");
    let _ = writeln!(
        md,
        "Values: mean ± seed standard deviation (distance to the paper). Thresholds (% by mass) are read as Tables 6-7 \
         read them: the mean ZL(P) curve (P = 0, 10, ..., 100 %) crossing ZL = 2 (PLm) and 1 (PSm) in 2D, 3 (PL) and \
         1.5 (PS) in 3D. Z at alpha 1 is the mean over every packing of a seed (it does not depend on P there), then \
         over seeds; the paper's Z is the one its PL at alpha 1 implies (ZL = Z x_L): 2 / 0.41 in 2D, 3 / 0.41 in 3D. \
         Mean distance: the mean |bimix - paper| over the thresholds the reading covers.\n"
    );
    let header = |md: &mut String, first: &str| {
        let names: Vec<&str> = cols.iter().map(|c| c.3.as_str()).collect();
        let _ = writeln!(md, "| {first} | {} | mean distance |", names.join(" | "));
        let _ = writeln!(md, "|---|{}---|", "---|".repeat(cols.len()));
    };
    let paper_row = |md: &mut String| {
        let cells: Vec<String> = cols
            .iter()
            .map(|(q, d, a, _)| paper_value(*q, *d, *a).map(|v| if *q == Number::Z { format!("{v:.2}") } else { format!("{v:.0}") }).unwrap_or("-".into()))
            .collect();
        let _ = writeln!(md, "| **paper** | {} | |", cells.join(" | "));
    };
    let line = |md: &mut String, label: &str, run: &str, count: &str| {
        let cells: Vec<String> = cols.iter().map(|(q, d, a, _)| cell(find(rows, run, count, *q, *d, *a))).collect();
        let dist = mean_distance(rows, run, count).map(|d| format!("{d:.1}")).unwrap_or("-".into());
        let _ = writeln!(md, "| {label} | {} | {dist} |", cells.join(" | "));
    };
    let overlap = Count::Overlap.name();
    let _ = writeln!(md, "## One reading at a time\n");
    header(&mut md, "reading");
    paper_row(&mut md);
    for r in complete {
        line(&mut md, &format!("{} ({})", r.name, r.what), r.name, &overlap);
    }
    if complete.iter().any(|r| r.name == "default") {
        for c in Count::all().iter().skip(1) {
            line(&mut md, &format!("count: {}", c.name()), "default", &c.name());
        }
    }
    let _ = writeln!(md, "\n## Every run reading under every count reading (mean distance to the paper, points; Z at alpha 1 2D / 3D)\n");
    let counts = Count::all();
    let names: Vec<String> = counts.iter().map(|c| c.name()).collect();
    let _ = writeln!(md, "| run reading | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---|".repeat(counts.len()));
    for r in complete {
        let cells: Vec<String> = counts
            .iter()
            .map(|c| {
                let n = c.name();
                let d = mean_distance(rows, r.name, &n).map(|d| format!("{d:.1}")).unwrap_or("-".into());
                let z = |dim| find(rows, r.name, &n, Number::Z, dim, 1.0).and_then(|x| x.value).map(|v| format!("{v:.2}")).unwrap_or("-".into());
                format!("{d} ({} / {})", z(2), z(3))
            })
            .collect();
        let _ = writeln!(md, "| {} | {} |", r.name, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## What each run reading cost (the cases' own wall times, one core each)\n");
    let _ = writeln!(md, "| run reading | seeds | cases | case time (s) | per case (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for (name, seeds, n, t) in cost {
        let _ = writeln!(md, "| {name} | {seeds} | {n} | {t:.0} | {:.1} |", t / (*n).max(1) as f64);
    }
    let missing: Vec<&str> = run_readings().iter().map(|r| r.name).filter(|n| !complete.iter().any(|c| c.name == *n)).collect();
    if !missing.is_empty() {
        let _ = writeln!(md, "\nNot (yet) complete in this folder: {}.", missing.join(", "));
    }
    let _ = writeln!(
        md,
        "\nSeeds per point: each reading's count above (this call asked for {}; a sweep grows its seeds in place when asked for more). Mixtures: 2D alpha 1, 2, 5 in B = 25, 40, 50 mm; \
         3D alpha 1, 1.4 in B = 9, 13 mm (Tables 6-7's reduced boxes); kn_x100 covers alpha 1 only (10x the steps), \
         kn_per_mm 2D alpha 1 only (32x), mass_sphere 2D alpha 1 only (a 1 mm sphere weighs 1/1500 of a unit-thickness disk: \
         68x the steps at P = 0, and the guard's speed bound x39 with the grains' speeds), box_table1 2D alpha 1 and 2 only (the other cells: not run). This call: {wall_seconds:.0} s.",
        seeds
    );
    md
}

/// One row per reading (run readings under the overlap count, then the default run under each
/// count reading), the distance of each threshold to the paper on x (points; bars: seed std):
/// which readings bring which thresholds to the paper's (x = 0).
pub(super) fn chart(rows: &[Row], out: &Path) -> Result<()> {
    use crate::plot::{Chart, LegendAt, Series};
    let overlap = Count::Overlap.name();
    let mut lines: Vec<(String, String, String)> = vec![];
    for r in run_readings() {
        lines.push((r.name.to_string(), overlap.clone(), r.name.to_string()));
    }
    for c in Count::all().iter().skip(1) {
        lines.push(("default".into(), c.name(), format!("count: {}", c.name())));
    }
    lines.retain(|(run, count, _)| rows.iter().any(|r| &r.run == run && &r.count == count));
    if lines.is_empty() {
        return Ok(());
    }
    let groups: [(Number, u32, &str); 4] = [(Number::PL, 2, "PLm 2D (alpha 1, 2, 5)"), (Number::PS, 2, "PSm 2D (alpha 1, 2, 5)"), (Number::PL, 3, "PL 3D (alpha 1.4)"), (Number::PS, 3, "PS 3D (alpha 1.4)")];
    let n = lines.len();
    let mut series = vec![];
    let mut labels = vec![];
    for (g, (q, dim, name)) in groups.iter().enumerate() {
        let mut pts = vec![];
        for (k, (run, count, _)) in lines.iter().enumerate() {
            let y = (n - k) as f64 + 0.15 * (g as f64 - 1.5);
            for r in rows.iter().filter(|r| &r.run == run && &r.count == count && r.quantity == *q && r.dim == *dim) {
                if *dim == 3 && r.alpha != 1.4 {
                    continue;
                }
                if let Some(d) = r.distance {
                    pts.push((d, y, r.seed_std.unwrap_or(0.0)));
                }
            }
        }
        series.push(Series { name: name.to_string(), points: pts, line: false, hollow: g >= 2 });
    }
    // Labels just right of the plotted points; the legend in the empty space left of the paper's line.
    let right = series.iter().flat_map(|s| s.points.iter().map(|p| p.0 + p.2)).fold(0.0f64, f64::max);
    for (k, (_, _, label)) in lines.iter().enumerate() {
        labels.push((right + 0.5, (n - k) as f64, label.clone()));
    }
    Chart {
        title: "Distance of each threshold to the paper's, per reading (bars: seed std)".into(),
        x_label: "bimix - paper (percentage points)".into(),
        y_label: "reading (labelled at the right)".into(),
        series,
        labels,
        vlines: vec![(0.0, "paper".into())],
        legend_at: LegendAt::UpperLeft,
        x_range: Some((-32.0, right + 12.0)),
        x_errors: true,
        ..Default::default()
    }
    .save(&out.join("deviations"))
}

