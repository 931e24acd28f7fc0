//! Cross-code verification: the same exported scene run in bimix, YADE and LIGGGHTS, measured by
//! one code (bimix's), compared case by case.
//!
//! Each code follows its own trajectory from the same initial cloud (granular packings are
//! chaotic: round-off differences grow), so agreement is statistical: per P, the seed-mean of a
//! peer must lie within the tolerance of bimix's seed-mean, with the tolerance derived from the
//! seed spread: tol = max(t sqrt(2/n) s, floor), s the pooled standard deviation over n seeds per
//! code, t the two-sided 99 % Student quantile for 2n - 2 degrees of freedom (a two-sample t test:
//! with 2 seeds the spread itself is known to one degree of freedom, so t = 9.9, not 3), floors
//! 0.005 for porosity and 0.1 for ZL (the aims of issue 4). More seeds tighten it quickly (t = 4.6
//! at 3 seeds, 3.4 at 5).

pub mod peers;

use crate::analysis::thresholds::mean_std;
use crate::error::{BimixError, Result};
use crate::export::{export_scene, Code};
use crate::io::{read_summary, write_atomic, write_prepared};
use crate::plot::{Chart, Series};
use crate::protocol::load::measure_peer;
use crate::protocol::prepare::{prepare_on_current_pool, Summary};
use crate::protocol::{run_jobs, Monitor, Silent};
use crate::scene::Scene;
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of crosscheck.csv.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub case: usize,
    pub p_percent: f64,
    pub seed: u64,
    pub code: String,
    pub porosity: f64,
    pub porosity_bulk: f64,
    pub zl: f64,
    pub zs: f64,
    pub z: f64,
    pub stress_top_pa: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub version: String,
}

impl Row {
    pub fn of(case: usize, s: &Summary) -> Row {
        Row {
            case,
            p_percent: s.p_percent,
            seed: s.seed,
            code: s.code.clone(),
            porosity: s.porosity,
            porosity_bulk: s.porosity_bulk,
            zl: s.zl,
            zs: s.zs,
            z: s.z,
            stress_top_pa: s.stress_top_pa,
            steps: s.steps,
            wall_seconds: s.wall_seconds,
            particle_steps_per_second: s.particle_steps_per_second,
            version: s.version.clone(),
        }
    }
}

fn code_name(c: Code) -> &'static str {
    match c {
        Code::Yade => "yade",
        Code::Liggghts => "liggghts",
    }
}

/// Run one case in one code (reusing a finished result), returning bimix's measurement of it.
pub fn run_case(spec: &SweepSpec, out: &Path, case: &crate::sweep::Case, code: Option<Code>) -> Result<Summary> {
    run_case_with(spec, out, case, code, &Silent)
}

