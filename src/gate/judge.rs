//! The gate's rule, per set, P and quantity, over the baseline's seeds run again:
//!
//! - **shift** when |mean_now - mean_recorded| > tol, tol = max(3 s sqrt(2/n), floor), s the
//!   recorded seed spread and n the seeds. A change that only reorders floating-point sums acts
//!   like new seeds and passes 99.7 % of the time per quantity (3 standard errors).
//! - Its power: a real shift of the mean is caught 95 % of the time once it exceeds
//!   tol + 1.645 s sqrt(2/n) (`sure_to_catch`), stated per check so that a reader knows what a
//!   pass rules out.
//! - Beside it, the cross-check's equivalence reading of the same numbers: the 90 % (Welch)
//!   interval of mean_now - mean_recorded against the quantity's cross-code margin (agree / differ
//!   / inconclusive), so that a shift found can be read as inside or outside those margins.
//!
//! The gate asks "did it move?", not "is it equivalent?": a researcher who changed a default
//! wants to see any shift the seeds can show, and the interval says how large it is.

use super::baseline::{Baseline, GateSet, Run};
use crate::quantity::Quantity;
use super::run::Broken;
use crate::code::Code;
use crate::stats::{mean_std, welch, Verdict};
use serde::Serialize;

/// Standard errors of the difference a pass allows.
pub const FALSE_ALARM_Z: f64 = 3.0;
/// One-sided 95 % quantile: the power statement.
pub const POWER_Z: f64 = 1.645;

/// What one check found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// No shift beyond the tolerance.
    Within,
    /// The mean moved by more than the tolerance.
    Shift,
    /// A case of it did not run to the end (the message says why).
    Broken,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Within => "within",
            Status::Shift => "shift",
            Status::Broken => "broken",
        }
    }
}

/// One row of gate.csv: one quantity of one set at one P.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub set: String,
    pub code: Code,
    /// The set's case in words (dim, alpha, box, P).
    pub case: String,
    pub p_percent: f64,
    pub quantity: Quantity,
    pub seeds: usize,
    pub recorded: f64,
    pub recorded_sd: f64,
    pub now: f64,
    pub now_sd: f64,
    /// now - recorded.
    pub diff: f64,
    pub tol: f64,
    /// The smallest shift of the mean this check catches 95 % of the time.
    pub sure_to_catch: f64,
    /// The 90 % interval of the difference and its reading against the cross-code margin.
    pub lo: f64,
    pub hi: f64,
    pub margin: f64,
    pub equivalence: Verdict,
    /// Every seed's value bit for bit the recorded one.
    pub identical: bool,
    pub recorded_version: String,
    pub now_version: String,
    pub status: Status,
    /// What a failure message says (empty when within).
    pub detail: String,
}

impl Check {
    /// "packing-2d: 2D alpha 2, B 40 mm, P 50 %, porosity"
    pub fn title(&self) -> String {
        format!("{}: {}, P {} %, {}", self.set, self.case, self.p_percent, self.quantity.label())
    }
}

fn case_words(s: &GateSet) -> String {
    format!("{}D alpha {}, B {} mm ({})", s.dim, s.alpha, s.box_mm, s.code)
}

