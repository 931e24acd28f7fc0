//! The direct shear test across codes (`bimix crosscheck --shear`): one packing prepared by bimix
//! per P and seed, sheared by bimix and by each peer with the same split box, friction case
//! (Table 2), speed, displacement and timestep (`export::export_for_shear`), so that what is
//! compared is the shear test, not the preparation. Per P, case and peer, phi_max is judged by a
//! paired equivalence test over the samples (the same packings in both codes): the 90 % interval of
//! the mean difference peer - bimix against +-1 deg, the paper's onset level (a change of phi_max
//! below 1 deg is, for the paper, no change).

use super::peers;
use crate::code::{Code, Peer};
use crate::error::{BimixError, Result};
use crate::io::{read_shear_summary, write_atomic, write_shear};
use crate::plot::{Chart, Series};
use crate::protocol::{run_jobs, Monitor};
use crate::record::ShearSummary;
use crate::stats::{mean_std, paired, Verdict as Decision};
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The margin on phi_max, deg (the paper's onset level: reference/methods/README.md).
pub const MARGIN_DEG: f64 = 1.0;

/// One row of crosscheck_shear_runs.csv: one sample sheared by one code with one case.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShearRun {
    pub p_percent: f64,
    pub seed: u64,
    pub case: u32,
    pub code: Code,
    pub phi_max_deg: f64,
    pub displacement_at_peak_mm: f64,
    pub peak_at_end: bool,
    pub tau_peak_kpa: f64,
    pub sigma_kpa: f64,
    pub n_particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
}

impl ShearRun {
    pub fn of(s: &ShearSummary) -> ShearRun {
        ShearRun {
            p_percent: s.p_percent,
            seed: s.seed,
            case: s.case,
            code: s.code,
            phi_max_deg: s.phi_max_deg,
            displacement_at_peak_mm: s.displacement_at_peak_m * 1e3,
            peak_at_end: s.peak_at_end,
            tau_peak_kpa: s.tau_peak_pa / 1e3,
            sigma_kpa: s.sigma_pa / 1e3,
            n_particles: s.n_particles,
            steps: s.steps,
            wall_seconds: s.wall_seconds,
        }
    }
}

/// One row of crosscheck_shear.csv: phi_max at one P and case, one peer against bimix.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShearVerdict {
    pub p_percent: f64,
    pub case: u32,
    pub code: Code,
    /// Samples sheared by both codes (the pairs).
    pub samples: usize,
    pub bimix: f64,
    pub bimix_sd: f64,
    pub peer: f64,
    pub peer_sd: f64,
    /// Mean of peer - bimix over the samples, and its 90 % interval.
    pub diff: f64,
    pub lo: f64,
    pub hi: f64,
    pub margin: f64,
    pub verdict: Decision,
    pub seeds_to_decide: Option<usize>,
}

/// Each peer against bimix per P and case, paired by sample.
pub fn verdicts(runs: &[ShearRun]) -> Vec<ShearVerdict> {
    let mut keys: Vec<(f64, u32, Code)> = runs.iter().filter(|r| r.code != Code::Bimix).map(|r| (r.p_percent, r.case, r.code)).collect();
    keys.sort_by(|a, b| a.partial_cmp(b).unwrap());
    keys.dedup();
    let mut out = vec![];
    for (p, case, code) in keys {
        let of = |c: Code, seed: u64| runs.iter().find(|r| r.p_percent == p && r.case == case && r.code == c && r.seed == seed);
        let pairs: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.p_percent == p && r.case == case && r.code == code)
            .filter_map(|r| of(Code::Bimix, r.seed).map(|b| (b.phi_max_deg, r.phi_max_deg)))
            .collect();
        if pairs.is_empty() {
            continue;
        }
        let (b, x): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
        let e = paired(&b, &x, MARGIN_DEG);
        let ((mb, sb), (mx, sx)) = (mean_std(&b), mean_std(&x));
        out.push(ShearVerdict {
            p_percent: p,
            case,
            code,
            samples: b.len(),
            bimix: mb,
            bimix_sd: sb,
            peer: mx,
            peer_sd: sx,
            diff: e.diff,
            lo: e.lo,
            hi: e.hi,
            margin: MARGIN_DEG,
            verdict: e.verdict,
            seeds_to_decide: if e.verdict == Decision::Inconclusive { e.seeds_to_decide } else { None },
        });
    }
    out
}

