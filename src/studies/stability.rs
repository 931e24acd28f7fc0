//! The stability map (`bimix stability`): each method choice pushed past where it works, and what
//! bimix does there. Outcomes:
//! - `stable`: ran, and the answer is within the stated accuracy;
//! - `inaccurate`: ran to the end, but the answer is off (the map shows by how much);
//! - `caught`: bimix stopped with an error naming the cause (guard, servo watch);
//! - `warned`: ran, with a warning in the result (shear inertial number).
//! Scene validation refuses the worst of these before anything runs (dt_fraction > 1, servo gain
//! >= 2): the map explores them on engines built by hand, which is where `refused` says so.

use super::small_packing;
use crate::dim::{Linear, D2};
use crate::engine::{Particles, Simulation};
use crate::error::{BimixError, Result};
use crate::model::Kind;
use crate::plot::{Chart, Series};
use crate::protocol::build::TOP;
use crate::protocol::load::load_prepared;
use crate::protocol::{Monitor, Silent};
use crate::scene::{units::Quantity, Scene};
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MapRow {
    /// impact, packing, servo, stiffness, shear.
    pub family: String,
    pub parameter: String,
    pub value: f64,
    pub outcome: String,
    /// A scene with this value is refused at validation (explored here on a hand-built engine).
    pub refused_by_scene: bool,
    pub metric_name: String,
    /// The accuracy measure (NaN when the run was stopped).
    pub metric: f64,
    pub message: String,
}

fn row(family: &str, parameter: &str, value: f64, metric_name: &str) -> MapRow {
    MapRow {
        family: family.into(),
        parameter: parameter.into(),
        value,
        outcome: String::new(),
        refused_by_scene: false,
        metric_name: metric_name.into(),
        metric: f64::NAN,
        message: String::new(),
    }
}

fn caught(mut r: MapRow, e: BimixError) -> MapRow {
    r.outcome = "caught".into();
    r.message = e.to_string();
    r
}

/// Accuracy levels the map uses (stated, not fitted).
pub const IMPACT_TOL: f64 = 0.01; // |e - 1| and contact-duration error, head-on elastic impact
pub const PACKING_TOL: f64 = 1e-6; // drift from the small-dt run, in small diameters: at rest is at rest
pub const OVERLAP_TOL: f64 = 0.05; // largest overlap, in small radii: the rigid-grain assumption

/// Two equal disks of the default 2D scene meet head-on at 0.1 m/s relative speed, no damping,
/// no friction, no gravity. Exact: restitution 1, contact duration pi sqrt(m_eff / kn). Where the
/// contact starts within a step changes the error, so each fraction is run from 8 starting gaps
/// (phases 0, 1/8, ..., 7/8 of a step) and the worst is kept.
pub fn impact(fraction: f64) -> MapRow {
    let mut r = row("impact", "dt_fraction", fraction, "|e - 1| (worst of 8 phases)");
    let s = Scene::default_for(2, 1.0, 0.0);
    r.refused_by_scene = fraction > s.guard.max_dt_fraction;
    let (mut worst, mut worst_t, mut detail) = (0.0f64, 0.0f64, String::new());
    for phase in 0..8 {
        match impact_once(&s, fraction, phase as f64 / 8.0) {
            Ok((e, t_err, steps_in)) => {
                if (e - 1.0).abs() >= worst {
                    worst = (e - 1.0).abs();
                    detail = format!("worst restitution {e:.4} ({steps_in} contact steps)");
                }
                worst_t = worst_t.max(t_err.abs());
            }
            Err(e) => return caught(r, e),
        }
    }
    r.metric = worst;
    r.outcome = if worst <= IMPACT_TOL { "stable" } else { "inaccurate" }.into();
    r.message = format!("{detail}, contact duration error up to {:.1} %", 100.0 * worst_t);
    r
}

