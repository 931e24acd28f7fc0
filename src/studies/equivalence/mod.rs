//! The equivalence study (`bimix equivalence`): does a cheaper protocol reach the same prepared
//! state? Each case is prepared over the same seeds with a baseline protocol and with each
//! candidate; for porosity, ZL and Z the paired 90 % confidence interval of the mean difference
//! (candidate - baseline, seed by seed: the same sizes and cloud) is held against a margin
//! (0.005 in porosity, 0.1 in ZL and Z, the cross-code margins): `agree` only when the whole
//! interval lies inside it ([`crate::stats::paired`]). Beside it, what the candidate costs: steps
//! (deposit and compress) and wall time as ratios to the baseline over the same seeds.
//!
//! A protocol is a base (`legacy`: the defaults before the fewer-steps work; `default`: today's)
//! and optionally a patch of scene fields, written `legacy:deposit.gravity_factor=16;...`.
//! Runs are `prepare` folders under OUT/runs/CASE/PROTOCOL/seedK, reused while their scene is
//! unchanged, so the study resumes; a run the method stops is a recorded failure, never rerun.

mod cases;
mod protocol;
mod report;
mod rows;

pub use cases::{select_cases, standard_cases, Case};
pub use protocol::{legacy, Protocol};
pub use rows::{EquivRow, Options, RunRow};

use report::{charts, report};

use crate::error::{BimixError, Result};
use crate::io::read_summary;
use crate::protocol::{run_jobs, Silent};
use crate::scene::Scene;
use crate::quantity::{Packing, Quantity};
use crate::stats::{mean_std, paired, Equivalence};
use std::path::Path;


/// A recorded failure in `dir` for this same scene (compared as a value, as `studies::holds`).
fn recorded_failure(dir: &Path, s: &Scene) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("failed.json")).ok()?).ok()?;
    let recorded = Scene::from_toml(v["scene"].as_str()?).ok()?;
    (&recorded == s).then(|| v["message"].as_str().unwrap_or("").to_string())
}

fn run_one(s: &Scene, dir: &Path, case: &str, protocol: &str) -> Result<RunRow> {
    let toml = s.to_toml();
    let mut row = RunRow {
        case: case.into(),
        protocol: protocol.into(),
        seed: s.seed,
        failed: String::new(),
        porosity: f64::NAN,
        zl: f64::NAN,
        z: f64::NAN,
        steps: 0,
        steps_deposit: 0,
        steps_compress: 0,
        steps_free_fall: 0,
        deposit_max_overlap_fraction: f64::NAN,
        wall_seconds: f64::NAN,
    };
    if let Some(msg) = recorded_failure(dir, s) {
        row.failed = msg;
        return Ok(row);
    }
    if !super::holds(dir, s) {
        match crate::protocol::prepare::prepare_on_current_pool(s, &Silent) {
            Ok(p) => crate::io::write_prepared(dir, &p)?,
            Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                let v = serde_json::json!({ "scene": toml, "message": e.to_string() });
                crate::io::write_atomic(&dir.join("failed.json"), serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                row.failed = e.to_string();
                return Ok(row);
            }
            Err(e) => return Err(e),
        }
    }
    let m = read_summary(&dir.join("summary.json"))?;
    Ok(RunRow {
        porosity: m.porosity,
        zl: m.zl,
        z: m.z,
        steps: m.steps,
        steps_deposit: m.steps_deposit,
        steps_compress: m.steps_compress,
        steps_free_fall: m.steps_free_fall,
        deposit_max_overlap_fraction: m.deposit_max_overlap_fraction,
        wall_seconds: m.wall_seconds,
        ..row
    })
}

/// Compare one candidate's runs with the baseline's on one case.
pub fn compare(case: &str, base: &[&RunRow], cand: &[&RunRow]) -> Vec<EquivRow> {
    let pairs: Vec<(&RunRow, &RunRow)> = base
        .iter()
        .filter(|b| b.failed.is_empty())
        .filter_map(|b| cand.iter().find(|c| c.seed == b.seed && c.failed.is_empty()).map(|c| (*b, *c)))
        .collect();
    let mean = |f: &dyn Fn(&RunRow) -> f64, side: usize| {
        mean_std(&pairs.iter().map(|p| f(if side == 0 { p.0 } else { p.1 })).collect::<Vec<_>>()).0
    };
    let ratio = |f: &dyn Fn(&RunRow) -> f64| mean(f, 1) / mean(f, 0);
    // A protocol change must stay inside the cross-code margins.
    Quantity::PACKING
        .iter()
        .map(|&q| {
            let margin = q.margin();
            let col = |side: usize| -> Vec<f64> {
                pairs
                    .iter()
                    .map(|p| {
                        let r = if side == 0 { p.0 } else { p.1 };
                        r.value(q).expect("a packing quantity")
                    })
                    .collect()
            };
            let (a, b) = (col(0), col(1));
            let e: Equivalence = paired(&a, &b, margin);
            let (bm, bs) = mean_std(&a);
            let (cm, cs) = mean_std(&b);
            EquivRow {
                case: case.into(),
                baseline: base.first().map(|r| r.protocol.clone()).unwrap_or_default(),
                candidate: cand.first().map(|r| r.protocol.clone()).unwrap_or_default(),
                quantity: q,
                pairs: pairs.len(),
                failed_baseline: base.iter().filter(|r| !r.failed.is_empty()).count(),
                failed_candidate: cand.iter().filter(|r| !r.failed.is_empty()).count(),
                baseline_mean: bm,
                baseline_sd: bs,
                candidate_mean: cm,
                candidate_sd: cs,
                diff: e.diff,
                ci90_lo: e.lo,
                ci90_hi: e.hi,
                margin,
                verdict: e.verdict,
                seeds_to_decide: e.seeds_to_decide,
                steps_ratio: ratio(&|r| r.steps as f64),
                deposit_steps_ratio: ratio(&|r| r.steps_deposit as f64),
                wall_ratio: ratio(&|r| r.wall_seconds),
                candidate_steps: mean(&|r| r.steps as f64, 1),
                candidate_deposit_over_free_fall: mean(&|r| r.steps_deposit as f64 / r.steps_free_fall as f64, 1),
                candidate_deposit_max_overlap: mean(&|r| r.deposit_max_overlap_fraction, 1),
            }
        })
        .collect()
}

