//! Statistics every comparison shares: means and seed spreads, Student quantiles, and the
//! equivalence test that decides whether two protocols (or two codes) agree within a margin.
//!
//! A claim of agreement is an equivalence test (two one-sided tests at 5 % each, i.e. the 90 %
//! confidence interval of the mean difference) against a stated margin, never the absence of a
//! significant difference: with few seeds a wide interval means "inconclusive", not "agree".

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Mean and sample standard deviation (0 for one value; NaN for none).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    (m, s)
}

/// The median of a non-empty list (the mean of the middle two for an even count).
pub fn median(v: &[f64]) -> f64 {
    use statrs::statistics::{Data, Median};
    Data::new(v.to_vec()).median()
}

/// The median of a non-empty list with its lowest and highest values (a timing's rounds).
pub fn median_range(v: &[f64]) -> (f64, f64, f64) {
    let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
    (median(v), lo, hi)
}

/// A timing's rounds as text: the one value, or "median [lowest - highest]", the median and the
/// bounds each written by their own format (bench.md and `bimix bench` print rounds so).
pub fn spread(v: &[f64], median_fmt: impl Fn(f64) -> String, bound_fmt: impl Fn(f64) -> String) -> String {
    let (m, lo, hi) = median_range(v);
    if v.len() == 1 { median_fmt(m) } else { format!("{} [{} - {}]", median_fmt(m), bound_fmt(lo), bound_fmt(hi)) }
}

/// The upper `q` quantile of Student's t with `df` degrees of freedom (q = 0.95 gives the
/// one-sided 5 % point used by a 90 % two-sided interval). Infinite below one degree of freedom.
pub fn student_t(q: f64, df: f64) -> f64 {
    if !(df >= 1.0) {
        return f64::INFINITY;
    }
    StudentsT::new(0.0, 1.0, df).expect("df >= 1").inverse_cdf(q)
}

/// What an equivalence test concludes about a difference against a margin +-m.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// The whole interval lies inside (-m, m).
    Agree,
    /// The whole interval lies outside [-m, m].
    Differ,
    /// The interval straddles a margin: more seeds are needed to decide.
    Inconclusive,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Agree => "agree",
            Verdict::Differ => "differ",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// The confidence interval of a mean difference and what it says against a margin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Equivalence {
    /// Mean difference (b - a).
    pub diff: f64,
    pub lo: f64,
    pub hi: f64,
    pub margin: f64,
    /// Seeds behind each side (pairs for a paired test).
    pub n: usize,
    /// Standard deviation of one observation of the difference (paired) or the pooled one.
    pub sd: f64,
    pub verdict: Verdict,
    /// Seeds per side that the observed spread says would decide (the interval's half-width
    /// below margin - |diff| for `agree`, below |diff| - margin for `differ`); `None` when the
    /// difference sits on the margin, where no count decides.
    pub seeds_to_decide: Option<usize>,
}

fn verdict(lo: f64, hi: f64, margin: f64) -> Verdict {
    if lo > -margin && hi < margin {
        Verdict::Agree
    } else if lo > margin || hi < -margin {
        Verdict::Differ
    } else {
        Verdict::Inconclusive
    }
}

/// Seeds n (per side) with t(0.95, df(n)) * sd * scale(n) <= room, scale(n) = sqrt(k / n).
fn seeds_needed(sd: f64, room: f64, k: f64, df: impl Fn(usize) -> f64) -> Option<usize> {
    if !(room > 0.0) {
        return None;
    }
    if sd == 0.0 {
        return Some(2);
    }
    (2..=100_000).find(|&n| student_t(0.95, df(n)) * sd * (k / n as f64).sqrt() < room)
}

/// Paired test: `a[i]` and `b[i]` share seed i (same sizes, same cloud); the interval is the
/// one-sample t interval of the differences b[i] - a[i] at 90 %.
pub fn paired(a: &[f64], b: &[f64], margin: f64) -> Equivalence {
    assert_eq!(a.len(), b.len(), "a paired test needs one b per a");
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
    let n = d.len();
    let (m, sd) = mean_std(&d);
    let half = if n > 1 { student_t(0.95, n as f64 - 1.0) * sd / (n as f64).sqrt() } else { f64::INFINITY };
    let (lo, hi) = (m - half, m + half);
    let v = verdict(lo, hi, margin);
    let room = if v == Verdict::Differ || m.abs() > margin { m.abs() - margin } else { margin - m.abs() };
    Equivalence { diff: m, lo, hi, margin, n, sd, verdict: v, seeds_to_decide: seeds_needed(sd, room, 1.0, |n| n as f64 - 1.0) }
}

