//! A simulation is a readable sequence of engines run every step (as YADE's engine list):
//!
//! 1. neighbour update: rebuild the Verlet lists when the skin is used up;
//! 2. particle contact forces, with the stage's contact law;
//! 3. wall contact forces, wall totals;
//! 4. law of motion: gather, gravity, local damping (or FIRE's mixing), leapfrog;
//! 5. wall motion: servo velocity, then displacement;
//! 6. stability guard.
//!
//! The contact law is the scene's (`material.law`), in its normal-only form (no tangential springs,
//! no spins) when the stage's friction table is zero ([`crate::with_law!`]).

use crate::dim::{Dim, Linear};
use crate::engine::forces::{pair_forces, wall_forces, Slots};
use crate::engine::fire::{Fire, FireParams};
use crate::engine::frictionless::OverlapPeak;
use crate::engine::guard::Guard;
use crate::engine::integrate::{advance, ordered_sum, MotionStats, Step};
use crate::engine::neighbour::{NeighbourList, SECOND};
use crate::engine::state::Particles;
use crate::engine::timestep::critical_timestep;
use crate::engine::timing::StepTimes;
use crate::engine::walls::{Servo, ServoWatch, Wall};
use crate::error::{BimixError, Result};
use crate::model::{ContactLaw, ContactModel, ContactType, WALL_RADIUS};

#[derive(Clone)]
pub struct Simulation<D: Dim> {
    /// The user's to read and edit (a test moves or fixes particles): no pass trusts its lengths;
    /// the force and motion passes check them against the lists before their unchecked loops.
    pub particles: Particles<D>,
    pub walls: Vec<Wall<D>>,
    pub model: ContactModel,
    pub gravity: D::Vec,
    /// PFC local damping coefficient.
    pub local_damping: f64,
    pub dt: f64,
    pub step: u64,
    pub servo: Option<Servo>,
    servo_watch: ServoWatch,
    pub guard: Guard,
    /// Private: the force and motion passes trust its indices ([`NeighbourList`]); read it
    /// through [`Simulation::neighbours`].
    neighbours: NeighbourList<D>,
    slots: Slots<D>,
    unbalanced: Vec<f64>,
    last_motion: MotionStats,
    /// Largest overlap / smaller radius seen at any step since it was last reset (walls
    /// included): how far from rigid a stage went, e.g. at the impacts of the deposition.
    pub overlap_high_water: f64,
    /// Where the steps' time goes, accumulated when set (benchmarks); None: the clock is not read.
    pub timing: Option<StepTimes>,
    /// FIRE in place of local damping while set ([`Simulation::start_fire`]); it owns the step.
    fire: Option<Fire>,
}

/// One contact, as measured (overlap > 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactRecord {
    pub i: usize,
    /// The other particle, or the wall index for `PW`.
    pub j: usize,
    pub kind: ContactType,
    pub overlap: f64,
    pub fn_: f64,
    pub ft: f64,
}

impl<D: Dim> Simulation<D> {
    pub fn new(particles: Particles<D>, walls: Vec<Wall<D>>, model: ContactModel, skin: f64) -> Self {
        let neighbours = NeighbourList::new(&particles.radius, skin);
        Simulation {
            particles,
            walls,
            model,
            gravity: D::Vec::ZERO,
            local_damping: 0.0,
            dt: 0.0,
            step: 0,
            servo: None,
            servo_watch: ServoWatch::default(),
            guard: Guard::default(),
            neighbours,
            slots: Slots::default(),
            unbalanced: vec![],
            last_motion: MotionStats::default(),
            overlap_high_water: 0.0,
            timing: None,
            fire: None,
        }
    }

    /// A new Verlet skin (m), the lists rebuilt at once for it: the lists built with the old skin
    /// would miss pairs the new one's rebuild trigger lets come into contact. Contact history is
    /// kept. A speed knob only: the lists hold every touching pair at any skin.
    pub fn set_skin(&mut self, skin: f64) {
        self.neighbours.skin = skin;
        self.rebuild_neighbours();
    }

    /// Run `f` under the Verlet skin `skin` (m; None: the current one), the skin before it back
    /// afterwards, whatever `f` returns: a stage's own skin (deposit, compression).
    pub fn with_skin<R>(&mut self, skin: Option<f64>, f: impl FnOnce(&mut Self) -> R) -> R {
        let before = self.neighbours.skin;
        if let Some(k) = skin {
            self.set_skin(k);
        }
        let out = f(self);
        if self.neighbours.skin != before {
            self.set_skin(before);
        }
        out
    }

