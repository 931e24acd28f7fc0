//! Direct shear (the paper's Fig. 3 and section 2, step 4): the prepared, compressed sample in a
//! split box of rigid frictionless walls; friction reset per contact type to a Table 2 case; the
//! lower half moved horizontally at constant speed while a servo holds the vertical stress on the
//! top wall. Shear stress = horizontal reaction on the lower half / nominal shear area.
//!
//! The box (wall indices, as in contacts.csv during shear):
//!
//! ```text
//!            1 top (servo)
//!   4 |                       | 5        upper half: fixed
//!     |                       |________  7 flange (upper half, x = B .. B + L, faces down)
//!  ___|                       |
//!  6  | 2                   3 |          lower half: moves +x at `speed`
//!     |_______________________|
//!            0 bottom
//! ```
//!
//! The flanges close the gaps that open at the split as the halves offset: 6 (on the lower half,
//! left of wall 2) carries upper-half particles over the opening on the left, 7 (on the upper half,
//! right of wall 5) keeps lower-half particles from rising out on the right. In 3D the y walls
//! (8, 9) stay whole and fixed: they are frictionless and normal to y, so splitting them would
//! change no force. The split walls and flanges are bounded walls, so their ends touch too
//! (`Wall::touch`: nearest point): a particle straddling the split meets the flange's edge.

use super::build::{BOTTOM, TOP};
use super::compress::top_area;
use super::Monitor;
use crate::dim::{Dim, Linear};
use crate::engine::{Servo, Simulation, Wall};
use crate::error::{BimixError, Result};
use crate::model::FrictionTable;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

pub use crate::record::{ShearOutcome, ShearRow, ShearSummary};

pub const X0_LOWER: usize = 2;
pub const X1_LOWER: usize = 3;
pub const X0_UPPER: usize = 4;
pub const X1_UPPER: usize = 5;
pub const FLANGE_LOWER: usize = 6;
pub const FLANGE_UPPER: usize = 7;
/// The walls that move with the lower half (their reaction is the shear force).
pub const LOWER: [usize; 4] = [BOTTOM, X0_LOWER, X1_LOWER, FLANGE_LOWER];

/// Table 2: friction coefficients (LL, LS, SS) of the four shear cases; walls stay frictionless.
/// Contacts take the smaller of the two particles' coefficients (PFC's rule), which is how the
/// paper's per-particle columns give its per-contact ones.
pub fn table2_case(case: u32) -> Result<FrictionTable> {
    FrictionTable::table2(case).ok_or_else(|| BimixError::invalid("--case", case, "Table 2 has cases 1, 2, 3 and 4"))
}

/// Everything the shear stage needs besides the particles (SI units).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ShearSetup {
    /// Box side B.
    pub width: f64,
    /// Height of the shear plane above the bottom.
    pub split: f64,
    /// Lower-half speed along +x.
    pub speed: f64,
    /// Shear displacement to run.
    pub displacement: f64,
    /// Displacement between recorded rows (wall forces are averaged over it).
    pub record_every: f64,
    pub target_stress: f64,
    pub servo_gain: f64,
    pub max_wall_speed: f64,
    pub friction: FrictionTable,
    /// Convergence / cancellation check interval, steps.
    pub check_interval: u64,
}

/// Peak values of a shear series.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Peak {
    pub phi_max_deg: f64,
    pub tau_peak_pa: f64,
    pub sigma_pa: f64,
    pub displacement_at_peak_m: f64,
    /// The peak is the last row: the test may not have reached it.
    pub at_end: bool,
}

/// The row of largest tau/sigma (the first row, at zero displacement, excluded).
pub fn peak(rows: &[ShearRow]) -> Option<Peak> {
    let (k, r) = rows.iter().enumerate().skip(1).max_by(|a, b| a.1.ratio.total_cmp(&b.1.ratio))?;
    Some(Peak {
        phi_max_deg: r.phi_deg,
        tau_peak_pa: r.tau_pa,
        sigma_pa: r.sigma_pa,
        displacement_at_peak_m: r.displacement_m,
        at_end: k + 1 == rows.len(),
    })
}