/// `run_case` with a monitor: a bimix run stops at its next check when cancelled (a peer run
/// in progress is left to finish: its result is kept for the resume).
pub fn run_case_with(spec: &SweepSpec, out: &Path, case: &crate::sweep::Case, code: Option<Code>, monitor: &dyn Monitor) -> Result<Summary> {
    let scene = spec.case_scene(case);
    let base = spec.case_dir(out, case);
    match code {
        None => {
            let dir = base.join("bimix");
            if dir.join("summary.json").exists() {
                return read_summary(&dir.join("summary.json"));
            }
            let p = prepare_on_current_pool(&scene, monitor)?;
            write_prepared(&dir, &p)?;
            Ok(p.summary)
        }
        Some(c) => {
            let dir = base.join(code_name(c));
            let res = dir.join("result");
            if res.join("summary.json").exists() {
                return read_summary(&res.join("summary.json"));
            }
            let export = dir.join("export");
            export_scene(&scene, c, &export)?;
            peers::run(c, &export, &res, &dir.join(format!("{}.log", code_name(c))))?;
            let m = measure_peer(&res)?;
            write_atomic(&res.join("summary.json"), serde_json::to_string_pretty(&m).expect("serialises").as_bytes())?;
            Ok(m)
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    pub p_percent: f64,
    pub code: String,
    pub seeds: usize,
    pub porosity: f64,
    pub porosity_bimix: f64,
    pub d_porosity: f64,
    pub tol_porosity: f64,
    pub zl: f64,
    pub zl_bimix: f64,
    pub d_zl: f64,
    pub tol_zl: f64,
    pub within: bool,
}

/// Compare each peer's seed-means with bimix's, per P.
pub fn verdicts(rows: &[Row]) -> Vec<Verdict> {
    let mut ps: Vec<f64> = rows.iter().map(|r| r.p_percent).collect();
    ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ps.dedup();
    let mut codes: Vec<String> = rows.iter().map(|r| r.code.clone()).filter(|c| c != "bimix").collect();
    codes.sort();
    codes.dedup();
    let mut out = vec![];
    for &p in &ps {
        let col = |code: &str, f: fn(&Row) -> f64| -> Vec<f64> {
            rows.iter().filter(|r| r.p_percent == p && r.code == code).map(f).collect()
        };
        let (bp, bz) = (col("bimix", |r| r.porosity), col("bimix", |r| r.zl));
        if bp.is_empty() {
            continue;
        }
        for c in &codes {
            let (cp, cz) = (col(c, |r| r.porosity), col(c, |r| r.zl));
            if cp.is_empty() {
                continue;
            }
            let n = bp.len().min(cp.len()) as f64;
            let pooled = |a: &[f64], b: &[f64]| {
                let (sa, sb) = (mean_std(a).1, mean_std(b).1);
                ((sa * sa + sb * sb) / 2.0).sqrt()
            };
            let k = student_t_99(2.0 * n - 2.0) * (2.0 / n).sqrt();
            let tol_p = (k * pooled(&bp, &cp)).max(0.005);
            let tol_z = (k * pooled(&bz, &cz)).max(0.1);
            let (mp, mz) = (mean_std(&cp).0, mean_std(&cz).0);
            let (bmp, bmz) = (mean_std(&bp).0, mean_std(&bz).0);
            out.push(Verdict {
                p_percent: p,
                code: c.clone(),
                seeds: cp.len(),
                porosity: mp,
                porosity_bimix: bmp,
                d_porosity: mp - bmp,
                tol_porosity: tol_p,
                zl: mz,
                zl_bimix: bmz,
                d_zl: mz - bmz,
                tol_zl: tol_z,
                within: (mp - bmp).abs() <= tol_p && (mz - bmz).abs() <= tol_z,
            });
        }
    }
    out
}

/// Two-sided 99 % quantile of Student's t distribution (t_0.995) for `df` degrees of freedom.
pub fn student_t_99(df: f64) -> f64 {
    const T: [f64; 30] = [
        63.657, 9.925, 5.841, 4.604, 4.032, 3.707, 3.499, 3.355, 3.250, 3.169, 3.106, 3.055, 3.012, 2.977, 2.947,
        2.921, 2.898, 2.878, 2.861, 2.845, 2.831, 2.819, 2.807, 2.797, 2.787, 2.779, 2.771, 2.763, 2.756, 2.750,
    ];
    if df < 1.0 {
        return f64::INFINITY;
    }
    let k = df.floor() as usize;
    if k <= 30 {
        T[k - 1]
    } else {
        2.576 // normal limit
    }
}

pub fn report(rows: &[Row], v: &[Verdict], title: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Cross-code check: {title}\n");
    let _ = writeln!(
        md,
        "Seed-means per P; d = peer - bimix; tolerance max(t sqrt(2/n) s_pooled, floor), t the two-sided 99 % Student \
         quantile for 2n - 2 degrees of freedom, floors 0.005 (porosity) and 0.1 (ZL).\n"
    );
    let _ = writeln!(md, "| P (%) | code | seeds | porosity | bimix | d | tol | ZL | bimix | d | tol | verdict |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for x in v {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.4} | {:.4} | {:+.4} | {:.4} | {:.3} | {:.3} | {:+.3} | {:.3} | {} |",
            x.p_percent,
            x.code,
            x.seeds,
            x.porosity,
            x.porosity_bimix,
            x.d_porosity,
            x.tol_porosity,
            x.zl,
            x.zl_bimix,
            x.d_zl,
            x.tol_zl,
            if x.within { "within" } else { "OUTSIDE" }
        );
    }
    let mut codes: Vec<&str> = rows.iter().map(|r| r.code.as_str()).collect();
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

pub fn charts(out: &Path, rows: &[Row], dim: u32) -> Result<()> {
    let mut codes: Vec<String> = rows.iter().map(|r| r.code.clone()).collect();
    codes.sort();
    codes.dedup();
    let series = |f: fn(&Row) -> f64| -> Vec<Series> {
        codes
            .iter()
            .map(|c| {
                let mut ps: Vec<f64> = rows.iter().filter(|r| &r.code == c).map(|r| r.p_percent).collect();
                ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
                ps.dedup();
                let pts = ps
                    .iter()
                    .map(|&p| {
                        let v: Vec<f64> = rows.iter().filter(|r| &r.code == c && r.p_percent == p).map(f).collect();
                        let (m, s) = mean_std(&v);
                        (p, m, s)
                    })
                    .collect();
                Series { name: c.clone(), points: pts, line: true, hollow: c != "bimix" }
            })
            .collect()
    };
    let (lv_l, lv_s) = crate::sweep::curves::zl_levels(dim);
    Chart {
        title: format!("{dim}D: ZL against P, three codes"),
        x_label: "P (%)".into(),
        y_label: "ZL".into(),
        series: series(|r| r.zl),
        hlines: vec![(lv_l, format!("ZL = {lv_l}")), (lv_s, format!("ZL = {lv_s}"))],
        ..Default::default()
    }
    .save(&out.join("crosscheck_zl_vs_p"))?;
    Chart {
        title: format!("{dim}D: porosity against P, three codes"),
        x_label: "P (%)".into(),
        y_label: "porosity (measurement ball)".into(),
        series: series(|r| r.porosity),
        ..Default::default()
    }
    .save(&out.join("crosscheck_porosity_vs_p"))
}

/// Run every case in every code (bimix always), `jobs` processes at a time, and write
/// crosscheck.csv, crosscheck.md and the overlay charts.
pub fn run(spec: &SweepSpec, out: &Path, codes: &[Code], jobs: usize) -> Result<(Vec<Row>, Vec<Verdict>)> {
    run_with(spec, out, codes, jobs, &Silent)
}

/// `run` with a monitor for cancellation (finished runs stay on disk; a rerun resumes).
pub fn run_with(spec: &SweepSpec, out: &Path, codes: &[Code], jobs: usize, monitor: &dyn Monitor) -> Result<(Vec<Row>, Vec<Verdict>)> {
    for &c in codes {
        peers::locate(c)?;
    }
    spec.claim(out)?;
    let cases = spec.cases();
    let mut tasks: Vec<(usize, Option<Code>)> = vec![];
    for c in &cases {
        tasks.push((c.index, None));
        for &code in codes {
            tasks.push((c.index, Some(code)));
        }
    }
    let results: Vec<Result<Row>> = run_jobs(&tasks, jobs, "crosscheck [{elapsed_precise}] {bar:30} {pos}/{len} runs", |&(k, code)| {
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: format!("crosscheck case {k}"), step: 0 });
        }
        run_case_with(spec, out, &cases[k], code, monitor).map(|s| Row::of(k, &s)).map_err(|e| match e {
            e @ BimixError::Interrupted { .. } => e,
            e => BimixError::Input {
                what: format!("case {k} (P = {}%, seed {}) in {}", cases[k].p_percent, cases[k].seed, code.map_or("bimix", code_name)),
                detail: e.to_string(),
            },
        })
    })?;
    let rows: Vec<Row> = results.into_iter().collect::<Result<_>>()?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| BimixError::Input { what: "csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("crosscheck.csv"), &w.into_inner().expect("in memory"))?;
    let v = verdicts(&rows);
    let title = format!("{}D alpha {}, B = {}", spec.scene.dim, spec.scene.mixture.alpha, spec.scene.box_.width);
    write_atomic(&out.join("crosscheck.md"), report(&rows, &v, &title).as_bytes())?;
    charts(out, &rows, spec.scene.dim)?;
    Ok((rows, v))
}

