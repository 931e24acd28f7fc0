//! Cross-code verification: the same exported scene run in bimix, YADE, LIGGGHTS and LAMMPS, measured by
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
mod report;
pub mod shear;
mod row;
mod verdict;

pub use report::{charts, report};
pub use row::Row;
pub use verdict::{verdicts, verdicts_csv, Verdict};

use crate::error::{BimixError, Result};
use crate::code::{Code, Peer};
use crate::export::export_scene;
use crate::io::{read_summary, write_atomic, write_prepared};
use crate::protocol::load::measure_peer;
use crate::protocol::prepare::prepare_on_current_pool;
use crate::record::Summary;
use crate::protocol::{run_jobs, Monitor, Silent};
use crate::scene::Scene;
use crate::sweep::SweepSpec;
use std::path::{Path, PathBuf};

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
    crate::io::write_csv(&out.join("crosscheck_runs.csv"), &rows)?;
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
    crate::io::read_csv(path)
}

/// The scene of a cross-check: bimix's defaults, but in 3D a constant particle stiffness (the
/// peers take one stiffness per contact type): kn = 4e4 N/m per particle, 2e4 N/m per contact,
/// = 4 Ec R at R = 0.5 mm, unless `kn` is given.
pub fn scene(dim: u32, alpha: f64, box_mm: Option<f64>, kn: Option<f64>, seed: u64) -> Result<Scene> {
    scene_with(dim, alpha, box_mm, kn, seed, &[])
}

/// [`scene`] with `patch` (`--set`) applied before it is validated.
pub fn scene_with(dim: u32, alpha: f64, box_mm: Option<f64>, kn: Option<f64>, seed: u64, patch: &[crate::scene::patch::Assignment]) -> Result<Scene> {
    scene_from(None, dim, alpha, box_mm, kn, seed, patch)
}

/// [`scene_with`] from a scene file's scene instead of the defaults (`crosscheck --scene`): its
/// dim and alpha must be the ones the command names.
pub fn scene_from(base: Option<Scene>, dim: u32, alpha: f64, box_mm: Option<f64>, kn: Option<f64>, seed: u64, patch: &[crate::scene::patch::Assignment]) -> Result<Scene> {
    if let Some(b) = &base {
        if b.dim != dim {
            return Err(crate::error::BimixError::invalid("--scene", format!("dim = {}", b.dim), &format!("differs from --dim {dim}")));
        }
        if b.mixture.alpha != alpha {
            return Err(crate::error::BimixError::invalid("--scene", format!("mixture.alpha = {}", b.mixture.alpha), &format!("differs from --alpha {alpha}")));
        }
    }
    // The peers take one stiffness per contact type: a 3D default scene gets 4e4 N/m (4 Ec R at
    // R = 0.5 mm); a scene file keeps its own (the export refuses a contact-modulus rule by name).
    let kn = kn.or(if dim == 3 && base.is_none() { Some(4e4) } else { None });
    let mut s = base.unwrap_or_else(|| Scene::default_for(dim, alpha, 0.0));
    s.override_with(&crate::scene::CaseOptions { box_mm, kn, seed: Some(seed), ..Default::default() });
    if patch.is_empty() {
        s.validate()?;
        Ok(s)
    } else {
        s.patched(patch)
    }
}

pub fn default_out(dim: u32, alpha: f64) -> PathBuf {
    PathBuf::from(format!("out/crosscheck_{dim}d_alpha{alpha}"))
}