/// One sample's test in one code: the bimix shear of the prepared folder, or the peer's of its
/// export (a finished result is reused: a sweep resumes).
fn shear_one(spec: &SweepSpec, out: &Path, sample: &crate::sweep::Case, case: u32, code: Code, displacement: Option<f64>, monitor: &dyn Monitor) -> Result<ShearSummary> {
    let prepared = spec.case_dir(out, sample).join(Code::Bimix.name());
    let (dir, results) = test_dirs(spec, out, sample, case, code);
    let done = results.join("summary.json");
    if done.exists() {
        return read_shear_summary(&done);
    }
    match code.peer() {
        None => {
            let o = crate::protocol::shear::shear_prepared_on_current_pool(&prepared, case, displacement, monitor)?;
            write_shear(&results, &o)?;
            Ok(o.summary)
        }
        Some(p) => {
            let export = dir.join("export");
            crate::export::export_for_shear(&prepared, p, case, displacement, &export)?;
            Ok(peers::shear(p, &export, &results)?.summary)
        }
    }
}

/// Where one sample's test in one code lives, and where its shear.csv and summary.json are:
/// bimix's beside its prepared packing (as `bimix shear` writes them), a peer's in the result
/// folder beside its export.
fn test_dirs(spec: &SweepSpec, out: &Path, sample: &crate::sweep::Case, case: u32, code: Code) -> (PathBuf, PathBuf) {
    let dir = spec.case_dir(out, sample).join(code.name()).join(format!("shear_case{case}"));
    let results = if code.peer().is_some() { dir.join("result") } else { dir.clone() };
    (dir, results)
}

/// What `crosscheck --shear` runs besides the samples: the cases, the codes, the displacement.
pub struct ShearPlan {
    pub cases: Vec<u32>,
    pub codes: Vec<Peer>,
    /// Shear displacement, m (None: the scene's shear.displacement_fraction x B).
    pub displacement: Option<f64>,
}

/// Prepare every sample (bimix), shear each with every case in bimix and every peer, `jobs`
/// processes at a time; write crosscheck_shear_runs.csv, crosscheck_shear.csv (the verdicts),
/// crosscheck_shear.md and the interval chart.
pub fn run(spec: &SweepSpec, out: &Path, plan: &ShearPlan, jobs: usize, monitor: &dyn Monitor) -> Result<(Vec<ShearRun>, Vec<ShearVerdict>)> {
    for &c in &plan.codes {
        peers::locate_driver(c, peers::Driver::Shear)?;
    }
    for &k in &plan.cases {
        crate::protocol::shear::table2_case(k)?;
    }
    spec.claim(out)?;
    let samples = spec.cases();
    let prepared: Vec<usize> = samples.iter().map(|c| c.index).collect();
    run_jobs(&prepared, jobs, "prepare [{elapsed_precise}] {bar:30} {pos}/{len} samples", |&k| {
        super::run_case_with(spec, out, &samples[k], Code::Bimix, monitor).map(|_| ())
    })?
    .into_iter()
    .collect::<Result<Vec<()>>>()?;
    let mut tasks: Vec<(usize, u32, Code)> = vec![];
    for s in &samples {
        for &case in &plan.cases {
            tasks.push((s.index, case, Code::Bimix));
            for &p in &plan.codes {
                tasks.push((s.index, case, p.code()));
            }
        }
    }
    let results = run_jobs(&tasks, jobs, "shear [{elapsed_precise}] {bar:30} {pos}/{len} tests", |&(k, case, code)| {
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: format!("crosscheck --shear sample {k}"), step: 0 });
        }
        shear_one(spec, out, &samples[k], case, code, plan.displacement, monitor).map(|s| ShearRun::of(&s)).map_err(|e| match e {
            e @ BimixError::Interrupted { .. } => e,
            e => BimixError::Input {
                what: format!("shear case {case} of sample {k} (P = {}%, seed {}) in {code}", samples[k].p_percent, samples[k].seed),
                detail: e.to_string(),
            },
        })
    })?;
    let runs: Vec<ShearRun> = results.into_iter().collect::<Result<_>>()?;
    crate::io::write_csv(&out.join("crosscheck_shear_runs.csv"), &runs)?;
    let title = format!("{}D alpha {}, B = {}", spec.scene.dim, spec.scene.mixture.alpha, spec.scene.box_.width);
    curves(spec, out, plan, &title)?;
    let v = write_judgement(out, &runs, &title)?;
    Ok((runs, v))
}

