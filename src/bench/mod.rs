//! Throughput measurement on settled packings (`bimix bench`, `benches/engine.rs`).
//!
//! A settled packing is made by the real protocol (default tolerances: at equilibrium under the
//! servo); the clock then runs a fixed number of steps on it. `bimix bench --from DIR` times a
//! `prepare` output instead, which skips the settling. `race` runs the same settled scenes in
//! YADE and LIGGGHTS (`bimix bench --vs`); `scaling` measures cost per particle-step against N
//! and alpha.

pub mod host;
pub mod processes;
pub mod protocol;
pub mod race;
pub mod scaling;

use crate::dim::{Dim, Linear};
use crate::engine::Simulation;
use crate::error::{BimixError, Result};
use crate::protocol::{build::build, compress::compress, deposit::deposit, Silent};
use crate::scene::{CountRule, Scene};
use serde::Serialize;
use std::time::Instant;

/// A scene of about `n` particles (P = 50 %, fill rule) in a box sized to hold them. The
/// arguments are the CLI's `--dim`, `--alpha` and `--n`, and errors name those flags.
pub fn bench_scene(dim: u32, alpha: f64, n: usize) -> Result<Scene> {
    if dim != 2 && dim != 3 {
        return Err(BimixError::invalid("--dim", dim, "must be 2 or 3"));
    }
    if !(alpha.is_finite() && (1.0..=20.0).contains(&alpha)) {
        return Err(BimixError::invalid("--alpha", alpha, "the size ratio must lie in [1, 20]"));
    }
    if !(10..=crate::scene::MAX_PARTICLES).contains(&n) {
        return Err(BimixError::invalid("--n", n, &format!("the particle count must lie in [10, {:.0e}]", crate::scene::MAX_PARTICLES as f64)));
    }
    let mut s = Scene::default_for(dim, alpha, 50.0);
    s.mixture.count_rule = CountRule::Fill;
    s.mixture.n_total = n;
    // Box side so that n particles fill it at the fill fraction: solve with a probe plan.
    let mut probe = s.clone();
    probe.mixture.n_total = 0;
    let probe = probe.mixture_plan()?;
    let n0 = (probe.n_small + probe.n_large) as f64;
    let b = s.box_.width.value() * (n as f64 / n0).powf(1.0 / dim as f64);
    s.box_.width = crate::scene::units::Quantity::new((b * 1e3 * 10.0).round() / 10.0, "mm");
    s.validate()?;
    Ok(s)
}

pub fn settled<D: Dim>(s: &Scene) -> Result<Simulation<D>> {
    let mut sim = build::<D>(s)?;
    deposit(&mut sim, s, &Silent)?;
    compress(&mut sim, s, &Silent)?;
    Ok(sim)
}

#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct Rate {
    pub threads: usize,
    pub particles: usize,
    pub steps: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    /// Neighbour-list rebuilds during the timed steps.
    pub rebuilds: u64,
    /// Wall time of one neighbour-list rebuild of the final state, ms.
    pub rebuild_ms: f64,
    pub candidate_pairs: usize,
    /// Largest particle displacement over the timed steps, m (a settled packing barely moves).
    pub max_displacement_m: f64,
    /// Heap bytes of the simulation (state, lists, buffers) per particle after the run.
    pub bytes_per_particle: f64,
    /// The timed window, seconds since the Unix epoch (wall clock, so that windows of separate
    /// processes can be compared: [`processes`]). 0 in rows written before it existed.
    #[serde(default)]
    pub started_unix_s: f64,
    #[serde(default)]
    pub ended_unix_s: f64,
}

impl Rate {
    /// Heap bytes of the whole simulation after the run (the working set the host's memory
    /// sweep is sized to, [`host::sweep_rate`]).
    pub fn heap_bytes(&self) -> usize {
        (self.bytes_per_particle * self.particles as f64).round() as usize
    }
}

/// Run `steps` steps of a copy of `sim` on `threads` threads; returns the rate and the final
/// positions (to check that thread counts agree bit for bit).
pub fn rate<D: Dim>(sim: &Simulation<D>, steps: u64, threads: usize) -> Result<(Rate, Vec<f64>)>
where
    Simulation<D>: Clone,
{
    rate_from(sim, steps, threads, None)
}

/// Seconds since the Unix epoch (0 before it): the wall clock that separate processes share.
pub fn unix_seconds(t: std::time::SystemTime) -> f64 {
    t.duration_since(std::time::UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// [`rate`], with the timed steps held back (after the warm-up) until the wall clock reads
/// `start_at`, if it has not yet: how separate processes start their timed windows together.
pub fn rate_from<D: Dim>(sim: &Simulation<D>, steps: u64, threads: usize, start_at: Option<std::time::SystemTime>) -> Result<(Rate, Vec<f64>)>
where
    Simulation<D>: Clone,
{
    let pool = crate::protocol::thread_pool(threads, "--threads")?;
    let mut s = sim.clone();
    pool.install(|| crate::engine::awake::on_own_pool(|| -> Result<_> {
        s.run(10)?; // warm caches and lists
        let start = s.particles.pos.clone();
        let rebuilds_before = s.neighbours().rebuilds();
        if let Some(wait) = start_at.and_then(|at| at.duration_since(std::time::SystemTime::now()).ok()) {
            std::thread::sleep(wait);
        }
        let started = std::time::SystemTime::now();
        let t = Instant::now();
        s.run(steps)?;
        let secs = t.elapsed().as_secs_f64();
        let ended = std::time::SystemTime::now();
        let max_displacement_m = start.iter().zip(&s.particles.pos).map(|(a, b)| (*b - *a).norm()).fold(0.0, f64::max);
        let n = s.particles.len();
        let rebuilds = s.neighbours().rebuilds() - rebuilds_before;
        // The neighbour search alone: 20 forced rebuilds of the final state.
        let tr = Instant::now();
        for _ in 0..20 {
            s.rebuild_neighbours();
        }
        let rebuild_ms = tr.elapsed().as_secs_f64() * 1e3 / 20.0;
        let flat = s.particles.pos.iter().flat_map(|x| (0..D::D).map(move |k| x.comp(k))).collect();
        Ok((
            Rate {
                threads,
                particles: n,
                steps,
                wall_seconds: secs,
                particle_steps_per_second: n as f64 * steps as f64 / secs,
                rebuilds,
                rebuild_ms,
                candidate_pairs: s.neighbours().pairs().len(),
                max_displacement_m,
                bytes_per_particle: s.heap_bytes() as f64 / n as f64,
                started_unix_s: unix_seconds(started),
                ended_unix_s: unix_seconds(ended),
            },
            flat,
        ))
    }))
}
