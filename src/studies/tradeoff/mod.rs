//! The speed-accuracy chart (`bimix tradeoff`): one case under a grid of method choices, each
//! against a converged reference of the same case.
//!
//! The reference is the case with a 6x smaller timestep (dt_fraction 0.05) and 10x tighter
//! equilibrium tolerances, over the same seeds. Every variant changes one choice from the default
//! scene; its error is |mean over seeds - reference mean| in porosity, ZL and (with a shear stage)
//! phi_max, with the standard error of that difference from the two seed spreads as its error
//! bar, and the reference's seed standard error drawn as the noise level: a variant under that
//! line is as good as the reference can tell. Cost is the mean wall time of one run. YADE and
//! LIGGGHTS runs of the same case (`--peers`) go on the chart as points of their own.
//!
//! Every run is a `prepare` folder under OUT/runs/VARIANT/seedK (reused when its scene.toml is
//! unchanged), so an interrupted study resumes; tradeoff.csv and the charts are rewritten at the end.

use crate::error::{BimixError, Result};
use crate::code::Peer;
use crate::io::read_summary;
use crate::protocol::Monitor;
use crate::scene::Scene;
use std::path::{Path, PathBuf};

mod options;
mod report;
mod variants;

pub use options::{default_case, TradeoffOptions, TradeoffRow};
pub use report::table_text;
use report::write;
pub use variants::{families, reference, scale_stiffness, variants, Variant, TABLE1_BOX};

struct Sample {
    wall: f64,
    steps: f64,
    porosity: f64,
    zl: f64,
    phi: f64,
}

/// The message of a failure recorded in `dir` for this same scene.
fn recorded_failure(dir: &Path, s: &Scene) -> Option<String> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("failed.json")).ok()?).ok()?;
    (v["scene"].as_str() == Some(s.to_toml().as_str())).then(|| format!("{} (recorded)", v["message"].as_str().unwrap_or("")))
}