/// One point of crosscheck_shear_curves.csv: the mobilised friction angle of one test.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CurvePoint {
    pub p_percent: f64,
    pub seed: u64,
    pub case: u32,
    pub code: Code,
    pub displacement_mm: f64,
    pub phi_deg: f64,
}

/// The curves behind the verdicts, as a reader would look at them: phi = atan(tau / sigma)
/// against displacement for the first sample of each P, every code, one chart per case
/// (crosscheck_shear_curves.csv and crosscheck_shear_curves_caseK.png).
fn curves(spec: &SweepSpec, out: &Path, plan: &ShearPlan, title: &str) -> Result<()> {
    let samples = spec.cases();
    let mut firsts: Vec<&crate::sweep::Case> = vec![];
    for s in &samples {
        if !firsts.iter().any(|f| f.p_percent == s.p_percent) {
            firsts.push(s);
        }
    }
    let mut codes = vec![Code::Bimix];
    codes.extend(plan.codes.iter().map(|p| p.code()));
    let mut points = vec![];
    for &case in &plan.cases {
        for s in &firsts {
            for &code in &codes {
                let rows: Vec<crate::record::ShearRow> = crate::io::read_csv(&test_dirs(spec, out, s, case, code).1.join("shear.csv"))?;
                points.extend(rows.iter().map(|r| CurvePoint { p_percent: s.p_percent, seed: s.seed, case, code, displacement_mm: r.displacement_m * 1e3, phi_deg: r.phi_deg }));
            }
        }
    }
    crate::io::write_csv(&out.join("crosscheck_shear_curves.csv"), &points)?;
    curves_chart(out, &points, title)
}

/// One chart per case from crosscheck_shear_curves.csv's points.
pub fn curves_chart(out: &Path, points: &[CurvePoint], title: &str) -> Result<()> {
    let mut cases: Vec<u32> = points.iter().map(|x| x.case).collect();
    cases.sort();
    cases.dedup();
    for case in cases {
        let mut keys: Vec<(f64, u64, Code)> = points.iter().filter(|x| x.case == case).map(|x| (x.p_percent, x.seed, x.code)).collect();
        keys.sort_by(|a, b| a.partial_cmp(b).unwrap());
        keys.dedup();
        let series = keys
            .iter()
            .map(|&(p, seed, code)| Series {
                name: format!("P {p} %, seed {seed}: {code}"),
                points: points.iter().filter(|x| x.case == case && x.p_percent == p && x.seed == seed && x.code == code).map(|x| (x.displacement_mm, x.phi_deg, 0.0)).collect(),
                line: true,
                hollow: false,
            })
            .collect();
        Chart {
            title: format!("Direct shear, case {case}, one packing per P in every code: {title}"),
            x_label: "shear displacement (mm)".into(),
            y_label: "mobilised friction angle atan(tau / sigma) (deg)".into(),
            curves: series,
            legend_at: crate::plot::LegendAt::Auto,
            ..Default::default()
        }
        .save(&out.join(format!("crosscheck_shear_curves_case{case}")))?;
    }
    Ok(())
}

