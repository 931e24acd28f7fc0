//! Sweeps: `prepare` over P (and seeds), resumable, each case addressable alone.
//!
//! Layout of a sweep folder:
//! - `sweep.toml`: the base scene, the P list and the seed count (what `--case K` needs);
//! - `cases/p{P}_s{seed}/`: one `prepare` output per case; `summary.json` is written last, so its
//!   presence (with a matching `scene.toml`) marks a finished case, which is never recomputed;
//! - `curves.csv`: one row per case with every summary field; `curve_mean.csv`: mean and spread
//!   over seeds per P; `zl_vs_p`, `porosity_vs_p`, `zl_vs_porosity` as PNG and SVG.

pub mod curves;
pub mod lock;

use crate::error::{BimixError, Result};
use crate::io::{read_summary, write_atomic, write_prepared};
use crate::protocol::prepare::{prepare, prepare_on_current_pool};
use crate::record::Summary;
use crate::protocol::{Monitor, Silent};
use crate::scene::Scene;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SweepSpec {
    pub p_percent: Vec<f64>,
    pub seeds: u64,
    /// The scene every case starts from (its mixture.p_percent and seed are replaced).
    pub scene: Scene,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub index: usize,
    pub p_percent: f64,
    pub seed: u64,
}

impl SweepSpec {
    pub fn new(scene: Scene, p_percent: Vec<f64>, seeds: u64) -> Result<Self> {
        // A sweep lists its cases up front: bound it before anything is allocated.
        const MAX_SEEDS: u64 = 10_000;
        const MAX_CASES: u64 = 100_000;
        if p_percent.is_empty() {
            return Err(BimixError::invalid("--p", "(empty)", "give at least one P"));
        }
        for &p in &p_percent {
            if !(0.0..=100.0).contains(&p) {
                return Err(BimixError::invalid("--p", p, "each P must lie in [0, 100] percent"));
            }
        }
        if seeds == 0 {
            return Err(BimixError::invalid("--seeds", 0, "need at least one seed"));
        }
        if seeds > MAX_SEEDS {
            return Err(BimixError::invalid("--seeds", seeds, &format!("at most {MAX_SEEDS} seeds per P")));
        }
        if p_percent.len() as u64 * seeds > MAX_CASES {
            return Err(BimixError::invalid(
                "--seeds",
                seeds,
                &format!("{} P values x {seeds} seeds is more than {MAX_CASES} cases in one sweep", p_percent.len()),
            ));
        }
        let mut p = p_percent;
        p.sort_by(|a, b| a.partial_cmp(b).unwrap());
        p.dedup();
        scene.validate()?;
        Ok(SweepSpec { p_percent: p, seeds, scene })
    }

    /// Cases in a fixed order: P outer, seed inner; case K is stable for a given spec.
    pub fn cases(&self) -> Vec<Case> {
        let base = self.scene.seed;
        let mut v = vec![];
        for &p in &self.p_percent {
            for s in 0..self.seeds {
                v.push(Case { index: v.len(), p_percent: p, seed: base + s });
            }
        }
        v
    }

    pub fn case_scene(&self, c: &Case) -> Scene {
        let mut s = self.scene.clone();
        s.mixture.p_percent = c.p_percent;
        s.seed = c.seed;
        s
    }

    pub fn case_dir(&self, out: &Path, c: &Case) -> PathBuf {
        out.join("cases").join(format!("p{:05.1}_s{}", c.p_percent, c.seed))
    }

    /// Write sweep.toml, or check that an existing one describes this same sweep.
    pub fn claim(&self, out: &Path) -> Result<()> {
        let path = out.join("sweep.toml");
        let text = toml::to_string_pretty(self).expect("spec serialises");
        if path.exists() {
            let old = std::fs::read_to_string(&path).map_err(|e| BimixError::io(&path, e))?;
            let old: SweepSpec = toml::from_str(&old)
                .map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
            if old == *self {
                return Ok(());
            }
            // More seeds on the same scene and P list: the finished cases (named by P and seed)
            // stay valid, so the sweep grows in place (a 1-seed table run becomes a 3-seed one).
            if old.seeds < self.seeds && (SweepSpec { seeds: self.seeds, ..old.clone() }) == *self {
                return write_atomic(&path, text.as_bytes());
            }
            let what = if old.scene != self.scene {
                "scene".to_string()
            } else if old.p_percent != self.p_percent {
                "P list".to_string()
            } else {
                format!("seeds: {} there, {} asked; a sweep grows its seeds in place but does not shrink", old.seeds, self.seeds)
            };
            return Err(BimixError::Input {
                what: path.display().to_string(),
                detail: format!("this folder holds a different sweep ({what} differs); use another --out"),
            });
        }
        write_atomic(&path, text.as_bytes())
    }