/// One impact, the first contact `phase` of a step after a step boundary; (restitution,
/// relative contact-duration error, steps in contact).
fn impact_once(s: &Scene, fraction: f64, phase: f64) -> Result<(f64, f64, u64)> {
    let rad = 0.5 * s.mixture.d_small.value();
    let mut model = s.contact_model();
    model.friction = crate::model::FrictionTable { ll: 0.0, ls: 0.0, ss: 0.0, wall: 0.0 };
    let mut p = Particles::<D2>::new();
    for x in [-1.0, 1.0] {
        p.push(Kind::Small, rad, DVec2::new(x * rad, 0.0), s.material.density.value(), s.mass_convention());
    }
    let (m, kn) = (p.mass[0], model.law.stiffness(rad, rad, 0.0).0);
    let mut sim = Simulation::new(p, vec![], model, 0.1 * rad);
    sim.guard.max_dt_fraction = 100.0;
    sim.set_timestep_fraction(fraction)?;
    // Start apart by 10.5 - phase steps of closing at 0.1 m/s.
    let gap = (10.0 + 1.0 - phase) * 0.1 * sim.dt;
    sim.particles.pos[0] = DVec2::new(-rad - 0.5 * gap, 0.0);
    sim.particles.pos[1] = DVec2::new(rad + 0.5 * gap, 0.0);
    sim.particles.vel[0] = DVec2::new(0.05, 0.0);
    sim.particles.vel[1] = DVec2::new(-0.05, 0.0);
    let (mut touched, mut steps_in) = (false, 0u64);
    for _ in 0..1_000_000 {
        sim.step(false)?;
        let g = (sim.particles.pos[1] - sim.particles.pos[0]).norm() - 2.0 * rad;
        if g < 0.0 {
            touched = true;
            steps_in += 1;
        } else if touched {
            break;
        }
    }
    let e = (sim.particles.vel[1] - sim.particles.vel[0]).comp(0) / 0.1;
    let t_exact = std::f64::consts::PI * (0.5 * m / kn).sqrt();
    Ok((e, steps_in as f64 * sim.dt / t_exact - 1.0, steps_in))
}

/// The settled packing, walls fixed, local damping as in the protocol, run for the same simulated
/// time at each timestep; the metric is the largest distance from the `reference` run's positions.
pub fn packing(dir: &Path, fraction: f64, time: f64, reference: Option<&[DVec2]>) -> Result<(MapRow, Vec<DVec2>)> {
    let mut r = row("packing", "dt_fraction", fraction, "max |x - x_ref| / d_small");
    let (s, mut sim) = load_prepared::<D2>(dir)?;
    sim.servo = None;
    sim.guard.max_dt_fraction = 100.0;
    r.refused_by_scene = fraction > s.guard.max_dt_fraction;
    if let Err(e) = sim.set_timestep_fraction(fraction) {
        return Ok((caught(r, e), vec![]));
    }
    let steps = (time / sim.dt).round() as u64;
    if let Err(e) = sim.run(steps) {
        return Ok((caught(r, e), vec![]));
    }
    let d = s.mixture.d_small.value();
    let pos = sim.particles.pos.clone();
    if let Some(x0) = reference {
        r.metric = pos.iter().zip(x0).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max) / d;
        r.outcome = if r.metric <= PACKING_TOL && sim.max_speed() < 1e-6 { "stable" } else { "inaccurate" }.into();
    } else {
        r.metric = 0.0;
        r.outcome = "stable".into();
        r.message = "reference run".into();
    }
    if r.message.is_empty() {
        r.message = format!("{steps} steps, max speed {:.2e} m/s", sim.max_speed());
    }
    Ok((r, pos))
}

/// The simulated time the packing family runs for: 20,000 steps at the scene's timestep (the
/// packing, released from its servo, has come to rest well before).
pub fn rest_time(dir: &Path) -> Result<f64> {
    let (s, mut sim) = load_prepared::<D2>(dir)?;
    sim.set_timestep_fraction(s.integration.dt_fraction)?;
    Ok(20_000.0 * sim.dt)
}