/// Judge `runs` and write crosscheck_shear.csv, crosscheck_shear.md and the chart into `out`.
pub fn write_judgement(out: &Path, runs: &[ShearRun], title: &str) -> Result<Vec<ShearVerdict>> {
    let v = verdicts(runs);
    let mut w = csv::Writer::from_writer(Vec::new());
    for x in &v {
        w.serialize(x).map_err(|e| BimixError::Input { what: "crosscheck_shear.csv".into(), detail: e.to_string() })?;
    }
    let bytes = w.into_inner().map_err(|e| BimixError::Input { what: "crosscheck_shear.csv".into(), detail: e.to_string() })?;
    write_atomic(&out.join("crosscheck_shear.csv"), &bytes)?;
    write_atomic(&out.join("crosscheck_shear.md"), report(runs, &v, title).as_bytes())?;
    chart(out, &v, title)?;
    Ok(v)
}

/// Read a crosscheck_shear_runs.csv (e.g. a recorded one under reference/crosscheck/).
pub fn read_runs(path: &Path) -> Result<Vec<ShearRun>> {
    crate::io::read_csv(path)
}

/// The verdict table and what the runs cost.
pub fn report(runs: &[ShearRun], v: &[ShearVerdict], title: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Direct shear across codes: {title}\n");
    let _ = writeln!(
        md,
        "The same packings (prepared by bimix) sheared by each code; phi_max per sample, paired by sample. \
         Verdict: the 90 % interval of the mean difference peer - bimix inside +-{MARGIN_DEG} deg (agree), \
         wholly outside it (differ), else inconclusive.\n"
    );
    let _ = writeln!(md, "| P (%) | case | code | samples | bimix phi_max (deg) | peer phi_max (deg) | peer - bimix [90 % CI] | verdict |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for x in v {
        let more = x.seeds_to_decide.map(|n| format!(" (~{n} samples would decide)")).unwrap_or_default();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.2} +- {:.2} | {:.2} +- {:.2} | {:+.2} [{:+.2}, {:+.2}] | {}{more} |",
            x.p_percent,
            x.case,
            x.code,
            x.samples,
            x.bimix,
            x.bimix_sd,
            x.peer,
            x.peer_sd,
            x.diff,
            x.lo,
            x.hi,
            x.verdict.name()
        );
    }
    let at_end = runs.iter().filter(|r| r.peak_at_end).count();
    if at_end > 0 {
        let _ = writeln!(md, "\n{at_end} of {} tests peaked at their last row: their phi_max is a lower bound.", runs.len());
    }
    let mut codes: Vec<Code> = runs.iter().map(|r| r.code).collect();
    codes.sort();
    codes.dedup();
    let _ = writeln!(md, "\n| code | tests | process time (s) | mean per test (s) |\n|---|---|---|---|");
    for c in codes {
        let g: Vec<&ShearRun> = runs.iter().filter(|r| r.code == c).collect();
        let t: f64 = g.iter().map(|r| r.wall_seconds).sum();
        let _ = writeln!(md, "| {c} | {} | {t:.0} | {:.1} |", g.len(), t / g.len() as f64);
    }
    md
}

