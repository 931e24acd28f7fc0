//! Cross-code verification: the same exported scene run in bimix, YADE and LIGGGHTS, measured by
//! one code (bimix's), compared case by case.
//!
//! Each code follows its own trajectory from the same initial cloud (granular packings are
//! chaotic: round-off differences grow), so agreement is statistical, and it is decided by an
//! equivalence test: per P and quantity, the 90 % confidence interval (Welch) of the difference of
//! the seed-means, peer - bimix, against the margins +-0.005 in porosity and +-0.1 in ZL and Z.
//! `agree`: the whole interval inside the margin; `differ`: the whole interval outside it;
//! `inconclusive`: otherwise, with the seeds per code that the observed spread says would decide.
//! Two seeds per code give intervals ten times the margins: inconclusive, never "agree".

pub mod peers;

use crate::stats::mean_std;
use crate::error::{BimixError, Result};
use crate::code::{Code, Peer};
use crate::export::export_scene;
use crate::io::{read_summary, write_atomic, write_prepared};
use crate::plot::{Chart, Series};
use crate::protocol::load::measure_peer;
use crate::protocol::prepare::prepare_on_current_pool;
use crate::record::Summary;
use crate::protocol::{run_jobs, Monitor, Silent};
use crate::scene::Scene;
use crate::sweep::SweepSpec;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of crosscheck_runs.csv: one case in one code.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub case: usize,
    pub p_percent: f64,
    pub seed: u64,
    pub code: crate::code::Code,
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

/// Run one case in one code (reusing a finished result), returning bimix's measurement of it.
pub fn run_case(spec: &SweepSpec, out: &Path, case: &crate::sweep::Case, code: Code) -> Result<Summary> {
    run_case_with(spec, out, case, code, &Silent)
}

/// `run_case` with a monitor: a bimix run stops at its next check when cancelled (a peer run
/// in progress is left to finish: its result is kept for the resume).
pub fn run_case_with(spec: &SweepSpec, out: &Path, case: &crate::sweep::Case, code: Code, monitor: &dyn Monitor) -> Result<Summary> {
    let scene = spec.case_scene(case);
    let base = spec.case_dir(out, case);
    match code.peer() {
        None => {
            let dir = base.join(code.name());
            if dir.join("summary.json").exists() {
                return read_summary(&dir.join("summary.json"));
            }
            let p = prepare_on_current_pool(&scene, monitor)?;
            write_prepared(&dir, &p)?;
            Ok(p.summary)
        }
        Some(c) => {
            let dir = base.join(c.name());
            let res = dir.join("result");
            if res.join("summary.json").exists() {
                return read_summary(&res.join("summary.json"));
            }
            let export = dir.join("export");
            export_scene(&scene, c, &export)?;
            peers::run(c, &export, &res, &dir.join(format!("{}.log", c.name())))?;
            let m = measure_peer(&res)?;
            write_atomic(&res.join("summary.json"), serde_json::to_string_pretty(&m).expect("serialises").as_bytes())?;
            Ok(m)
        }
    }
}

/// The margins of the cross-code comparison (issue 4's aims): porosity, ZL, Z.
pub const MARGINS: [(&str, f64); 3] = [("porosity", 0.005), ("zl", 0.1), ("z", 0.1)];

/// One row of crosscheck.csv: one quantity at one P, one peer against bimix.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Verdict {
    pub p_percent: f64,
    pub code: crate::code::Code,
    pub quantity: String,
    pub seeds_bimix: usize,
    pub seeds_peer: usize,
    pub bimix: f64,
    pub bimix_sd: f64,
    pub peer: f64,
    pub peer_sd: f64,
    /// peer - bimix, and its 90 % confidence interval.
    pub diff: f64,
    pub lo: f64,
    pub hi: f64,
    pub margin: f64,
    pub verdict: crate::stats::Verdict,
    /// Seeds per code that the observed spreads say would decide (empty once decided, or when the
    /// difference sits on the margin).
    pub seeds_to_decide: Option<usize>,
}

fn quantity(r: &Row, q: &str) -> f64 {
    match q {
        "porosity" => r.porosity,
        "zl" => r.zl,
        _ => r.z,
    }
}