/// The servo asked to double the stress on the settled packing, at `gain` (scenes refuse >= 2),
/// for 40,000 steps; the metric is the stress error over the last 10,000 (largest |sigma -
/// target| / target, checked every 100 steps).
pub fn servo(dir: &Path, gain: f64) -> Result<MapRow> {
    let mut r = row("servo", "servo_gain", gain, "max |sigma - target| / target, last 10,000 steps");
    let (s, mut sim) = load_prepared::<D2>(dir)?;
    r.refused_by_scene = gain >= 2.0;
    let target = 2.0 * s.compress.target_stress.value();
    let area = s.box_.width.value();
    if let Some(sv) = sim.servo.as_mut() {
        sv.gain = gain;
        sv.target = target;
    }
    let mut worst = 0.0f64;
    for k in 0..400 {
        if let Err(e) = sim.run(100) {
            return Ok(caught(r, e));
        }
        if k >= 300 {
            worst = worst.max(((sim.walls[TOP].normal_stress(area) - target) / target).abs());
        }
    }
    r.metric = worst;
    r.outcome = if worst < 0.01 { "stable" } else { "inaccurate" }.into();
    r.message = format!("stress {:.1} kPa at the end", sim.walls[TOP].normal_stress(area) / 1e3);
    Ok(r)
}

/// The preparation with the stiffness scaled by `factor` (2D, the paper's N/m reading = 1).
fn stiffness(base: &Scene, factor: f64, dir: &Path) -> MapRow {
    let mut r = row("stiffness", "kn / kn_paper", factor, "largest overlap / small radius");
    let mut s = base.clone();
    s.scale_stiffness(factor);
    match crate::protocol::prepare::prepare(&s, 2, &Silent) {
        Ok(p) => {
            r.metric = p.summary.max_overlap_fraction;
            r.outcome = if r.metric <= OVERLAP_TOL { "stable" } else { "inaccurate" }.into();
            r.message = format!("porosity {:.4}, ZL {:.3}, {} steps", p.summary.porosity, p.summary.zl, p.summary.steps);
            let _ = crate::io::write_prepared(&dir.join(format!("kn_x{factor}")), &p);
        }
        Err(e) => r = caught(r, e),
    }
    r
}

/// A direct shear (Table 2 case 2) of the settled packing at `speed`, 6 % of B.
fn shear(dir: &Path, speed: f64, work: &Path) -> Result<(MapRow, f64)> {
    let mut r = row("shear", "speed_m_s", speed, "|phi_max - phi_max(slowest)|, deg");
    let copy = work.join(format!("shear_v{speed}"));
    std::fs::create_dir_all(&copy).map_err(|e| BimixError::io(&copy, e))?;
    for f in ["particles.csv", "summary.json"] {
        std::fs::copy(dir.join(f), copy.join(f)).map_err(|e| BimixError::io(copy.join(f), e))?;
    }
    let mut s = crate::protocol::load::load_scene(dir)?;
    s.shear.speed = Quantity::new(speed, "m/s");
    crate::io::write_atomic(&copy.join("scene.toml"), s.to_toml().as_bytes())?;
    match crate::protocol::shear::shear_prepared(&copy, 2, None, 2, &Silent) {
        Ok(o) => {
            let m = &o.summary;
            r.outcome = if m.quasi_static { "stable" } else { "warned" }.into();
            r.message = format!("phi_max {:.2} deg, inertial number {:.1e}; {}", m.phi_max_deg, m.inertial_number, m.warnings.join("; "));
            Ok((r, m.phi_max_deg))
        }
        Err(e) => Ok((caught(r, e), f64::NAN)),
    }
}

