//! The report's opening: the answer a reviewer came for, in a paragraph and one chart. How many of
//! the paper's numbers bimix reproduces under the default reading of "contact" and under the gap
//! reading calibrated on one number; how far the thresholds move with the box (the recorded
//! convergence study); what the recorded cross-code sets say.

use super::verdict::{tally, Judgement, Tally};
use crate::error::Result;
use crate::plot::{Chart, LegendAt, Series};
use std::fmt::Write as _;
use std::path::Path;

/// The tally of the gap reading's verdicts (the calibration's own number is not a prediction).
fn gap_tally(judgements: &[Judgement]) -> (Tally, usize) {
    let predicted: Vec<Judgement> = judgements
        .iter()
        .filter(|j| !super::readings::is_calibration_number(j) && j.gap_percent.is_some())
        .filter_map(|j| Some(Judgement { verdict: j.gap_verdict.clone()?, ..j.clone() }))
        .collect();
    (tally(&predicted), predicted.len())
}

/// The recorded cross-code verdicts (reference/crosscheck/*/crosscheck.csv): per set, the counts
/// of agree / differ / inconclusive over every code, P and quantity.
fn peer_verdicts(reference: &Path) -> Vec<(String, usize, usize, usize)> {
    let mut sets: Vec<_> = std::fs::read_dir(reference.join("crosscheck")).map(|d| d.flatten().map(|e| e.path()).collect()).unwrap_or_default();
    sets.sort();
    let mut out = vec![];
    for set in sets {
        let Ok(mut r) = csv::Reader::from_path(set.join("crosscheck.csv")) else { continue };
        let Ok(h) = r.headers().cloned() else { continue };
        let Some(iv) = h.iter().position(|x| x == "verdict") else { continue };
        let (mut a, mut d, mut i) = (0, 0, 0);
        for rec in r.records().flatten() {
            match rec.get(iv) {
                Some("agree") => a += 1,
                Some("differ") => d += 1,
                Some("inconclusive") => i += 1,
                _ => {}
            }
        }
        let name = set.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        out.push((name, a, d, i));
    }
    out
}

/// The recorded convergence study (reference/convergence/convergence.csv): per (table, alpha,
/// threshold) the shift from the smallest recorded box to the largest, with the boxes.
fn box_shifts(reference: &Path) -> Vec<String> {
    let Ok(mut r) = csv::Reader::from_path(reference.join("convergence").join("convergence.csv")) else { return vec![] };
    let rows: Vec<crate::studies::convergence::Row> = r.deserialize().flatten().collect();
    let mut out = vec![];
    for (t, a, q, of) in crate::studies::convergence::by_threshold(&rows) {
        let (Some(small), Some(large)) = (of.iter().min_by(|x, y| x.box_mm.total_cmp(&y.box_mm)), of.iter().max_by(|x, y| x.box_mm.total_cmp(&y.box_mm))) else { continue };
        if small.box_mm == large.box_mm {
            continue;
        }
        let (Some(d), Some(lo), Some(hi)) = (small.vs_largest_points, small.vs_largest_lo, small.vs_largest_hi) else { continue };
        let short = q.parts().0;
        let label = if q == crate::quantity::Reading::MinPorosity { format!("{short} (min porosity)") } else { short };
        // The change from the small box to the large one: large - small = -(small - large).
        out.push(format!("Table {t} alpha {a} {label}: {:+.1} [{:+.1}, {:+.1}] points from B = {} to {} mm ({})", -d, -hi, -lo, small.box_mm, large.box_mm, small.verdict));
    }
    out
}

/// The report's first words: what most of the judged numbers say.
fn headline(judgements: &[Judgement]) -> String {
    let Tally { reproduced, consistent, differs, inconclusive } = tally(judgements);
    let n = judgements.len();
    if reproduced + consistent + differs + inconclusive == 0 {
        "no number has a verdict (one seed per point gives no interval)".to_string()
    } else if 2 * (reproduced + consistent) > n {
        "bimix reproduces most of Tables 5-7".to_string()
    } else if 2 * differs >= n {
        format!("bimix does not reproduce Tables 5-7: {differs} of its {n} numbers differ, {} are reproduced or consistent", reproduced + consistent)
    } else {
        format!("bimix reproduces {} of the {n} numbers of Tables 5-7; {differs} differ and {inconclusive} are not decided by its seeds", reproduced + consistent)
    }
}

