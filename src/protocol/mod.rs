//! The protocol: the paper's stages as functions over a simulation.
//!
//! prepare = build (random cloud above the box) -> deposit (frictionless fall under gravity)
//! -> compress (servo on the top wall to the target stress, then equilibrium) -> measure.

pub mod build;
pub mod compress;
pub mod deposit;
pub mod load;
pub mod prepare;
pub mod shear;

use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::{BimixError, Result};
use serde::Serialize;

/// FIRE's constants for a stage's `settle_method` (None: local damping alone).
pub fn fire_params(method: crate::scene::SettleMethod) -> Option<crate::engine::FireParams> {
    use crate::scene::SettleMethod;
    match method {
        SettleMethod::Damped => None,
        SettleMethod::Fire | SettleMethod::FireDamped => Some(crate::engine::FireParams { damped: method == SettleMethod::FireDamped, ..Default::default() }),
    }
}

/// The most threads (or jobs) any command takes.
pub const MAX_THREADS: usize = 1024;

/// A rayon pool of `threads` workers (0 = one per core); `field` names the option in errors.
pub fn thread_pool(threads: usize, field: &str) -> Result<rayon::ThreadPool> {
    if threads > MAX_THREADS {
        return Err(BimixError::invalid(field, threads, &format!("at most {MAX_THREADS} (0 = one per core)")));
    }
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| BimixError::invalid(field, threads, &e.to_string()))
}

/// Run independent `tasks` (cases, tests, peer runs) `jobs` at a time, one task per worker, with
/// a progress bar drawn from `template` (indicatif); results come back in the order of `tasks`.
pub fn run_jobs<T: Sync, R: Send>(tasks: &[T], jobs: usize, template: &str, f: impl Fn(&T) -> R + Sync) -> Result<Vec<R>> {
    let order: Vec<usize> = (0..tasks.len()).collect();
    run_jobs_in_order(tasks, &order, jobs, template, f)
}

/// [`run_jobs`], the tasks started in `order` ([`run_queue`]).
pub fn run_jobs_in_order<T: Sync, R: Send>(tasks: &[T], order: &[usize], jobs: usize, template: &str, f: impl Fn(&T) -> R + Sync) -> Result<Vec<R>> {
    #[cfg(feature = "harness")]
    let bar = {
        let bar = indicatif::ProgressBar::new(tasks.len() as u64);
        bar.set_style(indicatif::ProgressStyle::with_template(template).expect("a valid progress template"));
        bar
    };
    #[cfg(not(feature = "harness"))]
    let _ = template;
    // indicatif draws nothing where stderr is not a terminal (a job log, CI), and a library
    // build has no bar: a line a task.
    let plain = !cfg!(feature = "harness") || !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    // Each line's count is taken in one atomic step as its task ends (the bar's position, read
    // afterwards, gave two tasks ending together the same count).
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let out = run_queue(tasks, order, jobs, |t| {
        let r = f(t);
        let position = finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        #[cfg(feature = "harness")]
        bar.inc(1);
        if plain {
            eprintln!("[{:.0} s] {}/{} done", started.elapsed().as_secs_f64(), position, tasks.len());
        }
        r
    })?;
    #[cfg(feature = "harness")]
    bar.finish_and_clear();
    Ok(out)
}

/// The indices of `costs`, largest first (ties in their given order): a queue order for
/// [`run_queue`].
pub fn longest_first(costs: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]));
    order
}

/// Run `tasks` on `jobs` workers that each take the next task in `order` when they are free
/// (a list sorted longest first keeps both cores busy to the end: a long case started last
/// would leave one core idle for its whole length). Results come back in the order of `tasks`,
/// whatever the schedule; each task's own result does not depend on it.
pub fn run_queue<T: Sync, R: Send>(tasks: &[T], order: &[usize], jobs: usize, f: impl Fn(&T) -> R + Sync) -> Result<Vec<R>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    assert!(order.len() == tasks.len() && order.iter().all(|&i| i < tasks.len()), "order is a permutation of the tasks");
    let jobs = jobs.max(1);
    let pool = thread_pool(jobs, "--jobs")?;
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<R>>> = Mutex::new((0..tasks.len()).map(|_| None).collect());
    pool.scope(|scope| {
        for _ in 0..jobs.min(tasks.len()) {
            scope.spawn(|_| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = order.get(k) else { break };
                let r = f(&tasks[i]);
                slots.lock().expect("no worker panicked holding the results")[i] = Some(r);
            });
        }
    });
    Ok(slots.into_inner().expect("no worker panicked").into_iter().map(|r| r.expect("every task ran")).collect())
}

/// Where long runs report progress (a terminal bar in the CLI, nothing in tests).
pub trait Monitor: Sync {
    fn stage(&self, _name: &str) {}
    fn tick(&self, _step: u64, _message: &str) {}
    /// Whether [`Monitor::probe`] is wanted (a probe costs a pass over the particles).
    fn wants_probes(&self) -> bool {
        false
    }
    /// What a stage's criteria saw at one check (`bimix prepare --trace` records these).
    fn probe(&self, _probe: &Probe) {}
    /// A stage has ended at its criteria: what it cost (`bimix bench --protocol` keeps these).
    fn finished(&self, _cost: &StageCost) {}
    /// Polled at every convergence check: true stops the stage with `BimixError::Interrupted`.
    /// By default, whether the process was asked to stop ([`request_stop`], Ctrl-C on the CLI).
    fn cancelled(&self) -> bool {
        stop_requested()
    }
}

