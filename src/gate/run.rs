//! Running a gate's sets: every case of every set in one queue (the most expensive first, one
//! thread a case, `jobs` at a time), then the shear tests of the shear sets, each set in its own
//! sweep folder under OUT/runs/<set>/. The runs of an earlier gate are reused only with
//! `resume` and only when the same executable made them: a gate never judges a stale result.

use super::baseline::{GateSet, Run};
use crate::code::Code;
use crate::error::{BimixError, Result};
use crate::protocol::{longest_first, run_jobs_in_order, Monitor};
use crate::record::{ShearSummary, Summary};
use crate::sweep::{Case, SweepSpec};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// This build: version and the commit it was built from.
pub fn build() -> String {
    format!("{} @ {}", env!("CARGO_PKG_VERSION"), env!("BIMIX_COMMIT"))
}

/// What tells one executable from another: the build and a hash of the executable's bytes (two
/// builds of one commit with an edit between them share the commit, not the hash).
fn executable_stamp() -> String {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    std::env::current_exe().ok().and_then(|p| std::fs::read(p).ok()).hash(&mut h);
    format!("bimix {} (executable {:016x})", build(), h.finish())
}

/// A case that did not finish: which, and what stopped it.
#[derive(Clone, Debug, PartialEq)]
pub struct Broken {
    pub set: String,
    pub p_percent: f64,
    pub seed: u64,
    pub message: String,
}

/// What a gate's runs produced.
#[derive(Clone, Debug)]
pub struct Ran {
    pub runs: Vec<Run>,
    pub broken: Vec<Broken>,
    pub seconds: f64,
}

/// Make OUT/runs ready: kept with `resume` when this executable made it, else emptied (when a
/// gate made it) or refused (when something else is there).
fn runs_folder(out: &Path, extra: &[String], resume: bool) -> Result<PathBuf> {
    let dir = out.join("runs");
    let stamp_path = dir.join("gate_build.txt");
    let stamp = format!("{}\n{}\n", executable_stamp(), extra.join(";"));
    if dir.exists() {
        match std::fs::read_to_string(&stamp_path) {
            Ok(old) if resume && old == stamp => return Ok(dir),
            Ok(_) => {
                if resume {
                    eprintln!("gate: the runs in {} were made by another build or scene change: running them again", dir.display());
                }
                std::fs::remove_dir_all(&dir).map_err(|e| BimixError::io(&dir, e))?;
            }
            Err(_) => {
                return Err(BimixError::Input { what: dir.display().to_string(), detail: "exists and was not made by `bimix gate` (no gate_build.txt); use another --out".into() });
            }
        }
    }
    crate::io::write_atomic(&stamp_path, stamp.as_bytes())?;
    Ok(dir)
}

/// Every installed peer the sets need, or an error saying which is missing and how to install it.
pub fn check_peers(sets: &[GateSet]) -> Result<()> {
    for s in sets {
        if let Some(p) = s.code.peer() {
            crate::crosscheck::peers::locate(p).map_err(|e| BimixError::Input { what: format!("gate set `{}` ({})", s.name, s.describe()), detail: e.to_string() })?;
        }
    }
    Ok(())
}