/// The opening section of REPORT.md, and its chart (OUT/answer.png/svg).
pub(super) fn section(md: &mut String, judgements: &[Judgement], out: &Path, box_note: &str) -> Result<()> {
    let reference = crate::paper::reference_dir();
    let numbers: Vec<&Judgement> = judgements.iter().filter(|j| j.paper_percent.is_some() && j.bimix_percent.is_some()).collect();
    let Tally { reproduced, consistent, differs, inconclusive } = tally(judgements);
    let (g, predicted) = gap_tally(judgements);
    let above = numbers.iter().filter(|j| j.bimix_percent > j.paper_percent).count();
    let mean_gap: f64 = numbers.iter().map(|j| j.bimix_percent.unwrap_or(0.0) - j.paper_percent.unwrap_or(0.0)).sum::<f64>() / numbers.len().max(1) as f64;
    let _ = writeln!(md, "## The answer\n");
    let side = if numbers.is_empty() {
        "no number has a value on both sides".to_string()
    } else {
        let where_ = if 3 * above >= 2 * numbers.len() { "above" } else if 3 * above <= numbers.len() { "below" } else { "on both sides of" };
        format!("bimix's values sit {where_} the paper's ({above} of the {} numbers with a value on both sides above; {mean_gap:+.1} points of P on average)", numbers.len())
    };
    let headline = headline(judgements);
    let _ = writeln!(
        md,
        "**Under the default reading of a contact (two particles overlap), {headline}**: {side}. Of the {} numbers judged: {reproduced} reproduced, \
         {consistent} consistent, {differs} differ, {inconclusive} inconclusive (the verdicts below). \
         **Under the reading that PFC's contact objects outlive the touch** (a pair within a gap g counts, g fitted once per dimension on the one number \
         the paper's PL at alpha 1 fixes), {} of the {predicted} numbers it predicts are reproduced, {} differ and {} are inconclusive: the deviation \
         study's cause, tested out of sample. {box_note}",
        judgements.len(),
        g.reproduced,
        g.differs,
        g.inconclusive
    );
    let shifts = box_shifts(&reference);
    if !shifts.is_empty() {
        let _ = writeln!(
            md,
            "\nThe box moves the thresholds (reference/convergence/: the reduced report's default box against the largest box recorded there, whatever boxes this report ran; seed means with Welch's 90 % interval, \
             `agree` within +-{} point):\n",
            crate::studies::convergence::MARGIN_POINTS
        );
        for s in shifts {
            let _ = writeln!(md, "- {s}");
        }
    }
    let peers = peer_verdicts(&reference);
    if !peers.is_empty() {
        let list: Vec<String> = peers.iter().map(|(n, a, d, i)| format!("{n}: {a} agree, {d} differ, {i} inconclusive")).collect();
        let differ: usize = peers.iter().map(|p| p.2).sum();
        let _ = writeln!(
            md,
            "\nThe codes (bimix, YADE, LIGGGHTS, LAMMPS where recorded) on the same scenes, recorded sets (reference/crosscheck/, porosity, ZL and Z per P and code against \
             the cross-code margins): {}. {}\n",
            list.join("; "),
            if differ == 0 {
                "None of them differs: where they were run, the peers give bimix's curves, so the distance to the paper is not one code's."
            } else {
                "Where a comparison differs, the codes themselves disagree there (crosscheck.md in the set says by how much)."
            }
        );
    }
    chart(&numbers, &out.join("answer"))?;
    let _ = writeln!(md, "![bimix minus the paper, number by number](answer.png)\n");
    Ok(())
}

/// bimix - paper for every number, default and gap readings, the default's one-run interval as bars.
fn chart(numbers: &[&Judgement], stem: &Path) -> Result<()> {
    let mut default = vec![];
    let mut ranges = vec![];
    let mut gap = vec![];
    let mut key = vec![];
    for (k, j) in numbers.iter().enumerate() {
        let (p, b) = (j.paper_percent.unwrap_or(0.0), j.bimix_percent.unwrap_or(0.0));
        let x = (k + 1) as f64;
        default.push((x, b - p, 0.0));
        ranges.push(match (j.interval_lo, j.interval_hi) {
            (Some(lo), Some(hi)) => (lo - p, hi - p),
            _ => (b - p, b - p),
        });
        if let Some(g) = j.gap_percent {
            gap.push((x + 0.2, g - p, 0.0));
        }
        let (short, tail) = j.quantity.parts();
        key.push(format!("{:>2}  T{} a{} {short} {tail}", k + 1, j.table, j.alpha));
    }
    let m = super::verdict::MARGIN_POINTS;
    Chart {
        title: "bimix - paper, number by number (bars: 90 % interval of one run)".into(),
        x_label: "number (key at the right; Table 5 bars: the onset range)".into(),
        y_label: "bimix - paper (points of P)".into(),
        series: vec![
            Series { name: "default reading".into(), points: default, line: false, hollow: false },
            Series { name: "gap reading (g fitted at alpha 1)".into(), points: gap, line: false, hollow: true },
        ],
        ranges: vec![ranges],
        hlines: vec![(m, format!("+{m} points")), (-m, format!("-{m} points")), (0.0, "the paper".into())],
        legend_at: LegendAt::Auto,
        x_range: Some((0.0, numbers.len() as f64 + 1.0)),
        key,
        ..Default::default()
    }
    .save(stem)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::verdict::{Decision, Verdict};
    use Decision::{Consistent, Differs, Inconclusive, Reproduced};

    fn judged(decisions: &[Decision]) -> Vec<Judgement> {
        decisions
            .iter()
            .map(|v| Judgement {
                table: crate::quantity::Table::Six,
                quantity: crate::quantity::Reading::ZlCrossing { side: crate::quantity::Side::Large, dim: 2 },
                alpha: 2.0,
                paper_percent: Some(55.0),
                bimix_percent: Some(60.0),
                seeds: 3,
                interval_lo: None,
                interval_hi: None,
                verdict: Verdict::new(*v, format!("{v:?}"), None),
                cause: String::new(),
                gap_percent: None,
                gap_verdict: None,
                circle_percent: None,
                circle_verdict: None,
            })
            .collect()
    }

    #[test]
    fn the_headline_says_what_most_numbers_say_and_no_more() {
        assert_eq!(headline(&judged(&[Differs, Differs, Reproduced, Inconclusive])), "bimix does not reproduce Tables 5-7: 2 of its 4 numbers differ, 1 are reproduced or consistent");
        assert_eq!(headline(&judged(&[Reproduced, Consistent, Reproduced, Differs])), "bimix reproduces most of Tables 5-7");
        // Neither a majority reproduced nor half differing: it says how many of each.
        assert_eq!(headline(&judged(&[Differs, Reproduced, Inconclusive, Inconclusive])), "bimix reproduces 1 of the 4 numbers of Tables 5-7; 1 differ and 2 are not decided by its seeds");
        assert!(headline(&judged(&[Decision::None, Decision::None])).starts_with("no number has a verdict"));
    }
}
