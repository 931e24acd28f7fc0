//! A simulation is a readable sequence of engines run every step (as YADE's engine list):
//!
//! 1. neighbour update: rebuild the Verlet lists when the skin is used up;
//! 2. the pass: each particle's contact forces (particles and walls, the stage's contact law),
//!    gravity, local damping and leapfrog, into the next state (`engine::pass`);
//! 3. wall totals from the particle-wall forces;
//! 4. wall motion: servo velocity, then displacement;
//! 5. stability guard.
//!
//! The contact law is chosen per stage from the friction table: frictionless stages run
//! [`NormalOnly`] (no tangential springs, no spins), frictional ones [`LinearCoulomb`].

use crate::dim::{Dim, Linear};
use crate::engine::forces::{pair_contact, wall_contact, OverlapPeak};
use crate::engine::guard::Guard;
use crate::engine::integrate::{ordered_sum, MotionStats};
use crate::engine::neighbour::NeighbourList;
use crate::engine::pass::{self, ContactOutputs, NextState, PassSettings};
use crate::engine::state::Particles;
use crate::engine::timestep::critical_timestep;
use crate::engine::walls::{Servo, ServoWatch, Wall};
use crate::error::{BimixError, Result};
use crate::model::{ContactLaw, ContactModel, ContactType, LinearCoulomb, NormalOnly};