/// The whole map; rows go to OUT/stability.csv, a table to stability.md, charts beside them.
pub fn stability_map(out: &Path, monitor: &dyn Monitor) -> Result<Vec<MapRow>> {
    let mut rows = vec![];
    monitor.stage("impact");
    for f in [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.2, 1.4, 1.6, 2.0, 3.0] {
        rows.push(impact(f));
    }
    let dir = small_packing(&out.join("packing"), monitor)?;
    monitor.stage("packing");
    let d0 = crate::protocol::load::load_scene(&dir)?;
    let time = rest_time(&dir)?;
    let (r0, x_ref) = packing(&dir, 0.05, time, None)?;
    rows.push(r0);
    for f in [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.2, 1.5, 2.0, 3.0] {
        monitor.tick(0, &format!("packing at dt fraction {f}"));
        rows.push(packing(&dir, f, time, Some(&x_ref))?.0);
    }
    monitor.stage("servo");
    for g in [0.25, 0.5, 1.0, 1.5, 1.9, 2.5, 3.0, 5.0] {
        monitor.tick(0, &format!("servo gain {g}"));
        rows.push(servo(&dir, g)?);
    }
    monitor.stage("stiffness");
    for k in [1.0, 0.3, 0.1, 0.03, 0.01] {
        monitor.tick(0, &format!("stiffness x{k}"));
        rows.push(stiffness(&d0, k, &out.join("stiffness")));
    }
    monitor.stage("shear");
    let mut phis = vec![];
    for v in [0.002, 0.005, 0.02, 0.1, 0.3] {
        monitor.tick(0, &format!("shear at {v} m/s"));
        phis.push(shear(&dir, v, &out.join("shear"))?);
    }
    let slow = phis[0].1;
    for (mut r, phi) in phis {
        r.metric = (phi - slow).abs();
        rows.push(r);
    }
    write(&rows, out)?;
    Ok(rows)
}

fn write(rows: &[MapRow], out: &Path) -> Result<()> {
    crate::io::write_csv(&out.join("stability.csv"), rows)?;
    use std::fmt::Write;
    let mut md = String::from("# Stability map\n\nWritten by `bimix stability`; rows in stability.csv. `refused` = a scene with this value is refused at validation (the row is a hand-built engine).\n\n| family | parameter | value | outcome | refused | metric | value of metric | detail |\n|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.3e} | {} |",
            r.family,
            r.parameter,
            r.value,
            r.outcome,
            if r.refused_by_scene { "yes" } else { "" },
            r.metric_name,
            r.metric,
            r.message.replace('|', "/").replace('\n', " ")
        );
    }
    crate::io::write_atomic(&out.join("stability.md"), md.as_bytes())?;
    for (family, title, x, log_x, tol) in [
        ("impact", "Two-disk elastic impact: restitution error against timestep", "dt / sqrt(m/k)", false, Some(IMPACT_TOL)),
        ("packing", "Settled packing held 20,000 default steps: drift from a dt = 0.05 run", "dt / sqrt(m/k)", false, Some(PACKING_TOL)),
        ("servo", "Servo asked for 200 kPa: stress error at the end", "servo gain", false, Some(0.01)),
        ("stiffness", "Preparation with softer contacts: largest overlap", "kn / kn(paper, N/m)", true, Some(OVERLAP_TOL)),
        ("shear", "Direct shear speed: peak friction angle change", "shear speed (m/s)", true, None),
    ] {
        // The packing family's reference run is the zero of its metric: not a point.
        let fam: Vec<&MapRow> = rows.iter().filter(|r| r.family == family && r.message != "reference run").collect();
        let top = fam.iter().map(|r| r.metric).filter(|m| m.is_finite() && *m > 0.0).fold(tol.unwrap_or(1e-9), f64::max) * 3.0;
        let series = ["stable", "inaccurate", "warned", "caught"]
            .iter()
            .map(|o| Series {
                name: if *o == "caught" { "caught (drawn at the top)".into() } else { o.to_string() },
                points: fam
                    .iter()
                    .filter(|r| r.outcome == *o)
                    .map(|r| (r.value, if r.metric.is_finite() && r.metric > 0.0 { r.metric } else if *o == "caught" { top } else { top / 1e6 }, 0.0))
                    .collect(),
                line: false,
                hollow: *o == "caught",
            })
            .filter(|s| !s.points.is_empty())
            .collect();
        Chart {
            title: title.into(),
            x_label: x.into(),
            y_label: fam.first().map_or(String::new(), |r| r.metric_name.clone()),
            series,
            hlines: tol.map(|t| vec![(t, "accuracy level".to_string())]).unwrap_or_default(),
            vlines: if family == "impact" || family == "packing" { vec![(1.0, "scene limit".to_string())] } else { vec![] },
            log_x,
            log_y: true,
            labels: vec![],
            ..Default::default()
        }
        .save(&out.join(format!("stability_{family}")))?;
    }
    Ok(())
}