/// Read a crosscheck.csv (e.g. a recorded one under reference/).
pub fn read_rows(path: &Path) -> Result<Vec<Row>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
    r.deserialize()
        .map(|x| x.map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() }))
        .collect()
}

/// The scene of a cross-check: bimix's defaults, but in 3D a constant particle stiffness (the
/// peers take one stiffness per contact type): kn = 4e4 N/m per particle, 2e4 N/m per contact,
/// = 4 Ec R at R = 0.5 mm, unless `kn` is given.
pub fn scene(dim: u32, alpha: f64, box_mm: Option<f64>, kn: Option<f64>, seed: u64) -> Result<Scene> {
    let mut s = Scene::default_for(dim, alpha, 0.0);
    let kn = kn.or(if dim == 3 { Some(4e4) } else { None });
    s.override_with(&crate::scene::Overrides { box_mm, kn, seed: Some(seed), ..Default::default() });
    s.validate()?;
    Ok(s)
}

pub fn default_out(dim: u32, alpha: f64) -> PathBuf {
    PathBuf::from(format!("out/crosscheck_{dim}d_alpha{alpha}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(code: &str, p: f64, seed: u64, por: f64, zl: f64) -> Row {
        Row {
            case: 0,
            p_percent: p,
            seed,
            code: code.into(),
            porosity: por,
            porosity_bulk: por,
            zl,
            zs: 0.0,
            z: 4.0,
            stress_top_pa: 1e5,
            steps: 1,
            wall_seconds: 1.0,
            particle_steps_per_second: 1.0,
            version: "t".into(),
        }
    }

    #[test]
    fn verdict_uses_the_t_quantile_and_the_floors() {
        // Identical spreads 0.01 in porosity: pooled s = 0.00707, n = 2, t(2 df) = 9.925.
        let rows = vec![
            row("bimix", 50.0, 1, 0.12, 1.5),
            row("bimix", 50.0, 2, 0.13, 1.5),
            row("yade", 50.0, 1, 0.15, 1.5),
            row("yade", 50.0, 2, 0.16, 1.75),
        ];
        let v = verdicts(&rows);
        assert_eq!(v.len(), 1);
        let tol = 9.925 * (0.01f64 / 2f64.sqrt()) * 1.0;
        assert!((v[0].tol_porosity - tol).abs() < 1e-12, "{}", v[0].tol_porosity);
        assert!((v[0].d_porosity - 0.03).abs() < 1e-12);
        // ZL: bimix spread 0, yade spread 0.177 -> pooled 0.125; tol = 9.925 * 0.125 = 1.24 > 0.1 floor.
        assert!(v[0].within);
        // A large offset with no spread falls back to the floors and fails.
        let rows = vec![row("bimix", 0.0, 1, 0.12, 0.0), row("bimix", 0.0, 2, 0.12, 0.0), row("liggghts", 0.0, 1, 0.13, 0.0), row("liggghts", 0.0, 2, 0.13, 0.0)];
        let v = verdicts(&rows);
        assert_eq!(v[0].tol_porosity, 0.005);
        assert!(!v[0].within);
        assert_eq!(student_t_99(4.0), 4.604);
        assert_eq!(student_t_99(100.0), 2.576);
    }
}
