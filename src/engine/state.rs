//! Particle state, stored as structure-of-arrays for the hot loops.

use crate::dim::{Dim, Linear};
use crate::model::{Kind, MassConvention};

#[derive(Clone, Debug)]
pub struct Particles<D: Dim> {
    pub pos: Vec<D::Vec>,
    /// Translational velocity at the half step (leapfrog).
    pub vel: Vec<D::Vec>,
    /// Angular velocity at the half step; stays zero while no law produces torques.
    pub spin: Vec<D::Spin>,
    pub radius: Vec<f64>,
    /// Gravitational mass (the weight is `mass` x gravity).
    pub mass: Vec<f64>,
    /// Inverse inertial mass and rotational inertia: the true ones unless a stage scales the
    /// inertia ([`Particles::scale_inertia`], PFC's density scaling).
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    pub kind: Vec<Kind>,
    /// Inertial mass / gravitational mass (1 unless density scaling is on).
    pub inertia_scale: f64,
}

impl<D: Dim> Default for Particles<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: Dim> Particles<D> {
    pub fn new() -> Self {
        Particles {
            pos: vec![],
            vel: vec![],
            spin: vec![],
            radius: vec![],
            mass: vec![],
            inv_mass: vec![],
            inv_inertia: vec![],
            kind: vec![],
            inertia_scale: 1.0,
        }
    }
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn push(&mut self, kind: Kind, radius: f64, pos: D::Vec, density: f64, conv: MassConvention) {
        let (m, i) = conv.mass_inertia(density, radius);
        self.pos.push(pos);
        self.vel.push(D::Vec::ZERO);
        self.spin.push(D::Spin::ZERO);
        self.radius.push(radius);
        self.mass.push(m);
        self.inv_mass.push(1.0 / m);
        self.inv_inertia.push(1.0 / i);
        self.kind.push(kind);
    }
    /// Multiply every particle's inertial mass and rotational inertia by `factor` (PFC's density
    /// scaling: a static state does not depend on inertia, the stable timestep grows by
    /// sqrt(factor)); the weight stays the gravitational mass's. Returns the true inverse masses
    /// and inertias, which [`Particles::restore_inertia`] puts back bit for bit.
    pub fn scale_inertia(&mut self, factor: f64) -> (Vec<f64>, Vec<f64>) {
        let saved = (self.inv_mass.clone(), self.inv_inertia.clone());
        for (im, ii) in self.inv_mass.iter_mut().zip(self.inv_inertia.iter_mut()) {
            *im /= factor;
            *ii /= factor;
        }
        self.inertia_scale *= factor;
        saved
    }

    pub fn restore_inertia(&mut self, saved: (Vec<f64>, Vec<f64>)) {
        (self.inv_mass, self.inv_inertia) = saved;
        self.inertia_scale = 1.0;
    }

    /// Make particle `i` immovable (infinite mass), e.g. for a fixed obstacle in a test.
    pub fn fix(&mut self, i: usize) {
        self.inv_mass[i] = 0.0;
        self.inv_inertia[i] = 0.0;
    }
    pub fn count(&self, k: Kind) -> usize {
        self.kind.iter().filter(|&&x| x == k).count()
    }
    /// Total mass of the particles that move (inverse mass above zero).
    pub fn mobile_mass(&self) -> f64 {
        self.mass.iter().zip(&self.inv_mass).filter(|(_, &im)| im > 0.0).map(|(&m, _)| m).sum()
    }
    pub fn kinetic_energy(&self) -> f64 {
        // Translational part only is what the guard and tests need; spins are added when present.
        let mut e = 0.0;
        for i in 0..self.len() {
            if self.inv_mass[i] > 0.0 {
                e += 0.5 * self.mass[i] * self.vel[i].norm_sq();
                if self.inv_inertia[i] > 0.0 {
                    e += 0.5 / self.inv_inertia[i] * self.spin[i].norm_sq();
                }
            }
        }
        e
    }
}