/// Inertial number of the test, I = gamma_dot d sqrt(rho / sigma) with gamma_dot = v / H (the
/// box-scale rate; a shear band of thickness h < H shears faster by H / h). Quasi-static: I < 1e-3.
pub fn inertial_number(speed: f64, height: f64, d_mean: f64, density: f64, sigma: f64) -> f64 {
    speed / height * d_mean * (density / sigma).sqrt()
}

/// The shear stage of a scene for a sample of `height`, run to `displacement` with `friction`.
pub fn setup_for(s: &crate::scene::Scene, height: f64, displacement: f64, friction: FrictionTable) -> ShearSetup {
    ShearSetup {
        width: s.box_.width.value(),
        split: s.shear.split_fraction * height,
        speed: s.shear.speed.value(),
        displacement,
        // At least 20 rows whatever the displacement.
        record_every: s.shear.record_every.value().min(displacement / 20.0),
        target_stress: s.compress.target_stress.value(),
        servo_gain: s.compress.servo_gain,
        max_wall_speed: s.compress.max_wall_speed.value(),
        friction,
        check_interval: s.integration.check_interval,
    }
}

/// Set the lower half in motion along +x (0 holds it).
pub fn drive_lower_half<D: Dim>(sim: &mut Simulation<D>, speed: f64) {
    for &w in &LOWER {
        sim.walls[w].velocity = D::unit(0) * speed;
    }
}

/// Length of the flanges: the displacement and a largest particle's diameter beyond it.
pub fn flange_length<D: Dim>(sim: &Simulation<D>, displacement: f64) -> f64 {
    displacement + 2.0 * sim.particles.radius.iter().cloned().fold(0.0, f64::max)
}

/// Replace the preparation box by the split shear box around the sample (top wall kept at its
/// height), reset friction, and hand the top wall to the servo.
pub fn install_shear_box<D: Dim>(sim: &mut Simulation<D>, setup: &ShearSetup) -> Result<()> {
    let v = D::D - 1;
    let height = sim.walls[TOP].position();
    let (b, split) = (setup.width, setup.split);
    if !(split > 0.0 && split < height) {
        return Err(BimixError::invalid("shear.split_fraction", split / height, "the shear plane must lie inside the sample"));
    }
    let inf = f64::INFINITY;
    // Bounds along every axis other than the wall's own, relative to its origin.
    let bounded = |w: Wall<D>, axis: usize, lo: f64, hi: f64| {
        let mut bounds = [(-inf, inf); 3];
        bounds[axis] = (lo, hi);
        Wall { bounds: Some(bounds), ..w }
    };
    let flange = flange_length(sim, setup.displacement);
    let mut walls = vec![
        Wall::plane("bottom", v, 1.0, 0.0),
        Wall::plane("top", v, -1.0, height),
        bounded(Wall::plane("x0_lower", 0, 1.0, 0.0), v, -inf, split),
        bounded(Wall::plane("x1_lower", 0, -1.0, b), v, -inf, split),
        bounded(Wall::plane("x0_upper", 0, 1.0, 0.0), v, split, inf),
        bounded(Wall::plane("x1_upper", 0, -1.0, b), v, split, inf),
        bounded(Wall::plane("flange_lower", v, 1.0, split), 0, -flange, 0.0),
        bounded(Wall::plane("flange_upper", v, -1.0, split), 0, 0.0, flange),
    ];
    *walls[FLANGE_UPPER].origin.comp_mut(0) = b;
    if D::D == 3 {
        walls.push(Wall::plane("y0", 1, 1.0, 0.0));
        walls.push(Wall::plane("y1", 1, -1.0, b));
    }
    sim.walls = walls;
    drive_lower_half(sim, setup.speed);
    sim.model.friction = setup.friction;
    sim.servo = Some(Servo {
        wall: TOP,
        target: setup.target_stress,
        area: top_area(b, D::D),
        gain: setup.servo_gain,
        v_max: setup.max_wall_speed,
    });
    // New walls, new contact law (tangential springs from zero: friction starts now).
    sim.evaluate_forces();
    Ok(())
}