/// Prepare (and shear) one seed of a scene into `dir`, reusing a finished run. A run the method
/// stops (unstable, not converged) leaves `failed.json` (its scene and message), so a resumed
/// study does not spend the time again.
fn sample(s: &Scene, dir: &Path, threads: usize, shear_case: Option<u32>, monitor: &dyn Monitor) -> Result<Sample> {
    let toml = s.to_toml();
    let failed = dir.join("failed.json");
    if !super::holds(dir, s) {
        let p = match crate::protocol::prepare::prepare(s, threads, monitor) {
            Ok(p) => p,
            Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                let v = serde_json::json!({ "scene": toml, "message": e.to_string() });
                crate::io::write_atomic(&failed, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                return Err(e);
            }
            Err(e) => return Err(e),
        };
        crate::io::write_prepared(dir, &p)?;
    }
    let m = read_summary(&dir.join("summary.json"))?;
    let (mut wall, mut phi) = (m.wall_seconds, f64::NAN);
    if let Some(case) = shear_case {
        let sdir = dir.join(format!("shear_case{case}"));
        let path = sdir.join("summary.json");
        if !path.exists() {
            let o = match crate::protocol::shear::shear_prepared(dir, case, None, threads, monitor) {
                Ok(o) => o,
                Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => {
                    let v = serde_json::json!({ "scene": toml, "message": format!("shear: {e}") });
                    crate::io::write_atomic(&failed, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
                    return Err(e);
                }
                Err(e) => return Err(e),
            };
            crate::io::write_shear(&sdir, &o)?;
        }
        let sh = crate::io::read_shear_summary(&path)?;
        wall += sh.wall_seconds;
        phi = sh.phi_max_deg;
    }
    Ok(Sample { wall, steps: m.steps as f64, porosity: m.porosity, zl: m.zl, phi })
}

fn row_of(family: &str, label: &str, threads: usize, samples: &[Sample]) -> TradeoffRow {
    let col = |f: &dyn Fn(&Sample) -> f64| crate::stats::mean_std(&samples.iter().map(f).collect::<Vec<_>>());
    let (wall, _) = col(&|x| x.wall);
    let (steps, _) = col(&|x| x.steps);
    let (porosity, porosity_sd) = col(&|x| x.porosity);
    let (zl, zl_sd) = col(&|x| x.zl);
    let (phi, phi_sd) = col(&|x| x.phi);
    TradeoffRow {
        family: family.into(),
        label: label.into(),
        seeds: samples.len(),
        threads,
        wall_seconds: wall,
        steps,
        porosity,
        porosity_sd,
        zl,
        zl_sd,
        phi_max_deg: phi,
        phi_max_sd: phi_sd,
        err_porosity: f64::NAN,
        err_porosity_se: f64::NAN,
        err_zl: f64::NAN,
        err_zl_se: f64::NAN,
        err_phi: f64::NAN,
        err_phi_se: f64::NAN,
        pareto_zl: false,
        pareto_porosity: false,
        failed: String::new(),
    }
}

fn seed_scene(base: &Scene, k: u64) -> Scene {
    let mut s = base.clone();
    s.seed = base.seed + k;
    s
}

/// One row of the study before it runs: the reference or a variant, its scene (or why the scene
/// refuses the choice), its folder and threads.
struct Planned {
    family: String,
    label: String,
    threads: usize,
    scene: std::result::Result<Scene, String>,
    dir: PathBuf,
}

fn plan(o: &TradeoffOptions) -> Result<Vec<Planned>> {
    let runs = o.out.join("runs");
    let mut refs = o.base.clone();
    reference(&mut refs);
    refs.validate()?;
    let mut rows = vec![Planned { family: "reference".into(), label: "reference (dt 0.05, tolerances x0.1)".into(), threads: 1, scene: Ok(refs), dir: runs.join("reference") }];
    for v in variants(&o.base, &o.families) {
        let mut s = o.base.clone();
        (v.apply)(&mut s);
        let slug: String = v.label.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' { c } else { '_' }).collect();
        // A choice the scene refuses is a row of the study (say why), not its end.
        let scene = s.validate().map(|_| s).map_err(|e| e.to_string());
        rows.push(Planned { family: v.family.into(), label: v.label, threads: v.threads, scene, dir: runs.join(slug) });
    }
    Ok(rows)
}

/// What one seed of one row gave: a sample, or the method's own stop (a result of the study).
enum Outcome {
    Sample(Sample),
    Stopped(String),
    Skipped,
}

/// Run the study; returns the rows (the reference first).
///
/// One-thread rows run `o.jobs` seeds at a time (each run on one core, so their costs stay
/// comparable with each other); rows with more threads run afterwards, alone.
pub fn tradeoff(o: &TradeoffOptions, monitor: &dyn Monitor) -> Result<Vec<TradeoffRow>> {
    if o.seeds == 0 {
        return Err(BimixError::invalid("--seeds", 0, "need at least one seed"));
    }
    let planned = plan(o)?;
    let tasks: Vec<(usize, u64)> = (0..planned.len()).filter(|&i| planned[i].scene.is_ok()).flat_map(|i| (0..o.seeds).map(move |k| (i, k))).collect();
    // A row stops at its first failing seed: the seeds after it are not worth the time.
    let first_failure: Vec<std::sync::atomic::AtomicU64> = planned.iter().map(|_| std::sync::atomic::AtomicU64::new(u64::MAX)).collect();
    let run = |&(i, k): &(usize, u64)| -> Result<Outcome> {
        use std::sync::atomic::Ordering::SeqCst;
        let p = &planned[i];
        if first_failure[i].load(SeqCst) < k {
            return Ok(Outcome::Skipped);
        }
        let (sk, dir) = (seed_scene(p.scene.as_ref().expect("only valid scenes are queued"), k), p.dir.join(format!("seed{k}")));
        monitor.stage(&format!("{} {k}", p.label));
        let outcome = match recorded_failure(&dir, &sk) {
            Some(m) => Outcome::Stopped(m),
            None => match sample(&sk, &dir, p.threads, o.shear_case, monitor) {
                Ok(x) => Outcome::Sample(x),
                Err(e @ (BimixError::Unstable { .. } | BimixError::NotConverged { .. })) => Outcome::Stopped(e.to_string()),
                Err(e) => return Err(e),
            },
        };
        if matches!(outcome, Outcome::Stopped(_)) {
            first_failure[i].fetch_min(k, SeqCst);
        }
        Ok(outcome)
    };
    let (alone, shared): (Vec<usize>, Vec<usize>) = (0..tasks.len()).partition(|&t| planned[tasks[t].0].threads > 1);
    let mut outcomes: Vec<Option<Result<Outcome>>> = (0..tasks.len()).map(|_| None).collect();
    for (order, jobs) in [(shared, o.jobs), (alone, 1)] {
        let picked: Vec<(usize, u64)> = order.iter().map(|&t| tasks[t]).collect();
        let by_order: Vec<usize> = (0..picked.len()).collect();
        for (t, r) in order.iter().zip(crate::protocol::run_queue(&picked, &by_order, jobs, run)?) {
            outcomes[*t] = Some(r);
        }
    }
    let mut per_row: Vec<Vec<(u64, Outcome)>> = planned.iter().map(|_| vec![]).collect();
    for (&(i, k), r) in tasks.iter().zip(outcomes) {
        per_row[i].push((k, r.expect("every task ran")?));
    }
    let empty = || Sample { wall: f64::NAN, steps: f64::NAN, porosity: f64::NAN, zl: f64::NAN, phi: f64::NAN };
    let mut rows = vec![];
    for (p, mut outs) in planned.iter().zip(per_row) {
        outs.sort_by_key(|(k, _)| *k);
        let (mut samples, mut failed) = (vec![], String::new());
        if let Err(e) = &p.scene {
            failed = e.clone();
        }
        for (_, out) in outs {
            match out {
                Outcome::Sample(x) => samples.push(x),
                Outcome::Stopped(m) => {
                    failed = m;
                    break;
                }
                Outcome::Skipped => break,
            }
        }
        if p.family == "reference" && !failed.is_empty() {
            return Err(BimixError::invalid("reference", &p.label, &format!("the converged reference must finish: {failed}")));
        }
        if samples.is_empty() {
            samples.push(empty());
        }
        let mut r = row_of(&p.family, &p.label, p.threads, &samples);
        r.failed = failed;
        rows.push(r);
    }
    if !o.peers.is_empty() {
        let spec = crate::sweep::SweepSpec::new(o.base.clone(), vec![o.base.mixture.p_percent], o.seeds)?;
        let cases = spec.cases();
        let tasks: Vec<(Peer, usize)> = o.peers.iter().flat_map(|&c| (0..cases.len()).map(move |j| (c, j))).collect();
        let by_order: Vec<usize> = (0..tasks.len()).collect();
        let runs = crate::protocol::run_queue(&tasks, &by_order, o.jobs, |&(code, j)| {
            monitor.stage(&format!("{code:?} seed {}", cases[j].seed));
            crate::crosscheck::run_case_with(&spec, &o.out.join("peers"), &cases[j], code.code(), monitor)
        })?;
        let mut runs = runs.into_iter();
        for &code in &o.peers {
            let mut samples = vec![];
            for _ in 0..cases.len() {
                let m = runs.next().expect("one run per task")?;
                samples.push(Sample { wall: m.wall_seconds, steps: m.steps as f64, porosity: m.porosity, zl: m.zl, phi: f64::NAN });
            }
            rows.push(row_of("peer", &format!("{} (same case, default settings)", code.name()), 1, &samples));
        }
    }
    errors(&mut rows);
    write(&rows, o)?;
    Ok(rows)
}

/// Errors against the reference (row 0) and the Pareto flags.
pub fn errors(rows: &mut [TradeoffRow]) {
    let r0 = rows[0].clone();
    let se = |sd: f64, n: usize| sd / (n as f64).sqrt();
    for r in rows.iter_mut() {
        r.err_porosity = (r.porosity - r0.porosity).abs();
        r.err_porosity_se = se(r.porosity_sd, r.seeds).hypot(se(r0.porosity_sd, r0.seeds));
        r.err_zl = (r.zl - r0.zl).abs();
        r.err_zl_se = se(r.zl_sd, r.seeds).hypot(se(r0.zl_sd, r0.seeds));
        r.err_phi = (r.phi_max_deg - r0.phi_max_deg).abs();
        r.err_phi_se = se(r.phi_max_sd, r.seeds).hypot(se(r0.phi_max_sd, r0.seeds));
    }
    let front = |rows: &[TradeoffRow], err: &dyn Fn(&TradeoffRow) -> f64, k: usize| {
        let (t, e) = (rows[k].wall_seconds, err(&rows[k]));
        let ok = |r: &TradeoffRow| r.failed.is_empty() && r.wall_seconds.is_finite() && err(r).is_finite();
        ok(&rows[k])
            && !rows.iter().enumerate().any(|(j, o)| j != k && ok(o) && o.wall_seconds <= t && err(o) <= e && (o.wall_seconds < t || err(o) < e))
    };
    for k in 1..rows.len() {
        let fz = front(&rows[1..], &|r: &TradeoffRow| r.err_zl, k - 1);
        let fp = front(&rows[1..], &|r: &TradeoffRow| r.err_porosity, k - 1);
        rows[k].pareto_zl = fz;
        rows[k].pareto_porosity = fp;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(label: &str, t: f64, zl: f64, failed: bool) -> TradeoffRow {
        let mut x = row_of("f", label, 1, &[Sample { wall: t, steps: 1.0, porosity: 0.1, zl, phi: f64::NAN }]);
        if failed {
            x.failed = "stopped".into();
        }
        x
    }

    #[test]
    fn pareto_front_keeps_only_undominated_finished_choices() {
        // Reference ZL 1.0; errors: a 0.5 @ 1 s, b 0.1 @ 2 s, c 0.2 @ 3 s (dominated by b),
        // d 0.0 @ 0.5 s but failed (never on the front, whatever its numbers).
        let mut rows = vec![r("ref", 10.0, 1.0, false), r("a", 1.0, 1.5, false), r("b", 2.0, 0.9, false), r("c", 3.0, 1.2, false), r("d", 0.5, 1.0, true)];
        errors(&mut rows);
        let front: Vec<&str> = rows[1..].iter().filter(|x| x.pareto_zl).map(|x| x.label.as_str()).collect();
        assert_eq!(front, ["a", "b"]);
        assert!((rows[2].err_zl - 0.1).abs() < 1e-12);
    }
}