    /// The Verlet lists as last rebuilt.
    pub fn neighbours(&self) -> &NeighbourList<D> {
        &self.neighbours
    }

    /// Rebuild the Verlet lists now for the current positions (contact history kept when the
    /// law has it), as a step does when the skin is used up.
    pub fn rebuild_neighbours(&mut self) {
        let tangential = self.tangential();
        self.neighbours.rebuild(&self.particles.pos, &self.particles.radius, &self.walls, tangential);
        self.last_motion.max_disp = 0.0;
    }

    /// Replace the neighbour grid by a single uniform one (for measurements only).
    pub fn use_uniform_grid(&mut self) {
        self.neighbours = NeighbourList::with_grid(&self.particles.radius, self.neighbours.skin, false);
    }

    pub fn critical_timestep(&self) -> f64 {
        critical_timestep(&self.particles, &self.model.law, !self.walls.is_empty(), self.tangential(), self.guard.max_overlap_fraction)
    }

    /// Set dt = fraction x critical estimate, refusing fractions past the guard's limit.
    pub fn set_timestep_fraction(&mut self, fraction: f64) -> Result<()> {
        let crit = self.critical_timestep();
        let dt = fraction * crit;
        self.guard.check_timestep(dt, crit)?;
        self.dt = dt;
        Ok(())
    }

    /// Set dt directly, refusing one past the guard's limit.
    pub fn set_timestep(&mut self, dt: f64) -> Result<()> {
        self.guard.check_timestep(dt, self.critical_timestep())?;
        self.dt = dt;
        Ok(())
    }

    /// Relax with FIRE instead of local damping from the next step on, starting from rest at the
    /// current step (which FIRE never exceeds). Frictionless stages only: a step with tangential
    /// springs under FIRE is refused.
    pub fn start_fire(&mut self, params: FireParams) -> Result<()> {
        self.fire = Some(Fire::new(params, self.dt)?);
        Ok(())
    }

    /// Back to local damping at the step FIRE started from; FIRE's final state (its restarts).
    pub fn stop_fire(&mut self) -> Option<Fire> {
        let fire = self.fire.take()?;
        self.dt = fire.dt_max();
        Some(fire)
    }

    /// FIRE's state while it runs.
    pub fn fire(&self) -> Option<&Fire> {
        self.fire.as_ref()
    }

    /// Whether the current friction table needs tangential springs and spins.
    pub fn tangential(&self) -> bool {
        !self.model.friction.is_frictionless()
    }

    /// Advance one step. With `measure`, per-particle unbalanced forces are kept for
    /// [`Simulation::unbalanced_ratio`].
    pub fn step(&mut self, measure: bool) -> Result<()> {
        crate::with_law!(self.model.law, self.tangential(), |law| self.step_with(law, measure))
    }

    fn step_with<L: ContactLaw<D>>(&mut self, law: &L, measure: bool) -> Result<()> {
        debug_assert!(self.dt > 0.0, "set a timestep before stepping");
        if let Some(fire) = &self.fire {
            if L::TANGENTIAL {
                return Err(BimixError::invalid("friction", "non-zero", "FIRE relaxes frictionless stages only: stop it before a stage with friction"));
            }
            self.dt = fire.dt();
        }
        // 1. neighbour update
        let clock = self.timing.map(|_| std::time::Instant::now());
        if L::TANGENTIAL {
            self.neighbours.ensure_history();
        }
        let rebuilt = self.neighbours.needs_rebuild(self.last_motion.max_disp, &self.walls);
        if rebuilt {
            self.neighbours.rebuild(&self.particles.pos, &self.particles.radius, &self.walls, L::TANGENTIAL);
            self.last_motion.max_disp = 0.0;
        }
        let clock = match (&mut self.timing, clock) {
            (Some(t), Some(c)) => {
                t.steps += 1;
                t.rebuilds += rebuilt as u64;
                Some(StepTimes::lap(&mut t.rebuild_s, c))
            }
            _ => None,
        };
        let (peak, wpeak) = self.contact_forces(law);
        let clock = match (&mut self.timing, clock) {
            (Some(t), Some(c)) => Some(StepTimes::lap(&mut t.forces_s, c)),
            _ => None,
        };
        // 4. law of motion
        let s = Step {
            nl: &self.neighbours,
            slots: &self.slots,
            gravity: self.gravity,
            alpha: self.local_damping,
            dt: self.dt,
            rotations: L::TANGENTIAL,
            fire: self.fire.as_ref().map(Fire::mix),
        };
        if !measure {
            self.unbalanced.clear();
        }
        let ub = if measure { Some(&mut self.unbalanced) } else { None };
        let motion = advance(&mut self.particles, &s, ub);
        if let Some(fire) = &mut self.fire {
            fire.update(motion.fire);
        }
        // 5. walls: servo sets the velocity from this step's force, then every wall moves
        if let Some(servo) = self.servo {
            let w = &mut self.walls[servo.wall];
            let v = servo.normal_speed(w, self.dt);
            w.velocity = w.normal() * v;
            if let Some(n) = self.servo_watch.update(v, servo.v_max) {
                return Err(BimixError::Unstable {
                    step: self.step,
                    particle: None,
                    cause: crate::error::Instability::Servo,
                    what: format!(
                        "the servo oscillates: wall {} reversed at over a tenth of its top speed in {n} of the last {} \
                         steps (servo gain {})",
                        servo.wall,
                        ServoWatch::WINDOW,
                        servo.gain
                    ),
                    advice: "Lower compress.servo_gain (the stress error is multiplied by about 1 - gain each step; \
                             0.5 is the tested default) or compress.max_wall_speed"
                        .into(),
                });
            }
        }
        for w in &mut self.walls {
            w.origin += w.velocity * self.dt;
        }
        self.step += 1;
        self.last_motion = motion;
        self.overlap_high_water = self.overlap_high_water.max(peak.ratio).max(wpeak.ratio);
        // 6. guard
        let checked = self.guard.check_step(self.step, peak, wpeak, motion);
        if let (Some(t), Some(c)) = (&mut self.timing, clock) {
            StepTimes::lap(&mut t.motion_s, c);
        }
        checked
    }