/// Shear to `setup.displacement`, recording a row every `setup.record_every`.
pub fn run_shear<D: Dim>(sim: &mut Simulation<D>, setup: &ShearSetup, monitor: &dyn Monitor) -> Result<Vec<ShearRow>> {
    if !(setup.speed > 0.0 && setup.displacement > 0.0 && setup.record_every > 0.0) {
        return Err(BimixError::invalid(
            "shear",
            format!("speed {} displacement {} record_every {}", setup.speed, setup.displacement, setup.record_every),
            "speed, displacement and record interval must be positive",
        ));
    }
    monitor.stage("shear");
    let area = top_area(setup.width, D::D);
    let h0 = sim.walls[TOP].position();
    let solid: f64 = sim.particles.radius.iter().map(|&r| D::ball_measure(r)).sum();
    let porosity = |h: f64| 1.0 - solid / (area * h);
    let (per_row, total) = step_counts(setup, sim.dt);
    let start = sim.step;
    let row = |sim: &Simulation<D>, lower: f64, upper: f64, sigma: f64| {
        let tau = lower / area;
        let ratio = tau / sigma;
        ShearRow {
            step: sim.step - start,
            displacement_m: sim.walls[X0_LOWER].position(),
            tau_pa: tau,
            tau_upper_pa: upper / area,
            sigma_pa: sigma,
            ratio,
            phi_deg: ratio.atan().to_degrees(),
            dilatancy_m: sim.walls[TOP].position() - h0,
            porosity_bulk: porosity(sim.walls[TOP].position()),
        }
    };
    // x reaction of the lower half on the sample, of the upper half (and top) on the sample.
    let reactions = |sim: &Simulation<D>| {
        let mut lower = 0.0;
        let mut upper = 0.0;
        for (k, w) in sim.walls.iter().enumerate() {
            if LOWER.contains(&k) {
                lower -= w.force.comp(0);
            } else {
                upper += w.force.comp(0);
            }
        }
        (lower, upper, sim.walls[TOP].normal_stress(area))
    };
    let (l0, u0, s0) = reactions(sim);
    let mut rows = vec![row(sim, l0, u0, s0)];
    let (mut sum_l, mut sum_u, mut sum_s, mut n) = (0.0, 0.0, 0.0, 0u64);
    let awake = crate::engine::KeepAwake::start();
    while sim.step - start < total {
        awake.touch();
        sim.step(false)?;
        let (l, u, s) = reactions(sim);
        sum_l += l;
        sum_u += u;
        sum_s += s;
        n += 1;
        let k = sim.step - start;
        if n == per_row || k == total {
            let m = n as f64;
            rows.push(row(sim, sum_l / m, sum_u / m, sum_s / m));
            (sum_l, sum_u, sum_s, n) = (0.0, 0.0, 0.0, 0);
        }
        if k.is_multiple_of(setup.check_interval) {
            let last = rows.last().expect("one row at least");
            monitor.tick(k, &format!("displacement {:.3} mm, tau/sigma {:.3}", last.displacement_m * 1e3, last.ratio));
            if monitor.cancelled() {
                return Err(BimixError::Interrupted { stage: "shear".into(), step: sim.step });
            }
            if !(last.sigma_pa.is_finite() && last.sigma_pa > 0.0) {
                return Err(BimixError::Unstable {
                    step: sim.step,
                    particle: None,
                    cause: crate::error::Instability::Servo,
                    what: format!("the top wall lost contact with the sample (vertical stress {:.1} Pa)", last.sigma_pa),
                    advice: "Lower shear.speed or raise compress.max_wall_speed so the servo can follow".into(),
                });
            }
        }
    }
    Ok(rows)
}

