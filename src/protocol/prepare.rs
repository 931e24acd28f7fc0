//! `prepare`: one case of the paper's preparation stage, from scene to measured assembly.

use super::build::{build, TOP};
use super::compress::{compress, top_area};
use super::deposit::deposit;
use super::Monitor;
use crate::dim::{Dim, Linear};
use crate::engine::Simulation;
use crate::record::{Assembly, Prepared, Summary};
use crate::error::{BimixError, Result};
use crate::measure::{coordination, porosity_in_ball, MeasureBall};
use crate::mixture::mass_percent;
use crate::model::Kind;
use crate::scene::Scene;
use std::time::Instant;

/// Run a case on `threads` worker threads (0 = rayon's default).
pub fn prepare(scene: &Scene, threads: usize, monitor: &dyn Monitor) -> Result<Prepared> {
    super::thread_pool(threads, "threads")?.install(|| crate::engine::awake::on_own_pool(|| prepare_on_current_pool(scene, monitor)))
}

/// Run a case on the rayon pool this is called from (no pool of its own): for sweeps, where a
/// nested pool per case would leave the outer worker spinning while it waits. Results do not
/// depend on the pool (the engine is deterministic).
pub fn prepare_on_current_pool(scene: &Scene, monitor: &dyn Monitor) -> Result<Prepared> {
    scene.validate()?;
    let used = rayon::current_num_threads();
    crate::with_dim!(scene.dim, D => prepare_in::<D>(scene, used, monitor))
}

fn prepare_in<D: Dim>(s: &Scene, threads: usize, monitor: &dyn Monitor) -> Result<Prepared> {
    let t0 = Instant::now();
    let mut sim = build::<D>(s)?;
    let cloud_height = sim.pile_top();
    let steps_deposit = deposit(&mut sim, s, monitor)?;
    let deposit_overlap = sim.overlap_high_water;
    // Counted from the current positions (the Verlet lists hold every touching pair), without
    // touching the state: the run continues bit for bit as without this measurement.
    let at_deposit = coordination(&sim.particles.kind, &sim.contacts(), rattler_min_contacts(s, D::D));
    let compressed = compress(&mut sim, s, monitor)?;
    let steps_compress = compressed.steps;
    // The force slots hold the last pass, made before the last position update: recompute them
    // at the final positions so reported forces, normals and wall stress belong to one state.
    // Only when frictionless: with friction (compress.friction_case) a second pass at the same
    // positions would add one more shear increment, so the last pass's forces are kept.
    if !sim.tangential() {
        sim.evaluate_forces();
    }
    let wall_seconds = t0.elapsed().as_secs_f64();
    let (mut summary, assembly) = measure(&sim, s, threads, steps_deposit, steps_compress, wall_seconds)?;
    summary.cloud_height_mm = cloud_height * 1e3;
    summary.steps_free_fall = s.free_fall_steps(cloud_height, sim.dt);
    summary.deposit_max_overlap_fraction = deposit_overlap;
    summary.deposit_gravity_factor = s.deposit_gravity();
    summary.compress_density_fallback = compressed.density_fallback;
    summary.zl_deposit = Some(at_deposit.zl);
    summary.z_deposit = Some(at_deposit.z);
    Ok(Prepared { scene: s.clone(), summary, assembly })
}

/// Contacts a particle needs not to count as a rattler: measure.rattler_min_contacts, or d + 1 when 0.
fn rattler_min_contacts(s: &Scene, dim: usize) -> u32 {
    if s.measure.rattler_min_contacts == 0 {
        dim as u32 + 1
    } else {
        s.measure.rattler_min_contacts
    }
}

/// Measure porosity, coordination and stress of a compressed sample in the scene's box.
pub fn measure<D: Dim>(
    sim: &Simulation<D>,
    s: &Scene,
    threads: usize,
    steps_deposit: u64,
    steps_compress: u64,
    wall_seconds: f64,
) -> Result<(Summary, Assembly)> {
    let p = &sim.particles;
    let v = D::D - 1;
    let width = s.box_.width.value();
    let height = sim.walls[TOP].position();
    let dl = s.mixture.alpha * s.mixture.d_small.value();
    let clearance = s.measure.clearance_large_diameters * dl;
    let radius = 0.5 * width.min(height) - clearance;
    // The same rule as the scene's check before the run, with the sample's final height.
    if radius < dl {
        return Err(BimixError::invalid(
            "measure.clearance_large_diameters",
            s.measure.clearance_large_diameters,
            &format!(
                "leaves a measurement ball of radius {:.2} mm in a {:.1} x {:.1} mm sample, less than one large \
                 diameter; enlarge box.width or lower the clearance",
                radius * 1e3,
                width * 1e3,
                height * 1e3
            ),
        ));
    }
    let mut centre = D::Vec::ZERO;
    for k in 0..v {
        *centre.comp_mut(k) = 0.5 * width;
    }
    *centre.comp_mut(v) = 0.5 * height;
    let ball = MeasureBall::<D> { centre, radius };
    let porosity = porosity_in_ball(&ball, &p.pos, &p.radius);
    let solid: f64 = p.radius.iter().map(|&r| D::ball_measure(r)).sum();
    let porosity_bulk = 1.0 - solid / (width.powi(v as i32) * height);
    let contacts = sim.contacts();
    let c = coordination(&p.kind, &contacts, rattler_min_contacts(s, D::D));
    let stress = sim.walls[TOP].normal_stress(top_area(width, D::D));
    let steps = steps_deposit + steps_compress;
    let n = p.len();
    let summary = Summary {
        code: crate::code::Code::Bimix,
        dim: D::D as u32,
        alpha: s.mixture.alpha,
        p_percent: s.mixture.p_percent,
        p_actual_percent: mass_percent::<D>(&p.kind, &p.radius),
        seed: s.seed,
        n_small: p.count(Kind::Small),
        n_large: p.count(Kind::Large),
        box_mm: width * 1e3,
        sample_height_mm: height * 1e3,
        porosity,
        measure_radius_mm: radius * 1e3,
        porosity_bulk,
        z: c.z,
        zl: c.zl,
        zs: c.zs,
        z_ls: c.z_ls,
        z_sl: c.z_sl,
        z_nr: c.z_nr,
        zl_nr: c.zl_nr,
        zs_nr: c.zs_nr,
        rattlers: c.rattlers,
        c_ll: c.c_ll,
        c_ls: c.c_ls,
        c_ss: c.c_ss,
        c_pw: c.c_pw,
        stress_top_pa: stress,
        max_overlap_fraction: contacts
            .iter()
            .map(|c| {
                let r = if c.kind == crate::model::ContactType::PW { p.radius[c.i] } else { p.radius[c.i].min(p.radius[c.j]) };
                c.overlap / r
            })
            .fold(0.0, f64::max),
        steps,
        steps_deposit,
        steps_compress,
        compress_density_fallback: false,
        cloud_height_mm: 0.0,
        steps_free_fall: 0,
        deposit_max_overlap_fraction: 0.0,
        deposit_gravity_factor: 1.0,
        zl_deposit: None,
        z_deposit: None,
        dt_s: sim.dt,
        dt_critical_s: sim.critical_timestep(),
        unbalanced_ratio: sim.unbalanced_ratio(),
        neighbour_rebuilds: sim.neighbours().rebuilds(),
        wall_seconds,
        particle_steps_per_second: if wall_seconds > 0.0 { (n as f64 * steps as f64) / wall_seconds } else { 0.0 },
        threads,
        version: env!("CARGO_PKG_VERSION").into(),
    };
    Ok((summary, Assembly::of(sim, contacts)))
}