/// Each peer against bimix, per P and quantity.
pub fn verdicts(rows: &[Row]) -> Vec<Verdict> {
    let mut ps: Vec<f64> = rows.iter().map(|r| r.p_percent).collect();
    ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
    ps.dedup();
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).filter(|&c| c != Code::Bimix).collect();
    codes.sort();
    codes.dedup();
    let mut out = vec![];
    for &p in &ps {
        let col = |code: Code, q: &str| -> Vec<f64> { rows.iter().filter(|r| r.p_percent == p && r.code == code).map(|r| quantity(r, q)).collect() };
        for c in &codes {
            for (q, margin) in MARGINS {
                let (b, x) = (col(Code::Bimix, q), col(*c, q));
                if b.is_empty() || x.is_empty() {
                    continue;
                }
                let e = crate::stats::welch(&b, &x, margin);
                let ((mb, sb), (mx, sx)) = (mean_std(&b), mean_std(&x));
                out.push(Verdict {
                    p_percent: p,
                    code: *c,
                    quantity: q.into(),
                    seeds_bimix: b.len(),
                    seeds_peer: x.len(),
                    bimix: mb,
                    bimix_sd: sb,
                    peer: mx,
                    peer_sd: sx,
                    diff: e.diff,
                    lo: e.lo,
                    hi: e.hi,
                    margin,
                    verdict: e.verdict,
                    seeds_to_decide: if e.verdict == crate::stats::Verdict::Inconclusive { e.seeds_to_decide } else { None },
                });
            }
        }
    }
    out
}

/// The verdicts as crosscheck.csv.
pub fn verdicts_csv(v: &[Verdict]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for x in v {
        w.serialize(x).map_err(|e| BimixError::Input { what: "crosscheck.csv".into(), detail: e.to_string() })?;
    }
    w.into_inner().map_err(|e| BimixError::Input { what: "crosscheck.csv".into(), detail: e.to_string() })
}

pub fn report(rows: &[Row], v: &[Verdict], title: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Cross-code check: {title}\n");
    let _ = writeln!(
        md,
        "Seed-means per P (± seed standard deviation); d = peer - bimix with its 90 % confidence interval (Welch); \
         `agree`: the interval inside ±margin (0.005 porosity, 0.1 ZL and Z), `differ`: wholly outside, `inconclusive`: \
         otherwise, with the seeds per code the observed spread says would decide.\n"
    );
    let _ = writeln!(md, "| P (%) | code | quantity | seeds (bimix/peer) | bimix | peer | d | 90 % CI | margin | verdict | seeds to decide |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
    for x in v {
        let d = if x.quantity == "porosity" { 4 } else { 3 };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {}/{} | {:.d$} ± {:.d$} | {:.d$} ± {:.d$} | {:+.d$} | [{:+.d$}, {:+.d$}] | ±{} | {} | {} |",
            x.p_percent,
            x.code,
            x.quantity,
            x.seeds_bimix,
            x.seeds_peer,
            x.bimix,
            x.bimix_sd,
            x.peer,
            x.peer_sd,
            x.diff,
            x.lo,
            x.hi,
            x.margin,
            x.verdict.name(),
            x.seeds_to_decide.map(|n| n.to_string()).unwrap_or_default(),
        );
    }
    let count = |k: crate::stats::Verdict| v.iter().filter(|x| x.verdict == k).count();
    let _ = writeln!(
        md,
        "\n{} comparisons: {} agree, {} differ, {} inconclusive.",
        v.len(),
        count(crate::stats::Verdict::Agree),
        count(crate::stats::Verdict::Differ),
        count(crate::stats::Verdict::Inconclusive)
    );
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).collect();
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

