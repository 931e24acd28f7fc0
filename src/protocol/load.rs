//! Rebuild a simulation from a `prepare` output folder (scene.toml + particles.csv + summary.json):
//! the starting point of later stages (shear, export, benchmarks).

use super::build::{box_walls, contact_model, guard, mass_convention, TOP};
use super::compress::top_area;
use crate::dim::Dim;
use crate::engine::{Particles, Servo, Simulation};
use crate::error::{BimixError, Result};
use crate::io::{read_particles, read_summary};
use crate::model::Kind;
use crate::scene::Scene;
use std::path::Path;

pub fn load_scene(dir: &Path) -> Result<Scene> {
    let path = dir.join("scene.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| BimixError::io(&path, e))?;
    Scene::from_toml(&text)
}

/// The prepared assembly at rest in its box, top wall at the measured height, servo holding the
/// scene's target stress.
pub fn load_prepared<D: Dim>(dir: &Path) -> Result<(Scene, Simulation<D>)> {
    let s = load_scene(dir)?;
    if s.dim as usize != D::D {
        return Err(BimixError::Input { what: dir.display().to_string(), detail: format!("holds a {}D scene", s.dim) });
    }
    let rows = read_particles(&dir.join("particles.csv"))?;
    let summary = read_summary(&dir.join("summary.json"))?;
    let conv = mass_convention(&s);
    let mut p = Particles::<D>::new();
    for r in &rows {
        let c = [r.x, r.y, r.z.unwrap_or(0.0)];
        if D::D == 3 && r.z.is_none() {
            return Err(BimixError::Input { what: "particles.csv".into(), detail: format!("row {} has no z", r.id) });
        }
        p.push(Kind::parse(&r.kind).expect("checked by read_particles"), r.radius, D::from_slice(&c), s.material.density.value(), conv);
    }
    let width = s.box_.width.value();
    let walls = box_walls::<D>(width, summary.sample_height_mm * 1e-3);
    let skin = s.integration.skin_fraction * s.mixture.d_small.value();
    let mut sim = Simulation::new(p, walls, contact_model(&s), skin);
    sim.gravity = D::unit(D::D - 1) * -s.integration.gravity.value();
    sim.local_damping = s.damping.local;
    sim.guard = guard(&s);
    sim.set_timestep_fraction(s.integration.dt_fraction)?;
    sim.servo = Some(Servo {
        wall: TOP,
        target: s.compress.target_stress.value(),
        area: top_area(width, D::D),
        gain: s.compress.servo_gain,
        v_max: s.compress.max_wall_speed.value(),
    });
    Ok((s, sim))
}