    /// Engines 2 and 3: particle contacts, then wall contacts and the walls' totals, into the slots.
    fn contact_forces<L: ContactLaw<D>>(&mut self, law: &L) -> (OverlapPeak, OverlapPeak) {
        let nl = &mut self.neighbours;
        self.slots.fit(nl.pairs.len(), nl.wall_pairs.len(), L::TANGENTIAL);
        let (pair_slots, wall_slots) = self.slots.split_mut();
        let (pairs, wall_candidates) = nl.candidates();
        let (p, model, dt, walls) = (&self.particles, &self.model, self.dt, &mut self.walls);
        // Side by side: the wall pass (a few candidates per boundary particle) fills the second
        // core's idle time at the end of the pair pass instead of costing a fork-join of its own.
        // Disjoint slots and springs, so the same bits on any number of threads.
        rayon::join(|| pair_forces(law, p, pairs, model, dt, pair_slots), || wall_forces(law, p, wall_candidates, walls, model, dt, wall_slots))
    }

    /// Find contacts and compute their forces for the current positions without moving anything
    /// (to measure a state read from a file, e.g. a peer code's result).
    pub fn evaluate_forces(&mut self) {
        self.rebuild_neighbours();
        let tangential = self.tangential();
        crate::with_law!(self.model.law, tangential, |law| {
            self.contact_forces(law);
        })
    }

    /// `steps` steps, the pool's threads kept awake throughout ([`crate::engine::awake::KeepAwake`]).
    pub fn run(&mut self, steps: u64) -> Result<()> {
        let awake = crate::engine::awake::KeepAwake::start();
        for _ in 0..steps {
            awake.touch();
            self.step(false)?;
        }
        Ok(())
    }

    /// PFC's mean unbalanced force ratio: mean |resultant| over mobile particles divided by the
    /// mean contact force over touching contacts (particle and wall). Needs a step taken with
    /// `measure = true`; returns infinity when nothing touches.
    pub fn unbalanced_ratio(&self) -> f64 {
        if self.unbalanced.len() != self.particles.len() {
            return f64::INFINITY;
        }
        let mobile = self.particles.inv_mass.iter().filter(|&&m| m > 0.0).count().max(1);
        let mean_ub = ordered_sum(&self.unbalanced) / mobile as f64;
        let mags: Vec<f64> = self
            .slots
            .f
            .iter()
            .map(|f| f.norm())
            .filter(|&m| m > 0.0)
            .collect();
        if mags.is_empty() {
            return f64::INFINITY;
        }
        let mean_c = ordered_sum(&mags) / mags.len() as f64;
        mean_ub / mean_c
    }

    /// Fraction of mobile particles touching nothing (in free flight): a deposit has settled only
    /// when this is (near) zero, since at rest under gravity every particle rests on something.
    pub fn floating_fraction(&self) -> f64 {
        let nl = &self.neighbours;
        let p = &self.particles;
        let mut mobile = 0usize;
        let mut floating = 0usize;
        for i in 0..p.len() {
            if p.inv_mass[i] == 0.0 {
                continue;
            }
            mobile += 1;
            let touching = nl.gather[nl.gather_start[i] as usize..nl.gather_start[i + 1] as usize]
                .iter()
                .any(|&e| self.slots.f.get((e & !SECOND) as usize).is_some_and(|f| *f != D::Vec::ZERO));
            if !touching {
                floating += 1;
            }
        }
        if mobile == 0 {
            0.0
        } else {
            floating as f64 / mobile as f64
        }
    }

