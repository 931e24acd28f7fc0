//! Verdicts: each number of Tables 5-7 against bimix's seed spread, and the measured cause of a
//! difference where one is known.

use super::figures::AlphaRun;
use crate::analysis::tables::TableRow;
use crate::quantity::{Reading, Side, Table};
use crate::stats::student_t;
use serde::Serialize;

/// What a verdict decides: the tallies count these, never the words of a sentence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    Reproduced,
    Consistent,
    Differs,
    Inconclusive,
    /// No verdict: no paper value, no crossing, one seed, the calibration's own number.
    None,
}

/// A verdict: its decision, the short phrase a table shows ("differs by +6.0 points",
/// "inconclusive") and the explanation that follows it in parentheses on the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(into = "String")]
pub struct Verdict {
    pub decision: Decision,
    pub short: String,
    pub detail: Option<String>,
}

impl Verdict {
    pub fn new(decision: Decision, short: impl Into<String>, detail: Option<String>) -> Self {
        Verdict { decision, short: short.into(), detail }
    }

    /// The sentence on the page and in verdicts.csv: "short (detail)".
    pub fn text(&self) -> String {
        match &self.detail {
            Some(d) => format!("{} ({d})", self.short),
            None => self.short.clone(),
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text())
    }
}

impl From<Verdict> for String {
    fn from(v: Verdict) -> String {
        v.text()
    }
}

/// One number of Tables 5-7 judged against bimix's seed spread.
#[derive(Clone, Debug, Serialize)]
pub struct Judgement {
    pub table: Table,
    pub quantity: Reading,
    pub alpha: f64,
    pub paper_percent: Option<f64>,
    pub bimix_percent: Option<f64>,
    pub seeds: usize,
    /// 90 % prediction interval of one run (the paper's single run is one draw): mean +-
    /// t(0.95, n - 1) s sqrt(1 + 1/n).
    pub interval_lo: Option<f64>,
    pub interval_hi: Option<f64>,
    pub verdict: Verdict,
    /// A measured cause of the difference, where one is known.
    pub cause: String,
    /// Under the gap reading calibrated on one number (`report::readings`): bimix's value and verdict.
    pub gap_percent: Option<f64>,
    pub gap_verdict: Option<Verdict>,
    /// Counting the measurement circle's particles only.
    pub circle_percent: Option<f64>,
    pub circle_verdict: Option<Verdict>,
}

impl Judgement {
    /// A judgement under the default reading (no cause, no other reading yet).
    #[allow(clippy::too_many_arguments)]
    fn of(table: Table, quantity: Reading, alpha: f64, paper: Option<f64>, bimix: Option<f64>, seeds: usize, interval: Option<(f64, f64)>, verdict: Verdict) -> Judgement {
        Judgement {
            table,
            quantity,
            alpha,
            paper_percent: paper,
            bimix_percent: bimix,
            seeds,
            interval_lo: interval.map(|x| x.0),
            interval_hi: interval.map(|x| x.1),
            verdict,
            cause: String::new(),
            gap_percent: None,
            gap_verdict: None,
            circle_percent: None,
            circle_verdict: None,
        }
    }
}

/// At alpha = 1 the large particles are the small ones relabelled, so ZL = Z x_L with x_L = P:
/// the P at a ZL level is level / Z. The paper's P then implies a mean Z, to set against the Z
/// bimix measures (the same for every P at alpha 1). `runs` are the judged table's.
pub(super) fn alpha1_cause(j: &Judgement, runs: &[AlphaRun]) -> Option<String> {
    if j.alpha != 1.0 {
        return None;
    }
    let level = j.quantity.zl_level()?;
    let run = runs.iter().find(|r| r.alpha == 1.0)?;
    let z: Vec<f64> = run.summaries.iter().filter(|s| s.p_percent > 0.0 && s.p_percent < 100.0).map(|s| s.z).collect();
    let cases = z.len();
    let (z, sd) = crate::stats::mean_std(&z);
    let implied = level / (j.paper_percent? / 100.0);
    z.is_finite().then(|| {
        format!(
            "alpha 1: ZL = Z x P, so P = {level} / Z. The paper's {:.0} % implies Z = {implied:.2}; bimix measures Z = {z:.2} +- {sd:.2} \
             ({cases} cases, 0 < P < 100), which puts the level at {:.1} %",
            j.paper_percent.unwrap_or(f64::NAN),
            100.0 * level / z
        )
    })
}

/// How many judgements carry each verdict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tally {
    pub reproduced: usize,
    pub consistent: usize,
    pub differs: usize,
    pub inconclusive: usize,
}