    pub fn load(out: &Path) -> Result<Self> {
        let path = out.join("sweep.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| BimixError::io(&path, e))?;
        toml::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })
    }

    /// The finished summary of a case, if its folder holds one made from the same scene.
    pub fn finished(&self, out: &Path, c: &Case) -> Result<Option<Summary>> {
        let dir = self.case_dir(out, c);
        let (sum, scene) = (dir.join("summary.json"), dir.join("scene.toml"));
        if !sum.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&scene).map_err(|e| BimixError::io(&scene, e))?;
        if Scene::from_toml(&text)? != self.case_scene(c) {
            return Err(BimixError::Input {
                what: dir.display().to_string(),
                detail: "holds a case made from a different scene; remove it or use another --out".into(),
            });
        }
        read_summary(&sum).map(Some)
    }

    /// Run one case (or reuse it when finished).
    pub fn run_case(&self, out: &Path, c: &Case, threads: usize) -> Result<Summary> {
        self.run_case_with(out, c, threads, &Silent)
    }

    /// `run_case` with a monitor (progress, and cancellation from the Python module).
    pub fn run_case_with(&self, out: &Path, c: &Case, threads: usize, monitor: &dyn Monitor) -> Result<Summary> {
        if let Some(s) = self.finished(out, c)? {
            return Ok(s);
        }
        // One process per case: another sweep on the same folder waits for this one (lock.rs).
        let _lock = loop {
            match lock::take(&self.case_dir(out, c))? {
                lock::Taken::Mine(l) => break l,
                lock::Taken::WaitedFor { .. } => {
                    if let Some(s) = self.finished(out, c)? {
                        return Ok(s);
                    }
                }
            }
        };
        // Finished by another process between the first look and the lock.
        if let Some(s) = self.finished(out, c)? {
            return Ok(s);
        }
        // threads <= 1: run on the caller's pool (a sweep's workers), not a nested one.
        let scene = self.case_scene(c);
        let p = if threads <= 1 { prepare_on_current_pool(&scene, monitor) } else { prepare(&scene, threads, monitor) }
            .map_err(|e| match e {
                // An interruption is the caller's, not the case's: keep it recognisable.
                BimixError::Interrupted { .. } => e,
                e => BimixError::Input { what: format!("case {} (P = {}%, seed {})", c.index, c.p_percent, c.seed), detail: e.to_string() },
            })?;
        write_prepared(&self.case_dir(out, c), &p)?;
        Ok(p.summary)
    }

    /// Run every unfinished case, `jobs` at a time (each on `threads` threads), then collect.
    /// Results do not depend on jobs or threads (the engine is deterministic).
    pub fn run(&self, out: &Path, jobs: usize, threads: usize, label: &str) -> Result<Vec<Summary>> {
        self.run_with(out, jobs, threads, label, &Silent)
    }

    /// `run` with a monitor for cancellation: finished cases stay on disk, so a rerun resumes.
    pub fn run_with(&self, out: &Path, jobs: usize, threads: usize, label: &str, monitor: &dyn Monitor) -> Result<Vec<Summary>> {
        Ok(run_sweeps(&[(self, out)], jobs, threads, label, monitor)?.remove(0))
    }
}

/// Run several sweeps as one queue: every unfinished case of every sweep, `jobs` at a time, the
/// most expensive first ([`Scene::estimated_cost`]), so that a table's slow mixtures start at
/// once and the cheap ones fill the cores at the end. Returns each sweep's summaries in its own
/// case order and writes its curves; the results do not depend on the schedule.
pub fn run_sweeps(sweeps: &[(&SweepSpec, &Path)], jobs: usize, threads: usize, label: &str, monitor: &dyn Monitor) -> Result<Vec<Vec<Summary>>> {
    let outcome = run_sweeps_keeping(sweeps, jobs, threads, label, monitor)?;
    match outcome.stopped.into_iter().next() {
        Some(first) => Err(first.error),
        None => Ok(outcome.summaries),
    }
}

/// A case of a queue of sweeps that stopped (the guard, a method's failure): which, and why.
#[derive(Debug)]
pub struct Stopped {
    pub sweep: usize,
    pub case: Case,
    pub error: BimixError,
}

impl Stopped {
    /// "FOLDER: P 90 % seed 3: unstable run ...", for the page that names what did not finish.
    pub fn line(&self, sweeps: &[(&SweepSpec, &Path)]) -> String {
        format!("{}: P {} % seed {}: {}", sweeps[self.sweep].1.display(), self.case.p_percent, self.case.seed, self.error)
    }
}

/// What a queue of sweeps left: each sweep's finished summaries and the cases that stopped.
pub struct SweepsOutcome {
    pub summaries: Vec<Vec<Summary>>,
    pub stopped: Vec<Stopped>,
}