    /// Heap bytes held by the state, the neighbour lists and the force slots (capacities).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let (v, w) = (size_of::<D::Vec>(), size_of::<D::Spin>());
        let p = &self.particles;
        let per = (p.pos.capacity() + p.vel.capacity()) * v
            + p.spin.capacity() * w
            + (p.radius.capacity() + p.mass.capacity() + p.inv_mass.capacity() + p.inv_inertia.capacity()) * 8
            + p.kind.capacity();
        let slots = self.slots.f.capacity() * v + self.slots.t.capacity() * 2 * w;
        per + slots + self.unbalanced.capacity() * 8 + self.neighbours.heap_bytes()
    }

    /// Height of the highest particle top (along the vertical axis, the last one).
    pub fn pile_top(&self) -> f64 {
        let p = &self.particles;
        let v = D::D - 1;
        (0..p.len()).map(|i| p.pos[i].comp(v) + p.radius[i]).fold(f64::NEG_INFINITY, f64::max)
    }

    pub fn max_speed(&self) -> f64 {
        self.last_motion.max_speed
    }

    /// Touching contacts (overlap > 0) with their forces, particle pairs first then walls.
    pub fn contacts(&self) -> Vec<ContactRecord> {
        let p = &self.particles;
        let mut out = Vec::new();
        for (k, &(i, j)) in self.neighbours.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let dx = p.pos[j] - p.pos[i];
            let d = dx.norm();
            let overlap = p.radius[i] + p.radius[j] - d;
            if overlap > 0.0 {
                let n = dx * (1.0 / d);
                let f = self.slots.pairs().get(k).copied().unwrap_or(D::Vec::ZERO);
                let fn_ = -D::dot(f, n);
                let ft = (f + n * fn_).norm();
                out.push(ContactRecord { i, j, kind: ContactType::of(p.kind[i], p.kind[j]), overlap, fn_, ft });
            }
        }
        for (k, &(i, w)) in self.neighbours.wall_pairs.iter().enumerate() {
            let (i, w) = (i as usize, w as usize);
            let wall = &self.walls[w];
            if let Some((n, overlap, _)) = wall.touch(p.pos[i], p.radius[i]) {
                let f = self.slots.walls().get(k).copied().unwrap_or(D::Vec::ZERO);
                let fn_ = D::dot(f, n);
                let ft = (f - n * fn_).norm();
                out.push(ContactRecord { i, j: w, kind: ContactType::PW, overlap, fn_, ft });
            }
        }
        out
    }

    /// Elastic energy stored in the normal springs (and shear springs, when present).
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for (k, &(i, j)) in self.neighbours.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let overlap = p.radius[i] + p.radius[j] - (p.pos[j] - p.pos[i]).norm();
            if overlap > 0.0 {
                let (ri, rj) = (p.radius[i], p.radius[j]);
                e += self.model.law.normal_energy(ri, rj, overlap);
                if let Some(s) = self.neighbours.shear.get(k) {
                    e += 0.5 * s.norm_sq() / self.model.law.stiffness(ri, rj, overlap).1;
                }
            }
        }
        for &(i, w) in &self.neighbours.wall_pairs {
            if let Some((_, overlap, _)) = self.walls[w as usize].touch(p.pos[i as usize], p.radius[i as usize]) {
                e += self.model.law.normal_energy(p.radius[i as usize], WALL_RADIUS, overlap);
            }
        }
        e
    }

    /// Gravitational potential energy relative to height 0 (along -gravity).
    pub fn potential_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len()).filter(|&i| p.inv_mass[i] > 0.0).map(|i| -p.mass[i] * D::dot(self.gravity, p.pos[i])).sum()
    }

    pub fn peak_overlap(&self) -> OverlapPeak {
        let p = &self.particles;
        let mut peak = OverlapPeak::default();
        for &(i, j) in &self.neighbours.pairs {
            let (i, j) = (i as usize, j as usize);
            let ov = p.radius[i] + p.radius[j] - (p.pos[j] - p.pos[i]).norm();
            let ratio = ov / p.radius[i].min(p.radius[j]);
            if ratio > peak.ratio {
                peak = OverlapPeak { ratio, i, j };
            }
        }
        peak
    }
}