/// Each peer's difference from bimix with its 90 % interval, per case against P, and the margins.
fn chart(out: &Path, v: &[ShearVerdict], title: &str) -> Result<()> {
    let mut keys: Vec<(u32, Code)> = v.iter().map(|x| (x.case, x.code)).collect();
    keys.sort();
    keys.dedup();
    let n = keys.len() as f64;
    let series = keys
        .iter()
        .enumerate()
        .map(|(k, &(case, code))| {
            // Side by side in P, so that the bars of the cases do not cover each other.
            let shift = (k as f64 - (n - 1.0) / 2.0) * 3.0;
            let pts = v.iter().filter(|x| x.case == case && x.code == code).map(|x| (x.p_percent + shift, x.diff, 0.5 * (x.hi - x.lo))).collect();
            Series { name: format!("case {case}: {code} - bimix (90 % CI)"), points: pts, line: false, hollow: k % 2 == 1 }
        })
        .collect();
    let lo = v.iter().map(|x| x.lo).filter(|x| x.is_finite()).fold(-MARGIN_DEG, f64::min);
    let hi = v.iter().map(|x| x.hi).filter(|x| x.is_finite()).fold(MARGIN_DEG, f64::max);
    Chart {
        title: format!("phi_max, peer - bimix on the same packings: {title}"),
        x_label: "P (%)".into(),
        y_label: "difference in phi_max (deg)".into(),
        series,
        hlines: vec![(MARGIN_DEG, format!("margin +-{MARGIN_DEG} deg")), (-MARGIN_DEG, String::new()), (0.0, String::new())],
        legend_at: crate::plot::LegendAt::LowerLeft,
        y_range: Some((lo - 0.6 * (hi - lo), hi + 0.08 * (hi - lo))),
        ..Default::default()
    }
    .save(&out.join("crosscheck_shear_diff"))
}

/// Where `crosscheck --shear` writes by default.
pub fn default_out(dim: u32, alpha: f64) -> PathBuf {
    PathBuf::from(format!("out/crosscheck_shear_{dim}d_alpha{alpha}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(p: f64, seed: u64, case: u32, code: Code, phi: f64) -> ShearRun {
        ShearRun {
            p_percent: p,
            seed,
            case,
            code,
            phi_max_deg: phi,
            displacement_at_peak_mm: 1.0,
            peak_at_end: false,
            tau_peak_kpa: 80.0,
            sigma_kpa: 100.0,
            n_particles: 100,
            steps: 1000,
            wall_seconds: 1.0,
        }
    }

    /// Pairs are made by seed: a peer that reads each sample's bimix value + 2 deg differs, however
    /// the samples spread, and one that reads it within +-0.2 deg agrees; a sample sheared by the
    /// peer alone is no pair.
    #[test]
    fn verdicts_pair_the_samples_by_seed() {
        let bimix = [30.0, 36.0, 33.0, 39.0, 31.0, 35.0, 37.0, 32.0];
        let mut runs = vec![];
        for (k, &b) in bimix.iter().enumerate() {
            let seed = k as u64 + 1;
            runs.push(run(50.0, seed, 2, Code::Bimix, b));
            runs.push(run(50.0, seed, 2, Code::Lammps, b + 2.0 + if k % 2 == 0 { 0.1 } else { -0.1 }));
            runs.push(run(50.0, seed, 4, Code::Bimix, b - 5.0));
            runs.push(run(50.0, seed, 4, Code::Lammps, b - 5.0 + if k % 2 == 0 { 0.2 } else { -0.2 }));
        }
        runs.push(run(50.0, 99, 2, Code::Lammps, 10.0));
        let v = verdicts(&runs);
        assert_eq!(v.len(), 2);
        let (c2, c4) = (&v[0], &v[1]);
        assert_eq!((c2.case, c2.samples, c2.verdict), (2, 8, Decision::Differ));
        assert!((c2.diff - 2.0).abs() < 1e-12 && c2.lo > 1.0);
        assert_eq!((c4.case, c4.samples, c4.verdict), (4, 8, Decision::Agree));
        assert!(c4.diff.abs() < 1e-12 && c4.hi < 1.0);
        // Welch on the same numbers could not tell: the seed spread (3 deg) is far above the margin.
        let (b, x): (Vec<f64>, Vec<f64>) = bimix.iter().map(|&b| (b - 5.0, b - 5.0)).unzip();
        assert_eq!(crate::stats::welch(&b, &x, MARGIN_DEG).verdict, Decision::Inconclusive);
    }
}
