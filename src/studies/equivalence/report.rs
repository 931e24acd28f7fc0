//! equivalence.md and its charts.

use super::rows::{EquivRow, Options, RunRow};
use crate::quantity::Quantity;

use crate::error::Result;
use crate::plot::{Chart, Series};
use crate::stats::{mean_std, Verdict};
use std::fmt::Write as _;
use std::path::Path;

pub(super) fn report(rows: &[EquivRow], runs: &[RunRow], o: &Options) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Equivalence study: `{}` against the baseline `{}`\n", o.candidates.iter().map(|c| c.label.as_str()).collect::<Vec<_>>().join("`, `"), o.baseline.label);
    let _ = writeln!(
        md,
        "{} seeds per case and protocol (paired by seed). d = candidate - baseline; 90 % CI of the mean difference (paired t); \
         verdict against the margin (porosity 0.005, ZL 0.1, Z 0.1): agree = the whole interval inside it. Steps and wall \
         time: mean candidate / mean baseline over the same seeds; deposit / free fall: the candidate's deposition steps \
         over the steps its cloud takes to fall (damped gravity); overlap: the largest overlap at any deposition step, \
         fraction of the smaller radius.\n",
        o.seeds
    );
    for c in &o.cases {
        let _ = writeln!(md, "## {}\n", c.label);
        let _ = writeln!(md, "| candidate | steps | deposit steps | wall time | deposit / free fall | deposit overlap | d porosity [90 % CI] | d ZL [90 % CI] | d Z [90 % CI] | failed (base/cand) |");
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
        for cand in &o.candidates {
            let rs: Vec<&EquivRow> = rows.iter().filter(|r| r.case == c.label && r.candidate == cand.label).collect();
            let Some(first) = rs.first() else { continue };
            let cell = |q: Quantity| {
                rs.iter()
                    .find(|r| r.quantity == q)
                    .map(|r| {
                        let more = match (r.verdict, r.seeds_to_decide) {
                            (Verdict::Inconclusive, Some(n)) => format!(", ~{n} seeds to decide"),
                            _ => String::new(),
                        };
                        format!("{:+.4} [{:+.4}, {:+.4}] **{}**{more}", r.diff, r.ci90_lo, r.ci90_hi, r.verdict.name())
                    })
                    .unwrap_or_default()
            };
            let _ = writeln!(
                md,
                "| `{}` | x{:.3} ({:.0}) | x{:.3} | x{:.3} | {:.2} | {:.2} % | {} | {} | {} | {}/{} |",
                cand.label,
                first.steps_ratio,
                first.candidate_steps,
                first.deposit_steps_ratio,
                first.wall_ratio,
                first.candidate_deposit_over_free_fall,
                100.0 * first.candidate_deposit_max_overlap,
                cell(Quantity::Porosity),
                cell(Quantity::Zl),
                cell(Quantity::Z),
                first.failed_baseline,
                first.failed_candidate
            );
        }
        let base: Vec<&RunRow> = runs.iter().filter(|r| r.case == c.label && r.protocol == o.baseline.label && r.failed.is_empty()).collect();
        let col = |f: &dyn Fn(&RunRow) -> f64| mean_std(&base.iter().map(|r| f(r)).collect::<Vec<_>>());
        let (sm, _) = col(&|r| r.steps as f64);
        let (dm, _) = col(&|r| r.steps_deposit as f64);
        let (pm, ps) = col(&|r| r.porosity);
        let (zm, zs) = col(&|r| r.zl);
        let (am, az) = col(&|r| r.z);
        let _ = writeln!(
            md,
            "\nBaseline: {sm:.0} steps ({dm:.0} deposit), porosity {pm:.4} +- {ps:.4}, ZL {zm:.3} +- {zs:.3}, Z {am:.3} +- {az:.3} (mean +- seed sd).\n"
        );
        for r in runs.iter().filter(|r| r.case == c.label && !r.failed.is_empty()) {
            let _ = writeln!(md, "- failed: `{}` seed {}: {}", r.protocol, r.seed, r.failed.lines().next().unwrap_or(""));
        }
    }
    md
}

pub(super) fn charts(out: &Path, rows: &[EquivRow]) -> Result<()> {
    let mut cands: Vec<String> = vec![];
    let mut cases: Vec<String> = vec![];
    for r in rows {
        if !cands.contains(&r.candidate) {
            cands.push(r.candidate.clone());
        }
        if !cases.contains(&r.case) {
            cases.push(r.case.clone());
        }
    }
    for q in Quantity::PACKING {
        let margin = q.margin();
        // x: the case (1, 2, ...), candidates side by side; the margins as labelled lines.
        let width = 0.5 / cands.len() as f64;
        let x = |case: &str, cand: &str| {
            let (ci, ki) = (cases.iter().position(|c| c == case).unwrap_or(0), cands.iter().position(|c| c == cand).unwrap_or(0));
            ci as f64 + 1.0 + width * (ki as f64 - 0.5 * (cands.len() as f64 - 1.0))
        };
        // Protocols are long (field=value lists): a letter each in the legend, spelled out in the key.
        let letter = |k: usize| char::from(b'A' + (k % 26) as u8).to_string();
        let mut key = vec![];
        let mut spell = |head: String, protocol: &str| {
            let mut parts = protocol.split([':', ';']);
            key.push(format!("{head}  {}", parts.next().unwrap_or("")));
            key.extend(parts.map(|p| format!("     {p}")));
        };
        if let Some(r) = rows.first() {
            spell("baseline".into(), &r.baseline);
        }
        for (k, cand) in cands.iter().enumerate() {
            spell(letter(k), cand);
        }
        let series = cands
            .iter()
            .enumerate()
            .map(|(k, cand)| Series {
                name: letter(k),
                points: rows.iter().filter(|r| &r.candidate == cand && r.quantity == q && r.pairs > 1).map(|r| (x(&r.case, cand), r.diff, 0.5 * (r.ci90_hi - r.ci90_lo))).collect(),
                line: false,
                hollow: false,
            })
            .collect();
        // The cases by number in the key (a label beside the points covered the other candidates'
        // bars); each candidate's verdict is in equivalence.md.
        key.push(String::new());
        for (ci, case) in cases.iter().enumerate() {
            let seeds = rows.iter().filter(|r| &r.case == case && r.quantity == q).map(|r| r.pairs).max().unwrap_or(0);
            key.push(format!("case {}  {case} ({seeds} seeds)", ci + 1));
        }
        Chart {
            title: format!("{q}: candidate - baseline, mean and 90 % CI over paired seeds"),
            x_label: "case".into(),
            y_label: format!("difference in {q}"),
            series,
            hlines: vec![(margin, format!("margin +{margin}")), (-margin, format!("margin -{margin}")), (0.0, String::new())],
            key,
            x_range: Some((0.6, cases.len() as f64 + 0.9)),
            x_ticks: Some(cases.len()),
            ..Default::default()
        }
        .save(&out.join(format!("equivalence_{q}")))?;
    }
    Ok(())
}