pub fn charts(out: &Path, rows: &[Row], dim: u32, verdicts: &[Verdict]) -> Result<()> {
    let mut codes: Vec<Code> = rows.iter().map(|r| r.code).collect();
    codes.sort();
    codes.dedup();
    let series = |f: fn(&Row) -> f64| -> Vec<Series> {
        codes
            .iter()
            .map(|c| {
                let mut ps: Vec<f64> = rows.iter().filter(|r| r.code == *c).map(|r| r.p_percent).collect();
                ps.sort_by(|a, b| a.partial_cmp(b).unwrap());
                ps.dedup();
                let pts = ps
                    .iter()
                    .map(|&p| {
                        let v: Vec<f64> = rows.iter().filter(|r| r.code == *c && r.p_percent == p).map(f).collect();
                        let (m, s) = mean_std(&v);
                        (p, m, s)
                    })
                    .collect();
                Series { name: c.to_string(), points: pts, line: true, hollow: *c != Code::Bimix }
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
    .save(&out.join("crosscheck_porosity_vs_p"))?;
    // The verdicts: each peer's difference from bimix with its 90 % interval, against the margins.
    let peers: Vec<Code> = codes.iter().copied().filter(|&c| c != Code::Bimix).collect();
    for (q, margin) in MARGINS {
        let series = peers
            .iter()
            .enumerate()
            .map(|(k, c)| {
                // Side by side: each code shifted a little in P so the bars do not cover each other.
                let shift = (k as f64 - (peers.len() as f64 - 1.0) / 2.0) * 1.5;
                let pts = verdicts.iter().filter(|v| v.code == *c && v.quantity == q).map(|v| (v.p_percent + shift, v.diff, 0.5 * (v.hi - v.lo))).collect();
                Series { name: format!("{c} - bimix (90 % CI)"), points: pts, line: false, hollow: k % 2 == 1 }
            })
            .collect();
        let name = match q {
            "zl" => "ZL",
            "z" => "Z",
            _ => "porosity",
        };
        Chart {
            title: format!("{dim}D: {name}, peer - bimix, against the margin +-{margin}"),
            x_label: "P (%)".into(),
            y_label: format!("difference in {name}"),
            series,
            hlines: vec![(margin, format!("+{margin}")), (-margin, format!("-{margin}")), (0.0, String::new())],
            // Below the lower margin at small P: where the intervals are not (P = 0 has no LL pairs).
            legend_at: crate::plot::LegendAt::LowerLeft,
            ..Default::default()
        }
        .save(&out.join(format!("crosscheck_diff_{q}")))?;
    }
    Ok(())
}

/// Run every case in every code (bimix always), `jobs` processes at a time, and write
/// crosscheck_runs.csv (one row per case and code), crosscheck.csv (the verdicts), crosscheck.md
/// and the overlay charts.
pub fn run(spec: &SweepSpec, out: &Path, codes: &[Peer], jobs: usize) -> Result<(Vec<Row>, Vec<Verdict>)> {
    run_with(spec, out, codes, jobs, &Silent)
}

/// `run` with a monitor for cancellation (finished runs stay on disk; a rerun resumes).
pub fn run_with(spec: &SweepSpec, out: &Path, codes: &[Peer], jobs: usize, monitor: &dyn Monitor) -> Result<(Vec<Row>, Vec<Verdict>)> {
    for &c in codes {
        peers::locate(c)?;
    }
    spec.claim(out)?;
    let cases = spec.cases();
    let mut tasks: Vec<(usize, Code)> = vec![];
    for c in &cases {
        tasks.push((c.index, Code::Bimix));
        for &code in codes {
            tasks.push((c.index, code.code()));
        }
    }
    let results: Vec<Result<Row>> = run_jobs(&tasks, jobs, "crosscheck [{elapsed_precise}] {bar:30} {pos}/{len} runs", |&(k, code)| {
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: format!("crosscheck case {k}"), step: 0 });
        }
        run_case_with(spec, out, &cases[k], code, monitor).map(|s| Row::of(k, &s)).map_err(|e| match e {
            e @ BimixError::Interrupted { .. } => e,
            e => BimixError::Input {
                what: format!("case {k} (P = {}%, seed {}) in {}", cases[k].p_percent, cases[k].seed, code),
                detail: e.to_string(),
            },
        })
    })?;
    let rows: Vec<Row> = results.into_iter().collect::<Result<_>>()?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r).map_err(|e| BimixError::Input { what: "csv".into(), detail: e.to_string() })?;
    }
    write_atomic(&out.join("crosscheck_runs.csv"), &w.into_inner().expect("in memory"))?;
    let title = format!("{}D alpha {}, B = {}", spec.scene.dim, spec.scene.mixture.alpha, spec.scene.box_.width);
    let v = write_judgement(out, &rows, &title, spec.scene.dim)?;
    Ok((rows, v))
}