/// The verdicts of `judgements`, counted (the report's summary line and `reproduce`'s last line).
pub fn tally(judgements: &[Judgement]) -> Tally {
    tally_of(judgements.iter().map(|j| &j.verdict))
}

/// The decisions among `verdicts`, counted.
pub fn tally_of<'a>(verdicts: impl Iterator<Item = &'a Verdict>) -> Tally {
    let mut t = Tally { reproduced: 0, consistent: 0, differs: 0, inconclusive: 0 };
    for v in verdicts {
        match v.decision {
            Decision::Reproduced => t.reproduced += 1,
            Decision::Consistent => t.consistent += 1,
            Decision::Differs => t.differs += 1,
            Decision::Inconclusive => t.inconclusive += 1,
            Decision::None => {}
        }
    }
    t
}

/// The margin, in points of P, inside which one bimix run's 90 % prediction interval must lie for
/// a paper value in it to be called `reproduced`: an interval wider than this contains almost any
/// value and decides nothing.
pub const MARGIN_POINTS: f64 = 3.0;

/// Half-width of the 90 % prediction interval of one run from `n` seeds of spread `s`.
fn one_run_half_width(s: f64, n: usize) -> f64 {
    student_t(0.95, n as f64 - 1.0) * s * (1.0 + 1.0 / n as f64).sqrt()
}

/// What would decide a paper value that lies inside a too-wide interval: the seeds at which the
/// half-width (at today's spread) falls inside the margin, or, where one run's own spread is
/// wider than the margin (1.645 s > margin, the limit of infinitely many seeds), a larger box.
fn what_decides(s: f64, n: usize) -> String {
    let limit = 1.6448536269514722 * s;
    if limit >= MARGIN_POINTS {
        return format!(
            "no number of seeds decides it: one run's own spread (s = {s:.1} points, 1.645 s = {limit:.1}) exceeds the margin; a larger box (a smaller spread per run) would"
        );
    }
    let needed = (n.max(2)..=10_000).find(|&m| one_run_half_width(s, m) <= MARGIN_POINTS).unwrap_or(10_000);
    format!("about {needed} seeds would decide it at today's spread (s = {s:.1} points)")
}

pub(super) fn judge(table: Table, r: &TableRow) -> Judgement {
    let n = r.seeds;
    let half = match (r.ours_percent, r.seed_std_points) {
        (Some(_), Some(s)) if n >= 2 => Some(one_run_half_width(s, n)),
        _ => None,
    };
    let interval = r.ours_percent.zip(half).map(|(m, h)| (m - h, m + h));
    let verdict = match (r.paper_percent, r.ours_percent, interval) {
        (None, _, _) => Verdict::new(Decision::None, "no paper value", None),
        // One size at alpha 1: porosity has no minimum in P to read (the paper's Eq. 4 gives 0).
        (Some(_), None, _) if r.quantity == Reading::MinPorosity && r.alpha == 1.0 => Verdict::new(Decision::None, "not measured", Some("one size at alpha 1".into())),
        (Some(_), None, _) => Verdict::new(Decision::None, "not reached", Some("the curve does not cross the level".into())),
        (Some(p), Some(m), Some((lo, hi))) if !(lo..=hi).contains(&p) => Verdict::new(Decision::Differs, format!("differs by {:+.1} points", m - p), None),
        (Some(p), Some(m), Some(_)) if half.is_some_and(|h| h <= MARGIN_POINTS) => Verdict::new(
            Decision::Reproduced,
            "reproduced",
            Some(format!("{:+.1} points, inside an interval of +-{:.1}, within the +-{MARGIN_POINTS:.0}-point margin", m - p, half.unwrap_or(0.0))),
        ),
        (Some(p), Some(m), Some(_)) => Verdict::new(
            Decision::Inconclusive,
            "inconclusive",
            Some(format!(
                "{:+.1} points, inside an interval of +-{:.1}, wider than the +-{MARGIN_POINTS:.0}-point margin: {}",
                m - p,
                half.unwrap_or(0.0),
                what_decides(r.seed_std_points.unwrap_or(f64::NAN), n)
            )),
        ),
        (Some(p), Some(m), None) => Verdict::new(Decision::None, format!("{:+.1} points", m - p), Some("one seed: no interval".into())),
    };
    Judgement::of(table, r.quantity, r.alpha, r.paper_percent, r.ours_percent, n, interval, verdict)
}