/// Welch's test for independent samples (two codes, each with its own seeds): the interval of
/// mean(b) - mean(a) at 90 % with the Welch-Satterthwaite degrees of freedom.
pub fn welch(a: &[f64], b: &[f64], margin: f64) -> Equivalence {
    let (ma, sa) = mean_std(a);
    let (mb, sb) = mean_std(b);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (va, vb) = (sa * sa / na, sb * sb / nb);
    let se = (va + vb).sqrt();
    let df = if se > 0.0 && na > 1.0 && nb > 1.0 { (va + vb).powi(2) / (va * va / (na - 1.0) + vb * vb / (nb - 1.0)) } else { 0.0 };
    let half = if na > 1.0 && nb > 1.0 { if se > 0.0 { student_t(0.95, df) * se } else { 0.0 } } else { f64::INFINITY };
    let m = mb - ma;
    let (lo, hi) = (m - half, m + half);
    let v = verdict(lo, hi, margin);
    let pooled = ((sa * sa + sb * sb) / 2.0).sqrt();
    let room = if v == Verdict::Differ || m.abs() > margin { m.abs() - margin } else { margin - m.abs() };
    Equivalence {
        diff: m,
        lo,
        hi,
        margin,
        n: a.len().min(b.len()),
        sd: pooled,
        verdict: v,
        // Equal seeds n per side at the observed spreads: se = pooled sqrt(2 / n) and Welch's
        // df = (n - 1) (sa^2 + sb^2)^2 / (sa^4 + sb^4), the verdict's own (between n - 1 for very
        // unequal spreads and 2n - 2 for equal ones), so that today's n never reads as enough.
        seeds_to_decide: {
            let (qa, qb) = (sa * sa, sb * sb);
            let shape = if qa + qb > 0.0 { (qa + qb).powi(2) / (qa * qa + qb * qb) } else { 2.0 };
            seeds_needed(pooled, room, 2.0, move |n| (n as f64 - 1.0) * shape)
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_spread_is_the_one_value_or_the_median_with_its_bounds() {
        let two = |x: f64| format!("{x:.2}");
        assert_eq!(spread(&[1.5], two, two), "1.50");
        assert_eq!(spread(&[3.0, 1.0, 2.0], two, |x| format!("{x:.0}")), "2.00 [1 - 3]");
        assert_eq!(spread(&[4.0, 1.0], two, two), "2.50 [1.00 - 4.00]");
    }

    #[test]
    fn student_quantiles_match_the_tables() {
        // t_0.95 and t_0.995 from any printed table.
        assert_relative_eq!(student_t(0.95, 1.0), 6.314, epsilon = 1e-3);
        assert_relative_eq!(student_t(0.95, 7.0), 1.895, epsilon = 1e-3);
        assert_relative_eq!(student_t(0.995, 4.0), 4.604, epsilon = 1e-3);
        assert_relative_eq!(student_t(0.95, 1e6), 1.645, epsilon = 1e-3);
        assert!(student_t(0.95, 0.0).is_infinite());
    }

    #[test]
    fn paired_interval_is_the_one_sample_t_interval_of_the_differences() {
        let a = [0.10, 0.12, 0.11, 0.13, 0.09, 0.10, 0.12, 0.11];
        let b: Vec<f64> = a.iter().enumerate().map(|(i, x)| x + 0.001 * (i % 3) as f64).collect();
        let e = paired(&a, &b, 0.005);
        let d: Vec<f64> = (0..8).map(|i| 0.001 * (i % 3) as f64).collect();
        let (m, s) = mean_std(&d);
        assert_relative_eq!(e.diff, m, epsilon = 1e-15);
        assert_relative_eq!(e.hi - e.diff, 1.895 * s / 8f64.sqrt(), epsilon = 1e-5);
        assert_eq!(e.verdict, Verdict::Agree);
    }

    #[test]
    fn an_inconclusive_comparison_never_says_its_own_seeds_would_decide() {
        // Very unequal spreads: Welch's df is near n - 1, not 2n - 2 (the old estimate's), and
        // the seeds it names must be more than the two that left it inconclusive.
        let a = [0.120, 0.120];
        let b = [0.121, 0.131];
        let e = welch(&a, &b, 0.005);
        assert_eq!(e.verdict, Verdict::Inconclusive, "{e:?}");
        assert!(e.seeds_to_decide.is_none_or(|n| n > 2), "{e:?}");
    }

    #[test]
    fn two_seeds_with_a_wide_spread_are_inconclusive_not_agree() {
        // Two seeds per code, seed spread 0.01 in porosity, means 0.002 apart: nothing to say.
        let a = [0.120, 0.134];
        let b = [0.124, 0.134];
        let e = welch(&a, &b, 0.005);
        assert_eq!(e.verdict, Verdict::Inconclusive, "{e:?}");
        let n = e.seeds_to_decide.expect("decidable");
        assert!(n > 2, "{n}");
        // With that many seeds and the same spread and difference, the interval fits the margin.
        let half = student_t(0.95, 2.0 * n as f64 - 2.0) * e.sd * (2.0 / n as f64).sqrt();
        assert!(half < e.margin - e.diff.abs());
    }

    #[test]
    fn a_difference_well_past_the_margin_differs() {
        let a = [1.40, 1.42, 1.41, 1.43, 1.39];
        let b = [1.70, 1.72, 1.71, 1.69, 1.73];
        assert_eq!(welch(&a, &b, 0.1).verdict, Verdict::Differ);
        assert_eq!(paired(&a, &b, 0.1).verdict, Verdict::Differ);
    }
}