/// Judge `rows` and write crosscheck.csv (the verdicts), crosscheck.md and the charts into `out`.
pub fn write_judgement(out: &Path, rows: &[Row], title: &str, dim: u32) -> Result<Vec<Verdict>> {
    let v = verdicts(rows);
    write_atomic(&out.join("crosscheck.csv"), &verdicts_csv(&v)?)?;
    write_atomic(&out.join("crosscheck.md"), report(rows, &v, title).as_bytes())?;
    charts(out, rows, dim, &v)?;
    Ok(v)
}

/// Read a crosscheck_runs.csv (e.g. a recorded one under reference/).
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

    fn row(code: Code, p: f64, seed: u64, por: f64, zl: f64) -> Row {
        Row {
            case: 0,
            p_percent: p,
            seed,
            code,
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

    fn verdict<'a>(v: &'a [Verdict], q: &str) -> &'a Verdict {
        v.iter().find(|x| x.quantity == q).unwrap()
    }

    #[test]
    fn two_seeds_with_todays_spread_are_inconclusive_not_agree() {
        // The spreads of the recorded 2D alpha 2 runs at P = 50 % (porosity sd ~0.005, ZL ~0.06):
        // the old 99 % t-tolerance called this "within"; the 90 % interval spans +-0.016 and
        // +-0.2, wider than the margins, so nothing can be concluded from two seeds.
        let rows = vec![
            row(Code::Bimix, 50.0, 1, 0.115, 1.45),
            row(Code::Bimix, 50.0, 2, 0.123, 1.55),
            row(Code::Yade, 50.0, 1, 0.116, 1.50),
            row(Code::Yade, 50.0, 2, 0.122, 1.58),
        ];
        let v = verdicts(&rows);
        assert_eq!(v.len(), 3, "porosity, ZL and Z");
        for q in ["porosity", "zl"] {
            let x = verdict(&v, q);
            assert_eq!(x.verdict, crate::stats::Verdict::Inconclusive, "{q}: {x:?}");
            assert!(x.seeds_to_decide.unwrap() > 2, "{q}: {x:?}");
            assert!(x.lo < -x.margin || x.hi > x.margin, "{q}: the interval must cross the margin");
        }
        // Z is identical in all four (4.0): a zero spread decides at once.
        assert_eq!(verdict(&v, "z").verdict, crate::stats::Verdict::Agree);
    }

    #[test]
    fn enough_seeds_decide_agree_and_a_clear_offset_differs() {
        // 16 seeds each, porosity spread 0.003, a difference of 0.001: the interval (+-0.0018)
        // lies inside +-0.005.
        let mut rows = vec![];
        for k in 0..16u64 {
            let e = if k % 2 == 0 { 0.003 } else { -0.003 };
            rows.push(row(Code::Bimix, 0.0, k, 0.120 + e, 0.0));
            rows.push(row(Code::Liggghts, 0.0, k, 0.121 - e, 0.0));
        }
        let v = verdicts(&rows);
        let x = verdict(&v, "porosity");
        assert_eq!(x.verdict, crate::stats::Verdict::Agree, "{x:?}");
        assert!((x.diff - 0.001).abs() < 1e-12 && x.hi < 0.005 && x.lo > -0.005, "{x:?}");
        assert_eq!(x.seeds_to_decide, None);
        // The same spreads 0.02 apart: the whole interval beyond the margin.
        for r in rows.iter_mut().filter(|r| r.code == Code::Liggghts) {
            r.porosity += 0.019;
        }
        let x = verdict(&verdicts(&rows), "porosity").clone();
        assert_eq!(x.verdict, crate::stats::Verdict::Differ, "{x:?}");
        assert!(x.lo > 0.005, "{x:?}");
    }
}