/// Run `sets` (each scene with `extra` applied after its own assignments) into OUT/runs.
pub fn run_sets(sets: &[GateSet], extra: &[String], out: &Path, jobs: usize, resume: bool, monitor: &dyn Monitor) -> Result<Ran> {
    let t0 = Instant::now();
    check_peers(sets)?;
    let specs: Vec<SweepSpec> = sets.iter().map(|s| s.spec(extra).map_err(|e| BimixError::Input { what: format!("gate set `{}`", s.name), detail: e.to_string() })).collect::<Result<_>>()?;
    let root = runs_folder(out, extra, resume)?;
    let dirs: Vec<PathBuf> = sets.iter().map(|s| root.join(&s.name)).collect();
    for (spec, dir) in specs.iter().zip(&dirs) {
        spec.claim(dir)?;
    }
    // The preparations (and peer runs) of every set in one queue.
    let tasks: Vec<(usize, Case)> = specs.iter().enumerate().flat_map(|(k, spec)| spec.cases().into_iter().map(move |c| (k, c))).collect();
    // A peer's step costs ~10 times bimix's (the race): start its cases first.
    let cost: Vec<f64> = tasks.iter().map(|(k, c)| specs[*k].case_scene(c).estimated_cost() * if sets[*k].code == Code::Bimix { 1.0 } else { 10.0 }).collect();
    let prepared: Vec<Result<Summary>> = run_jobs_in_order(&tasks, &longest_first(&cost), jobs, "gate [{elapsed_precise}] {bar:30} {pos}/{len} runs (eta {eta})", |(k, c)| {
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: format!("gate set {}", sets[*k].name), step: 0 });
        }
        match sets[*k].code {
            Code::Bimix => specs[*k].run_case_with(&dirs[*k], c, 1, monitor),
            code => crate::crosscheck::run_case_with(&specs[*k], &dirs[*k], c, code, monitor),
        }
    })?;
    let mut runs = vec![];
    let mut broken = vec![];
    let mut shear_tasks: Vec<(usize, Case, u32)> = vec![];
    for ((k, c), r) in tasks.iter().zip(prepared) {
        let s = &sets[*k];
        match r {
            Err(e @ BimixError::Interrupted { .. }) => return Err(e),
            Err(e) => broken.push(Broken { set: s.name.clone(), p_percent: c.p_percent, seed: c.seed, message: e.to_string() }),
            Ok(sum) if s.shear_cases.is_empty() => {
                let version = if s.code == Code::Bimix { build() } else { sum.version.clone() };
                for q in s.quantities() {
                    let value = crate::quantity::Packing::value(&sum, q).expect("a packing quantity");
                    runs.push(Run { set: s.name.clone(), code: s.code, p_percent: c.p_percent, seed: c.seed, quantity: q, value, version: version.clone() });
                }
            }
            Ok(_) => shear_tasks.extend(s.shear_cases.iter().map(|&sc| (*k, c.clone(), sc))),
        }
    }
    if !shear_tasks.is_empty() {
        let cost: Vec<f64> = shear_tasks.iter().map(|(k, c, _)| specs[*k].case_scene(c).estimated_cost()).collect();
        let sheared: Vec<Result<ShearSummary>> = run_jobs_in_order(&shear_tasks, &longest_first(&cost), jobs, "gate shear [{elapsed_precise}] {bar:30} {pos}/{len} tests (eta {eta})", |(k, c, sc)| {
            let case_dir = specs[*k].case_dir(&dirs[*k], c);
            let sdir = case_dir.join(format!("shear_case{sc}"));
            if let Ok(s) = crate::io::read_shear_summary(&sdir.join("summary.json")) {
                return Ok(s);
            }
            let o = crate::protocol::shear::shear_prepared_on_current_pool(&case_dir, *sc, None, monitor)?;
            crate::io::write_shear(&sdir, &o)?;
            Ok(o.summary)
        })?;
        for ((k, c, sc), r) in shear_tasks.iter().zip(sheared) {
            let s = &sets[*k];
            match r {
                Err(e @ BimixError::Interrupted { .. }) => return Err(e),
                Err(e) => broken.push(Broken { set: s.name.clone(), p_percent: c.p_percent, seed: c.seed, message: format!("shear case {sc}: {e}") }),
                Ok(sum) => runs.push(Run { set: s.name.clone(), code: s.code, p_percent: c.p_percent, seed: c.seed, quantity: crate::quantity::Quantity::PhiMax(*sc), value: sum.phi_max_deg, version: build() }),
            }
        }
    }
    Ok(Ran { runs, broken, seconds: t0.elapsed().as_secs_f64() })
}