#[derive(Clone)]
pub struct Simulation<D: Dim> {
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
    pub neighbours: NeighbourList<D>,
    next: NextState<D>,
    outputs: ContactOutputs<D>,
    unbalanced: Vec<f64>,
    last_motion: MotionStats,
    /// Largest overlap / smaller radius seen at any step since it was last reset (walls
    /// included): how far from rigid a stage went, e.g. at the impacts of the deposition.
    pub overlap_high_water: f64,
    /// Evaluate frictionless contacts in lanes (`engine::batch`; same bits as the scalar path).
    pub lanes: bool,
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
            next: NextState::default(),
            outputs: ContactOutputs::default(),
            unbalanced: vec![],
            last_motion: MotionStats::default(),
            overlap_high_water: 0.0,
            lanes: true,
        }
    }

    /// Replace the neighbour grid by a single uniform one (for measurements only).
    pub fn use_uniform_grid(&mut self) {
        self.neighbours = NeighbourList::with_grid(&self.particles.radius, self.neighbours.skin, false);
    }

    pub fn critical_timestep(&self) -> f64 {
        critical_timestep(&self.particles, &self.model.stiffness, !self.walls.is_empty())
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

    /// Whether the current friction table needs tangential springs and spins.
    pub fn tangential(&self) -> bool {
        !self.model.friction.is_frictionless()
    }

    /// Advance one step. With `measure`, per-particle unbalanced forces are kept for
    /// [`Simulation::unbalanced_ratio`].
    pub fn step(&mut self, measure: bool) -> Result<()> {
        if self.tangential() {
            self.step_with(&LinearCoulomb, measure)
        } else {
            self.step_with(&NormalOnly, measure)
        }
    }

    fn step_with<L: ContactLaw<D>>(&mut self, law: &L, measure: bool) -> Result<()> {
        debug_assert!(self.dt > 0.0, "set a timestep before stepping");
        // 1. neighbour update
        if L::TANGENTIAL {
            self.neighbours.ensure_history();
        }
        if self.neighbours.needs_rebuild(self.last_motion.max_disp, &self.walls) {
            self.neighbours.rebuild(&self.particles.pos, &self.particles.radius, &self.walls, L::TANGENTIAL);
            self.last_motion.max_disp = 0.0;
        }
        // 2. forces and motion, into the next state
        if !measure {
            self.unbalanced.clear();
        }
        let set = PassSettings { gravity: self.gravity, alpha: self.local_damping, dt: self.dt, advance: true, record: measure, lanes: self.lanes };
        let ub = if measure { Some(&mut self.unbalanced) } else { None };
        let r = pass::run(law, &self.particles, &mut self.neighbours, &self.walls, &self.model, &set, &mut self.next, &mut self.outputs, ub);
        let p = &mut self.particles;
        std::mem::swap(&mut p.pos, &mut self.next.pos);
        std::mem::swap(&mut p.vel, &mut self.next.vel);
        if L::TANGENTIAL {
            std::mem::swap(&mut p.spin, &mut self.next.spin);
        }
        // 3. wall totals
        self.wall_totals();
        // 4. walls: servo sets the velocity from this step's force, then every wall moves
        if let Some(servo) = self.servo {
            let w = &mut self.walls[servo.wall];
            let v = servo.normal_speed(w, self.dt);
            w.velocity = w.normal() * v;
            if let Some(n) = self.servo_watch.update(v, servo.v_max) {
                return Err(BimixError::Unstable {
                    step: self.step,
                    particle: None,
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
        self.last_motion = r.motion;
        self.overlap_high_water = self.overlap_high_water.max(r.pair_peak.ratio).max(r.wall_peak.ratio);
        // 5. guard
        self.guard.check_step(self.step, r.pair_peak, r.wall_peak, r.motion)
    }

    /// Each wall's total force and contact stiffness from this pass's particle-wall forces,
    /// summed in candidate order (deterministic).
    fn wall_totals(&mut self) {
        for w in self.walls.iter_mut() {
            w.force = D::Vec::ZERO;
            w.stiffness_sum = 0.0;
            w.contacts = 0;
        }
        let p = &self.particles;
        for (k, &(i, w)) in self.neighbours.wall_pairs.iter().enumerate() {
            let f = self.outputs.wall_force[k];
            if f != D::Vec::ZERO {
                let wall = &mut self.walls[w as usize];
                wall.force -= f;
                wall.stiffness_sum += self.model.stiffness.wall(p.radius[i as usize]).0;
                wall.contacts += 1;
            }
        }
    }

    /// Find contacts and compute their forces for the current positions without moving anything
    /// (to measure a state read from a file, e.g. a peer code's result).
    pub fn evaluate_forces(&mut self) {
        let tangential = self.tangential();
        self.neighbours.rebuild(&self.particles.pos, &self.particles.radius, &self.walls, tangential);
        self.last_motion.max_disp = 0.0;
        let set = PassSettings { gravity: self.gravity, alpha: self.local_damping, dt: self.dt, advance: false, record: true, lanes: self.lanes };
        let (p, nl, walls, model) = (&self.particles, &mut self.neighbours, &self.walls, &self.model);
        if tangential {
            pass::run(&LinearCoulomb, p, nl, walls, model, &set, &mut self.next, &mut self.outputs, None);
        } else {
            pass::run(&NormalOnly, p, nl, walls, model, &set, &mut self.next, &mut self.outputs, None);
        }
        self.wall_totals();
    }

    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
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
        // Pair forces in (i, j) order, then wall forces: the order of the per-pair slots of the
        // two-pass engine, so the ratio keeps its bits.
        let nl = &self.neighbours;
        let mags: Vec<f64> = nl
            .pairs()
            .map(|(_, _, e)| self.outputs.pair_force_mag.get(e).copied().unwrap_or(0.0))
            .chain(self.outputs.wall_force.iter().map(|f| f.norm()))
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
        let p = &self.particles;
        let mobile = (0..p.len()).filter(|&i| p.inv_mass[i] > 0.0).count();
        let floating = (0..p.len()).filter(|&i| p.inv_mass[i] > 0.0 && !self.outputs.touching.get(i).copied().unwrap_or(false)).count();
        if mobile == 0 {
            0.0
        } else {
            floating as f64 / mobile as f64
        }
    }

    pub fn max_speed(&self) -> f64 {
        self.last_motion.max_speed
    }

    /// Touching contacts (overlap > 0) with their forces at the current positions and
    /// velocities (the stored springs, rotated into the current tangent plane and capped, not
    /// incremented), particle pairs first in (i, j) order, then walls.
    pub fn contacts(&self) -> Vec<ContactRecord> {
        if self.tangential() {
            self.contacts_with(&LinearCoulomb)
        } else {
            self.contacts_with(&NormalOnly)
        }
    }

    fn contacts_with<L: ContactLaw<D>>(&self, law: &L) -> Vec<ContactRecord> {
        let p = &self.particles;
        let nl = &self.neighbours;
        let need_v = law.needs_velocity(self.model.viscous_ratio);
        let mut out = Vec::new();
        for (i, j, e) in nl.pairs() {
            let mut spring = nl.shear.get(e).copied().unwrap_or(D::Vec::ZERO);
            if let Some(c) = pair_contact(law, p, &self.model, need_v, i, j, &mut spring, 0.0) {
                let fn_ = -D::dot(c.force, c.n);
                let ft = (c.force + c.n * fn_).norm();
                out.push(ContactRecord { i, j, kind: ContactType::of(p.kind[i], p.kind[j]), overlap: c.overlap, fn_, ft });
            }
        }
        for (k, &(i, w)) in nl.wall_pairs.iter().enumerate() {
            let (i, w) = (i as usize, w as usize);
            let mut spring = nl.wall_shear.get(k).copied().unwrap_or(D::Vec::ZERO);
            if let Some(c) = wall_contact(law, p, &self.walls[w], &self.model, need_v, i, &mut spring, 0.0) {
                // c.n points into the wall; the record's normal force is the push on the particle.
                let fn_ = -D::dot(c.force, c.n);
                let ft = (c.force + c.n * fn_).norm();
                out.push(ContactRecord { i, j: w, kind: ContactType::PW, overlap: c.overlap, fn_, ft });
            }
        }
        out
    }

    /// Elastic energy stored in the normal springs (and shear springs, when present).
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for (i, j, k) in self.neighbours.pairs() {
            let overlap = p.radius[i] + p.radius[j] - (p.pos[j] - p.pos[i]).norm();
            if overlap > 0.0 {
                let (kn, ks) = self.model.stiffness.pair(p.radius[i], p.radius[j]);
                e += 0.5 * kn * overlap * overlap;
                if let Some(s) = self.neighbours.shear.get(k) {
                    e += 0.5 * s.norm_sq() / ks;
                }
            }
        }
        for &(i, w) in &self.neighbours.wall_pairs {
            if let Some((_, overlap, _)) = self.walls[w as usize].touch(p.pos[i as usize], p.radius[i as usize]) {
                let (kn, _) = self.model.stiffness.wall(p.radius[i as usize]);
                e += 0.5 * kn * overlap * overlap;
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
        for (i, j, _) in self.neighbours.pairs() {
            let ov = p.radius[i] + p.radius[j] - (p.pos[j] - p.pos[i]).norm();
            let ratio = ov / p.radius[i].min(p.radius[j]);
            if ratio > peak.ratio {
                peak = OverlapPeak { ratio, i, j };
            }
        }
        peak
    }
}