/// Judge each set's runs against the baseline.
pub fn judge(baseline: &Baseline, sets: &[GateSet], runs: &[Run], broken: &[Broken]) -> Vec<Check> {
    let mut out = vec![];
    for s in sets {
        let recorded_version = baseline.versions(&s.name).join(", ");
        for &p in &s.p_percent {
            let stops: Vec<&Broken> = broken.iter().filter(|b| b.set == s.name && b.p_percent == p).collect();
            for q in s.quantities() {
                let rec = baseline.values(&s.name, p, q);
                let mut now: Vec<(u64, f64, &str)> = runs.iter().filter(|r| r.set == s.name && r.p_percent == p && r.quantity == q).map(|r| (r.seed, r.value, r.version.as_str())).collect();
                now.sort_by_key(|x| x.0);
                let r: Vec<f64> = rec.iter().map(|x| x.1).collect();
                let x: Vec<f64> = now.iter().map(|x| x.1).collect();
                let (mr, sr) = mean_std(&r);
                let (mx, sx) = if x.is_empty() { (f64::NAN, f64::NAN) } else { mean_std(&x) };
                let n = r.len().max(1) as f64;
                let se = sr * (2.0 / n).sqrt();
                let tol = (FALSE_ALARM_Z * se).max(s.floors.of(q));
                let margin = q.margin();
                let eq = welch(&r, &x, margin);
                let mut now_versions: Vec<&str> = now.iter().map(|x| x.2).collect();
                now_versions.sort();
                now_versions.dedup();
                let same_seeds = now.iter().map(|x| x.0).eq(rec.iter().map(|x| x.0));
                let identical = same_seeds && now.iter().zip(&rec).all(|(a, b)| a.1.to_bits() == b.1.to_bits());
                let diff = mx - mr;
                let (status, detail) = if !stops.is_empty() || !same_seeds {
                    let why = stops.iter().map(|b| format!("seed {}: {}", b.seed, b.message)).collect::<Vec<_>>().join("; ");
                    (Status::Broken, format!("{} of {} seeds did not finish: {why}", rec.len() - now.len().min(rec.len()), rec.len()))
                } else if diff.abs() <= tol {
                    (Status::Within, String::new())
                } else {
                    (
                        Status::Shift,
                        format!(
                            "{} moved by {diff:+.4} (now {mx:.4} +- {sx:.4}, recorded {mr:.4} +- {sr:.4}, {} seeds), beyond the tolerance {tol:.4}; 90 % interval [{:+.4}, {:+.4}]: {} the cross-code margin +-{margin}",
                            q.label(),
                            rec.len(),
                            eq.lo,
                            eq.hi,
                            match eq.verdict {
                                Verdict::Agree => "inside",
                                Verdict::Differ => "beyond",
                                Verdict::Inconclusive => "straddling",
                            }
                        ),
                    )
                };
                out.push(Check {
                    set: s.name.clone(),
                    code: s.code,
                    case: case_words(s),
                    p_percent: p,
                    quantity: q,
                    seeds: rec.len(),
                    recorded: mr,
                    recorded_sd: sr,
                    now: mx,
                    now_sd: sx,
                    diff,
                    tol,
                    sure_to_catch: tol + POWER_Z * se,
                    lo: eq.lo,
                    hi: eq.hi,
                    margin,
                    equivalence: eq.verdict,
                    identical,
                    recorded_version: recorded_version.clone(),
                    now_version: now_versions.join(", "),
                    status,
                    detail,
                });
            }
        }
    }
    out
}