/// Shear the assembly of a `prepare` folder with Table 2's `case` (`displacement` in m replaces
/// the scene's `shear.displacement_fraction` x B) on `threads` threads (0 = all cores).
pub fn shear_prepared(dir: &Path, case: u32, displacement: Option<f64>, threads: usize, monitor: &dyn Monitor) -> Result<ShearOutcome> {
    super::thread_pool(threads, "threads")?.install(|| crate::engine::awake::on_own_pool(|| shear_prepared_on_current_pool(dir, case, displacement, monitor)))
}

/// `shear_prepared` on the caller's rayon pool (for table runs, like `prepare_on_current_pool`).
pub fn shear_prepared_on_current_pool(dir: &Path, case: u32, displacement: Option<f64>, monitor: &dyn Monitor) -> Result<ShearOutcome> {
    let friction = table2_case(case)?;
    let s = super::load::load_scene(dir)?;
    let used = rayon::current_num_threads();
    crate::with_dim!(s.dim, D => shear_in::<D>(dir, case, friction, displacement, used, monitor))
}

/// A prepared assembly with its shear box installed: what the shear stage starts from, in bimix
/// and in the peers' exports (one source for the box, the friction and the timestep).
pub struct ShearStart<D: Dim> {
    pub scene: crate::scene::Scene,
    pub sim: Simulation<D>,
    pub setup: ShearSetup,
    pub prepared: crate::record::Summary,
    /// The test's inertial number (`inertial_number` at the sample's height and mean diameter).
    pub inertial: f64,
}

/// Load the `prepare` folder `dir`, install the split box with `friction`, and set the shear's
/// timestep; `displacement` (m) replaces the scene's `shear.displacement_fraction` x B.
pub fn shear_start<D: Dim>(dir: &Path, friction: FrictionTable, displacement: Option<f64>) -> Result<ShearStart<D>> {
    let (s, mut sim) = super::load::load_prepared::<D>(dir)?;
    let prepared = crate::io::read_summary(&dir.join("summary.json"))?;
    let width = s.box_.width.value();
    let height = sim.walls[TOP].position();
    let displacement = displacement.unwrap_or(s.shear.displacement_fraction * width);
    if !(displacement.is_finite() && displacement > 0.0 && displacement <= 0.5 * width) {
        return Err(BimixError::invalid(
            "--displacement-mm",
            displacement * 1e3,
            &format!("must be positive and at most half the box ({:.1} mm)", 0.5 * width * 1e3),
        ));
    }
    let setup = setup_for(&s, height, displacement, friction);
    install_shear_box(&mut sim, &setup)?;
    // Friction brings shear springs and spins, and their tangential mode into the timestep
    // estimate (engine::timestep): in 2D the step is 0.81x the frictionless one.
    sim.set_timestep_fraction(s.integration.dt_fraction)?;
    let p = &sim.particles;
    let d_mean = 2.0 * p.radius.iter().sum::<f64>() / p.len() as f64;
    let inertial = inertial_number(setup.speed, height, d_mean, s.material.density.value(), setup.target_stress);
    Ok(ShearStart { scene: s, sim, setup, prepared, inertial })
}

/// Steps of a shear row and of the whole test (`run_shear`'s rule, which the peers' drivers follow).
pub fn step_counts(setup: &ShearSetup, dt: f64) -> (u64, u64) {
    let per_row = ((setup.record_every / (setup.speed * dt)).round() as u64).max(1);
    let total = (setup.displacement / (setup.speed * dt)).ceil() as u64;
    (per_row, total)
}

/// What a shear summary says besides the series: the test as it was set up (from a
/// `ShearStart` in bimix, from the export in a peer's read-back).
#[derive(Clone, Debug)]
pub struct ShearContext {
    pub dim: u32,
    pub alpha: f64,
    pub p_percent: f64,
    pub seed: u64,
    pub case: u32,
    pub friction: FrictionTable,
    pub speed: f64,
    pub displacement: f64,
    pub width: f64,
    pub sample_height_mm: f64,
    pub inertial: f64,
    pub max_inertial: f64,
    pub n_particles: usize,
    pub dt: f64,
}