/// A Table 5 range against the paper's. One seed (the paper's design): bimix's range is the two
/// sheared P that bracket the onset, so on a coarser P grid than the paper's it is wider. Several
/// seeds: the 90 % prediction interval of one run's onset (each seed's onset linear between its
/// bracketing P) against the paper's range: inside it `reproduced`, apart from it `differs`,
/// overlapping its edge `inconclusive`.
pub(super) fn judge_range(r: &TableRow, paper: &crate::analysis::shear_tables::PaperTable5, grid: &[f64]) -> Judgement {
    let side = r.quantity.side().unwrap_or(Side::Large);
    let theirs = paper.row.iter().find(|x| x.alpha == r.alpha).map(|x| if side == Side::Small { x.ps } else { x.pl });
    if r.seed_values.len() >= 2 {
        if let Some(t) = theirs {
            return judge_onsets(r, side, t);
        }
    }
    let ours = r.ours_percent.and_then(|m| grid.windows(2).find(|w| 0.5 * (w[0] + w[1]) == m).map(|w| (w[0], w[1])));
    let verdict = match (theirs, ours) {
        (None, _) => Verdict::new(Decision::None, "no paper value", None),
        (Some(_), None) => Verdict::new(Decision::None, "no onset in the sheared P", None),
        (Some(t), Some((lo, hi))) if t.lo == lo && t.hi == hi => Verdict::new(Decision::Reproduced, "reproduced", Some(format!("the same range, {lo} <= P < {hi}"))),
        // A coarser sheared grid gives a wider range: containing the paper's is all it can say.
        (Some(t), Some((lo, hi))) if t.lo >= lo && t.hi <= hi => {
            Verdict::new(Decision::Consistent, "consistent", Some(format!("the paper's {} <= P < {} lies in bimix's coarser {lo} <= P < {hi}", t.lo, t.hi)))
        }
        (Some(t), Some((lo, hi))) => Verdict::new(Decision::Differs, format!("differs: the paper's {} <= P < {}, bimix's {lo} <= P < {hi}", t.lo, t.hi), None),
    };
    Judgement::of(Table::Five, Reading::Range(side), r.alpha, r.paper_percent, r.ours_percent, 1, ours, verdict)
}

