//! The protocol's own workload (`bimix bench --protocol`): a case prepared with the engine's clock
//! on, each stage's particle-steps per second and where its time went (neighbour rebuilds, force
//! passes, motion, convergence checks), beside the rate of the settled result on the same pool
//! (the `bench --from` rate at the same N). A stage well below the settled rate is where the
//! protocol, not the kernel, costs.

use crate::dim::Dim;
use crate::error::Result;
use crate::protocol::{build::build, compress::compress, deposit::deposit, Monitor, StageCost};
use crate::scene::Scene;
use serde::Serialize;
use std::sync::Mutex;

/// Keeps every stage's cost; passes progress on to `inner`.
struct Costs<'a> {
    inner: &'a dyn Monitor,
    rows: Mutex<Vec<StageCost>>,
}

impl Monitor for Costs<'_> {
    fn stage(&self, name: &str) {
        self.inner.stage(name)
    }
    fn tick(&self, step: u64, message: &str) {
        self.inner.tick(step, message)
    }
    fn finished(&self, cost: &StageCost) {
        self.rows.lock().expect("cost lock").push(cost.clone());
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct ProtocolBench {
    pub dim: u32,
    pub alpha: f64,
    pub p_percent: f64,
    pub box_mm: f64,
    pub particles: usize,
    pub threads: usize,
    pub stages: Vec<StageCost>,
    /// The settled result run on for `settled.steps` steps, walls fixed (as `bench --from`).
    pub settled: super::Rate,
}

impl ProtocolBench {
    /// Each stage's rate over the settled scene's.
    pub fn ratio(&self, stage: &StageCost) -> f64 {
        stage.particle_steps_per_second() / self.settled.particle_steps_per_second
    }

    pub fn markdown(&self) -> String {
        let mut s = format!(
            "{}D alpha {} P {} % B {} mm: {} particles, {} thread(s). Settled scene: {:.3e} particle-steps/s ({} steps).\n\n\
             | stage | steps | wall (s) | particle-steps/s | / settled | rebuilds | rebuild % | forces % | motion % | checks % |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
            self.dim, self.alpha, self.p_percent, self.box_mm, self.particles, self.threads, self.settled.particle_steps_per_second, self.settled.steps
        );
        for c in &self.stages {
            let pc = |x: f64| format!("{:.1}", 100.0 * x / c.wall_s);
            let t = c.times.unwrap_or_default();
            s += &format!(
                "| {} | {} | {:.2} | {:.3e} | {:.2} | {} | {} | {} | {} | {} |\n",
                c.stage,
                c.steps,
                c.wall_s,
                c.particle_steps_per_second(),
                self.ratio(c),
                t.rebuilds,
                pc(t.rebuild_s),
                pc(t.forces_s),
                pc(t.motion_s),
                pc(c.checks_s)
            );
        }
        s
    }
}

/// Prepare `scene` (deposit and compress) on `threads` threads with the clock on, then time the
/// settled result for `steps` steps on the same count.
pub fn protocol_bench(scene: &Scene, threads: usize, steps: u64, monitor: &dyn Monitor) -> Result<ProtocolBench> {
    scene.validate()?;
    crate::with_dim!(scene.dim, D => protocol_bench_in::<D>(scene, threads, steps, monitor))
}

fn protocol_bench_in<D: Dim>(s: &Scene, threads: usize, steps: u64, monitor: &dyn Monitor) -> Result<ProtocolBench>
where
    crate::engine::Simulation<D>: Clone,
{
    let costs = Costs { inner: monitor, rows: Mutex::new(vec![]) };
    let pool = crate::protocol::thread_pool(threads, "--threads")?;
    let sim = pool.install(|| {
        crate::engine::awake::on_own_pool(|| -> Result<_> {
            let mut sim = build::<D>(s)?;
            sim.timing = Some(Default::default());
            deposit(&mut sim, s, &costs)?;
            compress(&mut sim, s, &costs)?;
            sim.timing = None;
            Ok(sim)
        })
    })?;
    let (settled, _) = super::rate(&sim, steps, threads)?;
    Ok(ProtocolBench {
        dim: s.dim,
        alpha: s.mixture.alpha,
        p_percent: s.mixture.p_percent,
        box_mm: s.box_.width.value() * 1e3,
        particles: sim.particles.len(),
        threads,
        stages: costs.rows.into_inner().expect("cost lock"),
        settled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_stage_is_costed_and_its_parts_add_up_to_no_more_than_its_wall_time() {
        let mut s = Scene::default_for(2, 2.0, 50.0);
        s.box_.width = crate::scene::units::Quantity::new(24.0, "mm");
        s.deposit.settle_gravity_factor = crate::scene::GravityFactor::Auto;
        let b = protocol_bench(&s, 1, 200, &crate::protocol::Silent).unwrap();
        let names: Vec<&str> = b.stages.iter().map(|c| c.stage.as_str()).collect();
        assert_eq!(names.len(), 4, "{names:?}");
        assert!(names[0] == "deposit (fall)" && names[1].starts_with("deposit (settle at ") && names[3] == "compress", "{names:?}");
        // The same preparation as `prepare` (the clock does not change a bit of it).
        let p = crate::protocol::prepare::prepare(&s, 1, &crate::protocol::Silent).unwrap();
        assert_eq!(b.stages.iter().map(|c| c.steps).sum::<u64>(), p.summary.steps);
        // Outside the stages' steps `prepare` rebuilds five times in 2D: to the deposit's skin and
        // back, to the compression's and back (`Simulation::set_skin`), and for its final force
        // pass (frictionless).
        assert_eq!(b.stages.iter().map(|c| c.times.unwrap().rebuilds).sum::<u64>() + 5, p.summary.neighbour_rebuilds);
        for c in &b.stages {
            let t = c.times.unwrap();
            assert_eq!(t.steps, c.steps, "{}", c.stage);
            let parts = t.rebuild_s + t.forces_s + t.motion_s + c.checks_s;
            assert!(parts > 0.0 && parts <= c.wall_s * 1.0001, "{}: parts {parts} s of {} s", c.stage, c.wall_s);
            assert!(b.ratio(c).is_finite() && b.ratio(c) > 0.0);
        }
        assert_eq!(b.particles, p.summary.n_small + p.summary.n_large);
        assert!(b.markdown().lines().count() == 4 + b.stages.len(), "{}", b.markdown());
    }
}