impl<D: Dim> ShearStart<D> {
    pub fn context(&self, case: u32) -> ShearContext {
        let (s, setup) = (&self.scene, &self.setup);
        ShearContext {
            dim: D::D as u32,
            alpha: s.mixture.alpha,
            p_percent: s.mixture.p_percent,
            seed: s.seed,
            case,
            friction: setup.friction,
            speed: setup.speed,
            displacement: setup.displacement,
            width: setup.width,
            sample_height_mm: self.prepared.sample_height_mm,
            inertial: self.inertial,
            max_inertial: s.shear.max_inertial_number,
            n_particles: self.sim.particles.len(),
            dt: self.sim.dt,
        }
    }

    /// Solid area (2D) or volume (3D) of the particles: the bulk porosity's numerator.
    pub fn solid(&self) -> f64 {
        self.sim.particles.radius.iter().map(|&r| D::ball_measure(r)).sum()
    }
}

/// The summary of a shear series `rows` (run by bimix or read back from a peer).
pub fn summarise(c: &ShearContext, rows: &[ShearRow], code: crate::code::Code, run: (f64, usize), prepared_from: &Path, version: String) -> Result<ShearSummary> {
    let mut warnings = vec![];
    if c.inertial > c.max_inertial {
        warnings.push(format!(
            "inertial number {:.2e} exceeds {:.0e} (shear.max_inertial_number): the test is not quasi-static; lower shear.speed",
            c.inertial, c.max_inertial
        ));
    }
    let pk = peak(rows).ok_or_else(|| BimixError::invalid("--displacement-mm", c.displacement * 1e3, "too short to record a row"))?;
    if pk.at_end {
        warnings.push(format!(
            "tau/sigma was still rising at the end ({:.2} mm): phi_max is a lower bound; raise --displacement-mm",
            c.displacement * 1e3
        ));
    }
    let steps = rows.last().map_or(0, |r| r.step);
    let (wall_seconds, threads) = run;
    let (n, f) = (c.n_particles, c.friction);
    Ok(ShearSummary {
        code,
        dim: c.dim,
        alpha: c.alpha,
        p_percent: c.p_percent,
        seed: c.seed,
        case: c.case,
        f_ll: f.ll,
        f_ls: f.ls,
        f_ss: f.ss,
        f_wall: f.wall,
        phi_max_deg: pk.phi_max_deg,
        tau_peak_pa: pk.tau_peak_pa,
        sigma_pa: pk.sigma_pa,
        displacement_at_peak_m: pk.displacement_at_peak_m,
        peak_at_end: pk.at_end,
        displacement_m: c.displacement,
        speed_m_s: c.speed,
        box_mm: c.width * 1e3,
        sample_height_mm: c.sample_height_mm,
        inertial_number: c.inertial,
        quasi_static: c.inertial <= c.max_inertial,
        warnings,
        n_particles: n,
        steps,
        dt_s: c.dt,
        wall_seconds,
        particle_steps_per_second: if wall_seconds > 0.0 { n as f64 * steps as f64 / wall_seconds } else { 0.0 },
        threads,
        prepared_from: prepared_from.display().to_string(),
        version,
    })
}

fn shear_in<D: Dim>(
    dir: &Path,
    case: u32,
    friction: FrictionTable,
    displacement: Option<f64>,
    threads: usize,
    monitor: &dyn Monitor,
) -> Result<ShearOutcome> {
    let t0 = Instant::now();
    let mut start = shear_start::<D>(dir, friction, displacement)?;
    let setup = start.setup.clone();
    let rows = run_shear(&mut start.sim, &setup, monitor)?;
    let wall_seconds = t0.elapsed().as_secs_f64();
    let summary = summarise(&start.context(case), &rows, crate::code::Code::Bimix, (wall_seconds, threads), dir, env!("CARGO_PKG_VERSION").into())?;
    Ok(ShearOutcome { summary, rows })
}