/// Table 5 from several seeds: one run's onset interval against the paper's range `t`.
fn judge_onsets(r: &TableRow, side: Side, t: crate::analysis::shear_tables::Range) -> Judgement {
    let n = r.seed_values.len();
    let (m, s) = crate::stats::mean_std(&r.seed_values);
    let half = one_run_half_width(s, n);
    let (lo, hi) = (m - half, m + half);
    let paper = format!("the paper's {} <= P < {}", t.lo, t.hi);
    let interval = format!("one run's onset [{lo:.1}, {hi:.1}] ({n} seeds, {m:.1} +- {s:.1})");
    let verdict = if lo >= t.lo && hi <= t.hi {
        Verdict::new(Decision::Reproduced, "reproduced", Some(format!("{interval} lies in {paper}")))
    } else if hi < t.lo || lo >= t.hi {
        Verdict::new(Decision::Differs, format!("differs: {interval} is apart from {paper}"), None)
    } else {
        // What would decide: an interval narrower than the mean's distance to the nearest edge of
        // the paper's range (inside: reproduced; outside: differs).
        let dist = (m - t.lo).min(t.hi - m).abs();
        let limit = 1.6448536269514722 * s;
        let decides = if limit >= dist {
            format!("no number of seeds decides it: one run's own spread (1.645 s = {limit:.1} points) exceeds the mean's distance to the range's edge ({dist:.1}); a larger box would")
        } else {
            let needed = (n..=10_000).find(|&k| one_run_half_width(s, k) <= dist).unwrap_or(10_000);
            format!("about {needed} seeds would decide it at today's spread and mean")
        };
        Verdict::new(Decision::Inconclusive, "inconclusive", Some(format!("{interval} overlaps the edge of {paper}: {decides}")))
    };
    Judgement::of(Table::Five, Reading::Range(side), r.alpha, r.paper_percent, Some(m), n, Some((lo, hi)), verdict)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::tables::TableRow;

    #[test]
    fn table_5_from_several_seeds_is_judged_by_one_runs_onset_interval_against_the_papers_range() {
        let paper = crate::analysis::shear_tables::paper_table5().unwrap();
        // alpha 2's paper ranges: PS and PL.
        let p2 = paper.row.iter().find(|r| r.alpha == 2.0).unwrap();
        let (t, side) = (p2.pl, Side::Large);
        let mid = 0.5 * (t.lo + t.hi);
        let onset_row = |onsets: &[f64]| TableRow {
            quantity: Reading::RangeMidpoint(side),
            alpha: 2.0,
            paper_percent: Some(mid),
            ours_percent: Some(mid),
            diff_points: Some(0.0),
            seed_std_points: None,
            seeds: onsets.len(),
            seed_values: onsets.to_vec(),
        };
        let grid = [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0];
        // Narrow and inside: 8 onsets at mid +- 0.5, half-width 1.895 x 0.53 x 1.06 ~ 1.1.
        let near: Vec<f64> = (0..8).map(|k| mid + if k % 2 == 0 { 0.5 } else { -0.5 }).collect();
        let j = judge_range(&onset_row(&near), &paper, &grid);
        assert_eq!(j.verdict.decision, Decision::Reproduced, "{:?}", j.verdict);
        assert!(j.interval_lo.unwrap() >= t.lo && j.interval_hi.unwrap() <= t.hi && j.seeds == 8);
        // Narrow and apart: the same spread 30 points above.
        let far: Vec<f64> = near.iter().map(|x| x + 30.0).collect();
        assert_eq!(judge_range(&onset_row(&far), &paper, &grid).verdict.decision, Decision::Differs);
        // Wide: a spread of +-6 points around the range's upper edge.
        let wide: Vec<f64> = (0..8).map(|k| t.hi + if k % 2 == 0 { 6.0 } else { -6.0 }).collect();
        let j = judge_range(&onset_row(&wide), &paper, &grid);
        assert_eq!(j.verdict.decision, Decision::Inconclusive);
        assert!(j.verdict.detail.as_deref().unwrap_or("").contains("no number of seeds"), "{:?}", j.verdict);
        // One seed: the paper's rule (bracketing P), as before.
        let mut one = onset_row(&[]);
        one.seeds = 1;
        assert_eq!(judge_range(&one, &paper, &grid).seeds, 1);
    }

    fn row(paper: f64, ours: f64, sd: Option<f64>, seeds: usize) -> TableRow {
        TableRow {
            quantity: Reading::ZlCrossing { side: Side::Large, dim: 2 },
            alpha: 2.0,
            paper_percent: Some(paper),
            ours_percent: Some(ours),
            diff_points: Some(ours - paper),
            seed_std_points: sd,
            seeds,
            seed_values: vec![],
        }
    }

    #[test]
    fn a_paper_value_inside_a_narrow_interval_is_reproduced_outside_differs_and_inside_a_wide_one_is_inconclusive() {
        // Narrow and inside: 8 seeds, s = 1 point: half-width t(0.95, 7) 1 sqrt(9/8) = 1.895 x 1.061 = 2.01 <= 3.
        let j = judge(Table::Six, &row(55.0, 56.0, Some(1.0), 8));
        assert_eq!(j.verdict.decision, Decision::Reproduced, "{}", j.verdict);
        assert!((j.interval_hi.unwrap() - 56.0 - 2.010).abs() < 0.01, "{:?}", j.interval_hi);
        // Narrow and outside: differs.
        let j = judge(Table::Six, &row(50.0, 56.0, Some(1.0), 8));
        assert_eq!((j.verdict.decision, j.verdict.text()), (Decision::Differs, "differs by +6.0 points".to_string()));
        // Wide and inside: 3 seeds, s = 1.5: half-width 2.920 x 1.5 x 1.155 = 5.06 > 3, and 1.645 s = 2.47 < 3,
        // so more seeds decide it: the first n with t(0.95, n - 1) 1.5 sqrt(1 + 1/n) <= 3 is 9
        // (n = 8: 1.895 x 1.5 x 1.061 = 3.02; n = 9: 1.860 x 1.5 x 1.054 = 2.94).
        let j = judge(Table::Six, &row(55.0, 58.0, Some(1.5), 3));
        assert_eq!(j.verdict.decision, Decision::Inconclusive, "{}", j.verdict);
        assert!(j.verdict.text().contains("about 9 seeds"), "{}", j.verdict);
        // Wide because one run's own spread exceeds the margin: no number of seeds helps, a box would.
        let j = judge(Table::Six, &row(55.0, 60.0, Some(2.0), 3));
        assert!(j.verdict.decision == Decision::Inconclusive && j.verdict.text().contains("larger box") && !j.verdict.text().contains("seeds would"), "{}", j.verdict);
        // Wide and outside still differs: the interval excludes the paper's value.
        let j = judge(Table::Six, &row(40.0, 60.0, Some(2.0), 3));
        assert_eq!(j.verdict.decision, Decision::Differs, "{}", j.verdict);
        // One seed: no interval, no verdict either way.
        let j = judge(Table::Six, &row(55.0, 60.0, None, 1));
        assert!(j.interval_lo.is_none() && j.verdict.decision == Decision::None && j.verdict.text().contains("one seed"), "{}", j.verdict);
    }
}