/// Run (or reuse) every run of the study and write runs.csv, equivalence.csv/md and the charts.
pub fn run(o: &Options) -> Result<Vec<EquivRow>> {
    if o.seeds < 2 {
        return Err(BimixError::invalid("--seeds", o.seeds, "an interval needs at least 2 seeds (8 or more to decide)"));
    }
    if o.candidates.is_empty() {
        return Err(BimixError::invalid("--candidate", "(none)", "give at least one protocol to compare with the baseline"));
    }
    let protocols: Vec<&Protocol> = std::iter::once(&o.baseline).chain(o.candidates.iter()).collect();
    let mut tasks = vec![];
    for c in &o.cases {
        for p in &protocols {
            for k in 0..o.seeds {
                let mut s = c.scene.clone();
                s.seed = c.scene.seed + k;
                let s = p.apply(&s)?;
                let dir = o.out.join("runs").join(&c.label).join(p.slug()).join(format!("seed{}", s.seed));
                tasks.push((c.label.clone(), p.label.clone(), s, dir));
            }
        }
    }
    let results = run_jobs(&tasks, o.jobs, "{bar:30} {pos}/{len} runs [{elapsed_precise}, eta {eta}]", |(c, p, s, d)| run_one(s, d, c, p))?;
    let runs: Vec<RunRow> = results.into_iter().collect::<Result<_>>()?;
    crate::io::write_csv(&o.out.join("runs.csv"), &runs)?;
    let mut rows = vec![];
    for c in &o.cases {
        let of = |p: &str| runs.iter().filter(|r| r.case == c.label && r.protocol == p).collect::<Vec<_>>();
        let base = of(&o.baseline.label);
        for cand in &o.candidates {
            rows.extend(compare(&c.label, &base, &of(&cand.label)));
        }
    }
    crate::io::write_csv(&o.out.join("equivalence.csv"), &rows)?;
    crate::io::write_atomic(&o.out.join("equivalence.md"), report(&rows, &runs, o).as_bytes())?;
    charts(&o.out, &rows)?;
    Ok(rows)
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::Verdict;

    #[test]
    fn protocols_parse_and_apply_their_patch_on_their_base() {
        let case = &standard_cases()[0].scene;
        let p = Protocol::parse("legacy:deposit.gravity_factor=16").unwrap();
        let s = p.apply(case).unwrap();
        assert_eq!(s.deposit_gravity(), 16.0);
        assert_eq!(s.integration.dt_fraction, 0.3);
        assert_eq!(s.box_.width.value(), 0.040);
        let d = Protocol::parse("default").unwrap().apply(case).unwrap();
        assert_eq!(&d, case);
        assert!(Protocol::parse("newest").is_err());
        let e = Protocol::parse("legacy:deposit.gravity=2").unwrap().apply(case).unwrap_err().to_string();
        assert!(e.contains("deposit.gravity"), "{e}");
    }

    fn run(seed: u64, protocol: &str, porosity: f64, zl: f64) -> RunRow {
        RunRow {
            case: "c".into(),
            protocol: protocol.into(),
            seed,
            failed: String::new(),
            porosity,
            zl,
            z: 4.2,
            steps: if protocol == "b" { 100 } else { 20 },
            steps_deposit: 10,
            steps_compress: 10,
            steps_free_fall: 5,
            deposit_max_overlap_fraction: 0.01,
            wall_seconds: 1.0,
        }
    }

    #[test]
    fn comparison_pairs_by_seed_and_skips_failures() {
        let base: Vec<RunRow> = (1..=8).map(|k| run(k, "b", 0.12 + 0.003 * (k % 3) as f64, 1.4 + 0.05 * (k % 2) as f64)).collect();
        let mut cand: Vec<RunRow> = (1..=8).rev().map(|k| run(k, "c", 0.12 + 0.003 * (k % 3) as f64 + 0.0005, 1.4 + 0.05 * (k % 2) as f64)).collect();
        cand[0].failed = "stopped".into();
        let rows = compare("c", &base.iter().collect::<Vec<_>>(), &cand.iter().collect::<Vec<_>>());
        let p = rows.iter().find(|r| r.quantity == Quantity::Porosity).unwrap();
        assert_eq!(p.pairs, 7);
        assert_eq!(p.failed_candidate, 1);
        assert!((p.diff - 0.0005).abs() < 1e-12, "{}", p.diff);
        assert_eq!(p.verdict, Verdict::Agree);
        assert!((p.steps_ratio - 0.2).abs() < 1e-12);
        let z = rows.iter().find(|r| r.quantity == Quantity::Zl).unwrap();
        assert!(z.diff.abs() < 1e-12 && z.verdict == Verdict::Agree);
    }
}