/// The process exit code of a gate: 0 when every check is within, 1 when any moved or broke.
pub fn exit_code(checks: &[Check]) -> i32 {
    if checks.iter().all(|c| c.status == Status::Within) {
        0
    } else {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gate::baseline::{Floors, Recorded};

    fn set() -> GateSet {
        GateSet {
            name: "t".into(),
            about: "a test set".into(),
            code: Code::Bimix,
            quick: true,
            dim: 2,
            alpha: 2.0,
            box_mm: 24.0,
            p_percent: vec![50.0],
            seeds: 16,
            kn: None,
            set: vec![],
            shear_cases: vec![],
            floors: Floors::default(),
        }
    }

    fn rows(values: &[f64], q: Quantity) -> Vec<Run> {
        values.iter().enumerate().map(|(k, &v)| Run { set: "t".into(), code: Code::Bimix, p_percent: 50.0, seed: k as u64 + 1, quantity: q, value: v, version: "v".into() }).collect()
    }

    fn baseline(values: &[f64]) -> Baseline {
        let mut runs = vec![];
        for q in Quantity::PACKING {
            runs.extend(rows(values, q));
        }
        let recorded = Recorded { bimix_version: "0".into(), bimix_commit: "c".into(), date: "d".into(), machine: "m".into(), command: "c".into(), notes: String::new() };
        Baseline { source: "test".into(), recorded, sets: vec![set()], runs }
    }

    /// 16 seeds alternating +-0.01 around 0.12: s = 0.01033, se = s / sqrt(8).
    fn spread() -> Vec<f64> {
        (0..16).map(|k| 0.12 + if k % 2 == 0 { 0.01 } else { -0.01 }).collect()
    }

    #[test]
    fn the_same_values_pass_bit_for_bit_and_a_shift_of_four_standard_errors_fails() {
        let b = baseline(&spread());
        let now = b.runs.clone();
        let c = judge(&b, &[set()], &now, &[]);
        assert_eq!(c.len(), 3);
        assert!(c.iter().all(|c| c.status == Status::Within && c.identical && c.diff == 0.0), "{c:?}");
        assert_eq!(exit_code(&c), 0);
        let (_, s) = mean_std(&spread());
        let se = s * (2.0f64 / 16.0).sqrt();
        let x = &c[0];
        assert!((x.tol - 3.0 * se).abs() < 1e-15 && (x.sure_to_catch - 4.645 * se).abs() < 1e-15, "{x:?}");
        // Porosity up by 4 se: beyond 3 se, a shift; the interval says it is inside the 0.005 margin or not.
        let mut moved = now.clone();
        for r in moved.iter_mut().filter(|r| r.quantity == Quantity::Porosity) {
            r.value += 4.0 * se;
        }
        let c = judge(&b, &[set()], &moved, &[]);
        let p = c.iter().find(|c| c.quantity == Quantity::Porosity).unwrap();
        assert_eq!(p.status, Status::Shift, "{p:?}");
        assert!((p.diff - 4.0 * se).abs() < 1e-12 && p.detail.contains("porosity moved by +0.0146"), "{}", p.detail);
        assert_eq!(exit_code(&c), 1);
        // 2.5 se: within (a reordering of sums looks like this).
        for r in moved.iter_mut().filter(|r| r.quantity == Quantity::Porosity) {
            r.value -= 1.5 * se;
        }
        let p = judge(&b, &[set()], &moved, &[]).into_iter().find(|c| c.quantity == Quantity::Porosity).unwrap();
        assert_eq!(p.status, Status::Within, "{p:?}");
        assert!(!p.identical);
    }

    #[test]
    fn a_floor_holds_the_tolerance_up_and_a_case_that_stopped_breaks_its_checks() {
        let mut s = set();
        s.floors.zl = 1.0;
        let b = Baseline { sets: vec![s.clone()], ..baseline(&spread()) };
        let mut moved = b.runs.clone();
        for r in moved.iter_mut().filter(|r| r.quantity == Quantity::Zl) {
            r.value += 0.5;
        }
        let c = judge(&b, &[s.clone()], &moved, &[]);
        let zl = c.iter().find(|c| c.quantity == Quantity::Zl).unwrap();
        assert_eq!((zl.status, zl.tol), (Status::Within, 1.0));
        // Seed 3 stopped: every quantity at that P is broken, and names it.
        let stopped = Broken { set: "t".into(), p_percent: 50.0, seed: 3, message: "unstable run at step 9".into() };
        let now: Vec<Run> = b.runs.iter().filter(|r| r.seed != 3).cloned().collect();
        let c = judge(&b, &[s], &now, &[stopped]);
        assert!(c.iter().all(|c| c.status == Status::Broken && c.detail.contains("seed 3: unstable run at step 9") && c.detail.starts_with("1 of 16")), "{c:?}");
        assert_eq!(exit_code(&c), 1);
    }

    #[test]
    fn the_embedded_baseline_judged_against_itself_is_within_and_bit_identical() {
        // The rule's identity: its own values pass, every check bit-identical.
        let b = Baseline::embedded().unwrap();
        let sets = b.sets.clone();
        let c = judge(&b, &sets, &b.runs, &[]);
        assert!(!c.is_empty() && c.iter().all(|c| c.status == Status::Within && c.identical));
    }
}