static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Ask every running stage to stop at its next check (the CLI's Ctrl-C handler calls this).
pub fn request_stop() {
    STOP.store(true, std::sync::atomic::Ordering::SeqCst);
}

pub fn stop_requested() -> bool {
    STOP.load(std::sync::atomic::Ordering::SeqCst)
}

pub struct Silent;
impl Monitor for Silent {}

pub use crate::record::{Probe, StageCost};

/// A monitor that keeps every probe (and passes everything on to `inner`).
pub struct Trace<'a> {
    pub inner: &'a dyn Monitor,
    pub rows: std::sync::Mutex<Vec<Probe>>,
}

impl<'a> Trace<'a> {
    pub fn new(inner: &'a dyn Monitor) -> Self {
        Trace { inner, rows: std::sync::Mutex::new(vec![]) }
    }
    pub fn take(&self) -> Vec<Probe> {
        std::mem::take(&mut self.rows.lock().expect("trace lock"))
    }
}

impl Monitor for Trace<'_> {
    fn stage(&self, name: &str) {
        self.inner.stage(name)
    }
    fn tick(&self, step: u64, message: &str) {
        self.inner.tick(step, message)
    }
    fn wants_probes(&self) -> bool {
        true
    }
    fn probe(&self, p: &Probe) {
        self.rows.lock().expect("trace lock").push(p.clone());
        self.inner.probe(p)
    }
    fn finished(&self, cost: &StageCost) {
        self.inner.finished(cost)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StageReport {
    pub name: String,
    pub steps: u64,
    pub unbalanced_ratio: f64,
    pub stress_pa: f64,
}

/// Step until `done` holds at a check (every `interval` steps), at most `max_steps`. `done`
/// returns (finished, progress message). Not finishing is an error naming the stage.
pub fn run_until<D: Dim>(
    sim: &mut Simulation<D>,
    name: &str,
    max_steps: u64,
    interval: u64,
    monitor: &dyn Monitor,
    mut done: impl FnMut(&Simulation<D>) -> (bool, String),
    advice: &str,
) -> Result<u64> {
    monitor.stage(name);
    let start = sim.step;
    let mut last = String::new();
    // An instability says in which stage, and where in it, it happened.
    let in_stage = |e: BimixError, sim: &Simulation<D>| match e {
        BimixError::Unstable { step, particle, cause, what, advice } => {
            BimixError::Unstable { step, particle, cause, what: format!("in the {name} stage (its step {}): {what}", sim.step - start), advice }
        }
        e => e,
    };
    let (t0, times0) = (std::time::Instant::now(), sim.timing);
    let mut checks_s = 0.0;
    // The pool's threads stay awake from step to step (they park when a check takes long).
    let awake = crate::engine::KeepAwake::start();
    while sim.step - start < max_steps {
        for _ in 1..interval {
            awake.touch();
            sim.step(false).map_err(|e| in_stage(e, sim))?;
        }
        awake.touch();
        sim.step(true).map_err(|e| in_stage(e, sim))?;
        let tc = std::time::Instant::now();
        let (ok, msg) = done(sim);
        checks_s += tc.elapsed().as_secs_f64();
        monitor.tick(sim.step - start, &msg);
        if monitor.wants_probes() {
            monitor.probe(&Probe::of(sim, name, sim.step - start));
        }
        if monitor.cancelled() {
            return Err(BimixError::Interrupted { stage: name.into(), step: sim.step });
        }
        if ok {
            let times = sim.timing.zip(times0).map(|(now, then)| now.since(&then));
            let (particles, steps, wall_s) = (sim.particles.len(), sim.step - start, t0.elapsed().as_secs_f64());
            monitor.finished(&StageCost { stage: name.into(), particles, steps, wall_s, checks_s, times });
            return Ok(steps);
        }
        last = msg;
    }
    Err(BimixError::NotConverged { stage: name.into(), steps: max_steps, detail: last, advice: advice.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_queue_starts_its_tasks_in_the_order_given_and_returns_them_in_task_order() {
        let costs = [1.0, 5.0, 3.0, 5.0, 0.0];
        let order = longest_first(&costs);
        assert_eq!(order, [1, 3, 2, 0, 4], "largest first, ties in their given order");
        // One worker: the start order is observable; the results still come back by task.
        let started = std::sync::Mutex::new(vec![]);
        let out = run_queue(&costs, &order, 1, |c| {
            started.lock().unwrap().push(*c);
            2.0 * c
        })
        .unwrap();
        assert_eq!(*started.lock().unwrap(), [5.0, 5.0, 3.0, 1.0, 0.0]);
        assert_eq!(out, [2.0, 10.0, 6.0, 10.0, 0.0]);
        // Two workers and more workers than tasks: the same results.
        assert_eq!(run_queue(&costs, &order, 2, |c| 2.0 * c).unwrap(), out);
        assert_eq!(run_queue(&costs, &order, 8, |c| 2.0 * c).unwrap(), out);
    }

    #[test]
    fn the_estimated_cost_ranks_a_table_s_slow_mixtures_first() {
        use crate::scene::Scene;
        let cost = |a: f64, p: f64| Scene::default_for(2, a, p).estimated_cost();
        // alpha 9.5 at small P (thousands of small disks at gravity x1) above alpha 1 (gravity x56).
        assert!(cost(9.5, 10.0) > cost(9.5, 90.0));
        assert!(cost(9.5, 10.0) > cost(1.0, 50.0));
        assert!(cost(9.5, 10.0).is_finite() && cost(1.0, 50.0) > 0.0);
    }
}