/// [`run_sweeps`] that keeps going past a case that stops: every other case runs and is kept,
/// and the stopped ones come back named, so that a table or a study can be judged from what
/// finished and say what did not (the paper's soft stiffness at 2D alpha 9.5, P 90 % passes the
/// overlap guard on some seeds). An interruption (Ctrl-C) is still an error.
pub fn run_sweeps_keeping(sweeps: &[(&SweepSpec, &Path)], jobs: usize, threads: usize, label: &str, monitor: &dyn Monitor) -> Result<SweepsOutcome> {
    // (sweep, case, already finished): each case folder is read once here, once more when it runs.
    let mut tasks: Vec<(usize, Case, bool)> = vec![];
    for (k, (spec, out)) in sweeps.iter().enumerate() {
        spec.claim(out)?;
        tasks.extend(spec.cases().into_iter().map(|c| {
            let done = spec.finished(out, &c).ok().flatten().is_some();
            (k, c, done)
        }));
    }
    let n_done = tasks.iter().filter(|t| t.2).count();
    if n_done > 0 {
        let folders: Vec<String> = sweeps.iter().map(|(_, o)| o.display().to_string()).collect();
        eprintln!("{label}: reusing {n_done} of {} cases already finished in {}", tasks.len(), folders.join(", "));
    }
    let cost: Vec<f64> = tasks.iter().map(|(k, c, done)| if *done { 0.0 } else { sweeps[*k].0.case_scene(c).estimated_cost() }).collect();
    let order = crate::protocol::longest_first(&cost);
    let bar = ProgressBar::new(tasks.len() as u64);
    bar.set_style(ProgressStyle::with_template("{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} cases (eta {eta}) {msg}").unwrap());
    bar.set_prefix(label.to_string());
    bar.set_position(n_done as u64);
    let (plain, started) = (!std::io::IsTerminal::is_terminal(&std::io::stderr()), std::time::Instant::now());
    // The count a case's line shows is taken when that case finishes (one atomic step): reading the
    // bar's position afterwards gave two parallel cases the same "2/2".
    let finished_so_far = std::sync::atomic::AtomicUsize::new(n_done);
    let results: Vec<Result<Summary>> = crate::protocol::run_queue(&tasks, &order, jobs, |(k, c, was_done)| {
        let (spec, out) = sweeps[*k];
        let r = if monitor.cancelled() {
            Err(BimixError::Interrupted { stage: format!("{label} case {}", c.index), step: 0 })
        } else {
            spec.run_case_with(out, c, threads, monitor)
        };
        if !*was_done {
            let position = finished_so_far.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            bar.inc(1);
            bar.set_message(format!("P {}% seed {}", c.p_percent, c.seed));
            // indicatif draws nothing where stderr is not a terminal (a job log, CI): a line a case.
            if plain {
                let how = if r.is_ok() { "done" } else { "stopped" };
                eprintln!("[{:.0} s] {label}: {}/{} cases, P {}% seed {} {how}", started.elapsed().as_secs_f64(), position, tasks.len(), c.p_percent, c.seed);
            }
        }
        r
    })?;
    bar.finish_and_clear();
    // An interruption reports the whole queue (what finished and is kept, what was stopped
    // while running and where), not whichever case comes first.
    let stopped = |r: &Result<Summary>| matches!(r, Err(BimixError::Interrupted { .. }));
    let failed = |r: &Result<Summary>| r.is_err() && !stopped(r);
    if results.iter().any(stopped) && !results.iter().any(failed) {
        let finished = results.iter().filter(|r| r.is_ok()).count();
        let running: Vec<(usize, &String, u64)> = tasks
            .iter()
            .zip(&results)
            .filter_map(|((_, c, _), r)| match r {
                Err(BimixError::Interrupted { stage, step }) if *step > 0 => Some((c.index, stage, *step)),
                _ => None,
            })
            .collect();
        let not_started = results.iter().filter(|r| stopped(r)).count() - running.len();
        let (case, stage, step) = running.iter().max_by_key(|r| r.2).map_or((0, String::from("-"), 0), |r| (r.0, r.1.clone(), r.2));
        let at = if running.is_empty() { String::new() } else { format!("; the furthest, case {case}, in its {stage} stage") };
        return Err(BimixError::Interrupted {
            stage: format!(
                "{label} ({finished} of {} cases finished and kept, a rerun resumes them; {} stopped while running, {not_started} not started{at})",
                tasks.len(),
                running.len()
            ),
            step,
        });
    }
    let mut per_sweep: Vec<Vec<Summary>> = sweeps.iter().map(|_| vec![]).collect();
    let mut stopped = vec![];
    for ((k, c, _), r) in tasks.into_iter().zip(results) {
        match r {
            Ok(s) => per_sweep[k].push(s),
            Err(error) => stopped.push(Stopped { sweep: k, case: c, error }),
        }
    }
    for ((_, out), summaries) in sweeps.iter().zip(&per_sweep) {
        curves::write_curves(out, summaries)?;
    }
    Ok(SweepsOutcome { summaries: per_sweep, stopped })
}
