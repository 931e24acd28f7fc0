//! Rebuild a simulation from a `prepare` output folder (scene.toml + particles.csv + summary.json):
//! the starting point of later stages (shear, export, benchmarks).

use super::build::TOP;
use super::compress::top_area;
use crate::dim::Dim;
use crate::engine::{Servo, Simulation};
use crate::error::{BimixError, Result};
use crate::io::{read_particles, read_summary};
use crate::model::Kind;
use crate::scene::Scene;
use std::path::Path;

pub fn load_scene(dir: &Path) -> Result<Scene> {
    let path = dir.join("scene.toml");
    if !path.exists() {
        if let Some(case) = a_case_inside(dir) {
            return Err(BimixError::Input {
                what: dir.display().to_string(),
                detail: format!("is a sweep folder, not one case (it has no scene.toml; its cases are folders such as {}): pick one of them", case.display()),
            });
        }
    }
    let text = crate::io::read_text(&path)?;
    Scene::from_toml(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })
}

/// The first (by name) subfolder of `dir` that holds a case (a scene.toml).
fn a_case_inside(dir: &Path) -> Option<std::path::PathBuf> {
    let mut cases: Vec<_> = std::fs::read_dir(dir).ok()?.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.join("scene.toml").is_file()).collect();
    cases.sort();
    cases.into_iter().next()
}

/// The prepared assembly at rest in its box, top wall at the measured height, servo holding the
/// scene's target stress.
pub fn load_prepared<D: Dim>(dir: &Path) -> Result<(Scene, Simulation<D>)> {
    let path = dir.join("summary.json");
    let summary = read_summary(&path)?;
    let bad = |field: &str, detail: String| BimixError::Input { what: format!("{} field `{field}`", path.display()), detail };
    if !(summary.sample_height_mm.is_finite() && summary.sample_height_mm > 0.0) {
        return Err(bad("sample_height_mm", format!("{} is not a positive length", summary.sample_height_mm)));
    }
    let (s, sim) = load_at_height::<D>(dir, summary.sample_height_mm * 1e-3)?;
    let b = s.box_.width.value() * 1e3;
    if !((summary.box_mm - b).abs() <= 1e-9 * b) {
        return Err(bad("box_mm", format!("{} differs from the scene's box.width ({b} mm)", summary.box_mm)));
    }
    let n_large = sim.particles.kind.iter().filter(|&&k| k == Kind::Large).count();
    let n_small = sim.particles.len() - n_large;
    if (summary.n_small, summary.n_large) != (n_small, n_large) {
        return Err(bad(
            "n_small, n_large",
            format!("{} and {} do not match particles.csv ({n_small} small, {n_large} large)", summary.n_small, summary.n_large),
        ));
    }
    Ok((s, sim))
}

/// The particles of `dir/particles.csv` in the box of `dir/scene.toml`, top wall at `height`.
pub fn load_at_height<D: Dim>(dir: &Path, height: f64) -> Result<(Scene, Simulation<D>)> {
    let s = load_scene(dir)?;
    if s.dim as usize != D::D {
        return Err(BimixError::Input { what: dir.display().to_string(), detail: format!("holds a {}D scene", s.dim) });
    }
    let rows = read_particles(&dir.join("particles.csv"))?;
    check_rows(&dir.join("particles.csv"), &s, &rows, height)?;
    let sim = simulation_from_rows::<D>(&s, &rows, s.box_.width.value(), height)?;
    Ok((s, sim))
}

/// A prepared assembly must be one the scene could have made: ids 0..n once each, radii from the
/// scene's size classes, every particle inside the box below the top wall (up to the overlap the
/// guard allows), and a top wall resting on the sample, not far above it.
fn check_rows(path: &Path, s: &Scene, rows: &[crate::io::ParticleRow], height: f64) -> Result<()> {
    let bad = |row: usize, detail: String| BimixError::Input { what: format!("{} row {row}", path.display()), detail };
    if rows.len() < 2 {
        return Err(BimixError::Input { what: path.display().to_string(), detail: format!("holds {} particles; a sample has at least 2", rows.len()) });
    }
    if rows.len() > crate::scene::MAX_PARTICLES {
        return Err(BimixError::Input { what: path.display().to_string(), detail: format!("holds {} particles, more than the limit {}", rows.len(), crate::scene::MAX_PARTICLES) });
    }
    let m = &s.mixture;
    let ds = m.d_small.value();
    let (r_lo, r_hi) = (0.5 * ds * (1.0 - m.deviation) * 0.999, 0.5 * m.alpha * ds * (1.0 + m.deviation) * 1.001);
    let width = s.box_.width.value();
    let h_coord = s.dim as usize - 1;
    let mut seen = vec![false; rows.len()];
    let mut top: f64 = 0.0;
    for (k, r) in rows.iter().enumerate() {
        let line = k + 1;
        if r.id >= rows.len() || std::mem::replace(&mut seen[r.id], true) {
            return Err(bad(line, format!("field `id`: {} is {} (ids are 0..{} once each)", r.id, if r.id >= rows.len() { "out of range" } else { "a duplicate" }, rows.len() - 1)));
        }
        if !(r_lo..=r_hi).contains(&r.radius) {
            return Err(bad(
                line,
                format!("field `radius`: {:.4e} m is outside the scene's sizes ({:.4e} to {:.4e} m)", r.radius, r_lo, r_hi),
            ));
        }
        let c = [r.x, r.y, r.z.unwrap_or(0.0)];
        let slack = s.guard.max_overlap_fraction * r.radius;
        for (axis, &x) in c.iter().enumerate().take(s.dim as usize) {
            let hi = if axis == h_coord { height } else { width };
            if !(x - r.radius >= -slack && x + r.radius <= hi + slack) {
                let name = ["x", "y", "z"][axis];
                return Err(bad(
                    line,
                    format!("field `{name}`: {x:.4e} m puts the particle (radius {:.3e} m) outside the box [0, {hi:.4e}] m", r.radius),
                ));
            }
        }
        top = top.max(c[h_coord] + r.radius);
    }
    // A top wall well above the sample holds no stress: a prepared sample touches it.
    if height > top + 2.0 * r_hi * 2.0 {
        return Err(BimixError::Input {
            what: path.display().to_string(),
            detail: format!("the top wall height (summary.json `sample_height_mm`, or run.json `sample_height_m`) {:.4e} m is far above the highest particle top ({top:.4e} m): not a compressed sample", height),
        });
    }
    Ok(())
}

/// The particles `rows` in a box `width` wide (square in 3D) with its top wall at `height`, with
/// the scene's model and the servo holding its target stress.
pub fn simulation_from_rows<D: Dim>(s: &Scene, rows: &[crate::io::ParticleRow], width: f64, height: f64) -> Result<Simulation<D>> {
    if let Some(r) = rows.iter().find(|r| D::D == 3 && r.z.is_none()) {
        return Err(BimixError::Input { what: "particles.csv".into(), detail: format!("row {} has no z", r.id) });
    }
    let particles = rows.iter().map(|r| (r.kind, r.radius, D::from_slice(&[r.x, r.y, r.z.unwrap_or(0.0)])));
    let mut sim = super::build::simulation_for::<D>(s, particles, width, height)?;
    sim.servo = Some(Servo {
        wall: TOP,
        target: s.compress.target_stress.value(),
        area: top_area(width, D::D),
        gain: s.compress.servo_gain,
        v_max: s.compress.max_wall_speed.value(),
    });
    Ok(sim)
}

/// What a peer driver reports beside its particles (run.json).
#[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
pub struct PeerRun {
    pub code: crate::code::Code,
    pub version: String,
    pub command: String,
    pub steps_deposit: u64,
    pub steps_compress: u64,
    pub dt_s: f64,
    pub stress_top_pa: f64,
    pub sample_height_m: f64,
    pub unbalanced_ratio: f64,
    pub wall_seconds: f64,
    pub threads: usize,
    /// LIGGGHTS and LAMMPS: the atom type of large particles in atoms.dump (2, or 1 with no small ones).
    #[serde(default)]
    pub large_type: Option<f64>,
}

/// Measure a peer's result folder (particles.csv, run.json, scene.toml) with bimix's code: the
/// contacts are found geometrically from the positions (overlap > 0), the same rule for every code.
pub fn measure_peer(dir: &Path) -> Result<crate::record::Summary> {
    let path = dir.join("run.json");
    let text = crate::io::read_text(&path)?;
    let run: PeerRun = serde_json::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
    let s = load_scene(dir)?;
    if !dir.join("particles.csv").exists() && dir.join("atoms.dump").exists() {
        let lt = run.large_type.unwrap_or(2.0) as i64;
        dump_to_particles(&dir.join("atoms.dump"), &dir.join("particles.csv"), s.dim, lt)?;
    }
    // A run by hand (not through bimix's runner, which times the process) has no wall time:
    // LIGGGHTS' or LAMMPS' own "Loop time" lines in the folder's log give the stepping time.
    let mut run = run;
    let log = dir.join(log_file(run.code));
    if run.wall_seconds < 0.0 {
        if let Some(t) = std::fs::read_to_string(&log).ok().and_then(|log| loop_time_total(&log)) {
            run.wall_seconds = t;
        }
    }
    if run.version == "log" {
        run.version = lammps_version(dir).unwrap_or(run.version);
    }
    crate::with_dim!(s.dim, D => measure_peer_in::<D>(dir, &run))
}

/// The log a LAMMPS-family run writes into its output folder (`-log`): log.lammps for LAMMPS,
/// log.liggghts otherwise.
pub fn log_file(code: crate::code::Code) -> &'static str {
    if code == crate::code::Code::Lammps {
        "log.lammps"
    } else {
        "log.liggghts"
    }
}

/// The version a LAMMPS log's first line names ("LAMMPS (29 Sep 2021 - Update 2)"): LAMMPS' decks
/// cannot print their own, so their run.json says "log".
pub fn lammps_version(dir: &Path) -> Option<String> {
    let log = std::fs::read_to_string(dir.join(log_file(crate::code::Code::Lammps))).ok()?;
    log.lines().find_map(|l| l.strip_prefix("LAMMPS (").and_then(|r| r.strip_suffix(')'))).map(str::to_string)
}

/// A LIGGGHTS log's "Loop time of T on N procs for M steps" lines, in order, as (T s, M).
pub fn loop_times(log: &str) -> Vec<(f64, u64)> {
    log.lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.trim().strip_prefix("Loop time of ")?.split_whitespace().collect();
            let t: f64 = w.first()?.parse().ok()?;
            let steps: u64 = w.get(w.iter().position(|x| *x == "for")? + 1)?.parse().ok()?;
            Some((t, steps))
        })
        .collect()
}

/// The sum of a LIGGGHTS log's loop times, s (None without any).
pub fn loop_time_total(log: &str) -> Option<f64> {
    let times = loop_times(log);
    (!times.is_empty()).then(|| times.iter().map(|t| t.0).sum())
}

fn measure_peer_in<D: Dim>(dir: &Path, run: &PeerRun) -> Result<crate::record::Summary> {
    let (s, mut sim) = load_at_height::<D>(dir, run.sample_height_m)?;
    sim.evaluate_forces();
    let n = sim.particles.len() as f64;
    let (mut summary, _) = crate::protocol::prepare::measure(&sim, &s, run.threads, run.steps_deposit, run.steps_compress, run.wall_seconds)?;
    summary.code = run.code;
    summary.version = run.version.clone();
    summary.dt_s = run.dt_s;
    summary.unbalanced_ratio = run.unbalanced_ratio;
    summary.particle_steps_per_second = n * (run.steps_deposit + run.steps_compress) as f64 / run.wall_seconds.max(1e-9);
    Ok(summary)
}

/// Convert a LIGGGHTS `write_dump ... custom id type radius x y z` file to particles.csv
/// (ids from 0; `large_type` is the type of the large particles).
pub fn dump_to_particles(dump: &Path, csv_path: &Path, dim: u32, large_type: i64) -> Result<()> {
    let text = std::fs::read_to_string(dump).map_err(|e| BimixError::io(dump, e))?;
    let bad = |d: String| BimixError::Input { what: dump.display().to_string(), detail: d };
    let start = text.find("ITEM: ATOMS").ok_or_else(|| bad("no ITEM: ATOMS section".into()))?;
    let mut lines = text[start..].lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split_whitespace().skip(2).collect();
    if header != ["id", "type", "radius", "x", "y", "z"] {
        return Err(bad(format!("columns {header:?}, expected id type radius x y z")));
    }
    let mut rows = Vec::new();
    for (k, l) in lines.enumerate() {
        let f: Vec<f64> = l.split_whitespace().map(|x| x.parse::<f64>()).collect::<std::result::Result<_, _>>().map_err(|e| bad(format!("line {k}: {e}")))?;
        if f.len() != 6 {
            return Err(bad(format!("line {k}: {} columns", f.len())));
        }
        rows.push(crate::io::ParticleRow {
            id: f[0] as usize - 1,
            kind: if f[1] as i64 == large_type { Kind::Large } else { Kind::Small },
            radius: f[2],
            x: f[3],
            y: f[4],
            z: if dim == 3 { Some(f[5]) } else { None },
        });
    }
    rows.sort_by_key(|r| r.id);
    crate::io::write_csv(csv_path, rows)
}

#[cfg(test)]
mod loop_time_tests {
    #[test]
    fn the_loop_times_of_a_log_add_up() {
        let log = "Setting up run ...\nLoop time of 0.5 on 1 procs for 100 steps with 449 atoms\nx\nLoop time of 0.25 on 1 procs for 100 steps with 449 atoms\n";
        assert_eq!(super::loop_time_total(log), Some(0.75));
        assert_eq!(super::loop_time_total("no run here\n"), None);
    }
}

/// What a peer's shear driver writes into run.json (lammps_inputs/shear.in).
#[derive(Clone, Debug, serde::Deserialize)]
pub struct PeerShearRun {
    pub code: crate::code::Code,
    pub version: String,
    pub steps_shear: u64,
    pub steps_per_row: u64,
    pub dt_s: f64,
    pub wall_seconds: f64,
    pub threads: usize,
}

/// Numbers of a whitespace-separated table, `#` comments skipped; `columns` per line.
fn read_table(path: &Path, columns: usize) -> Result<Vec<Vec<f64>>> {
    let text = crate::io::read_text(path)?;
    let bad = |line: usize, detail: String| BimixError::Input { what: format!("{}, line {line}", path.display()), detail };
    let mut rows = vec![];
    for (k, line) in text.lines().enumerate().filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty()) {
        let v: Vec<f64> = line.split_whitespace().map(|x| x.parse::<f64>().map_err(|e| bad(k + 1, format!("{x:?}: {e}")))).collect::<Result<_>>()?;
        if v.len() != columns {
            return Err(bad(k + 1, format!("{} columns, expected {columns}", v.len())));
        }
        rows.push(v);
    }
    Ok(rows)
}

/// Read a peer's direct shear test back into bimix's shear schema: the rows (the lower half's
/// and the upper half's x reactions averaged over each row, the lid's stress and height) and the
/// summary with bimix's peak rule (`protocol::shear::peak`). `dir` holds the driver's output
/// (export.json, run.json, shear_start.txt, shear_forces.txt, shear_heights.txt).
pub fn measure_peer_shear(dir: &Path) -> Result<crate::record::ShearOutcome> {
    use crate::record::ShearRow;
    let spec: crate::export::ExportSpec = read_json(&dir.join("export.json"))?;
    let mut run: PeerShearRun = read_json(&dir.join("run.json"))?;
    let sh = spec.shear.as_ref().ok_or_else(|| BimixError::invalid("export.json: shear", "absent", "not a shear export (bimix export --from DIR --shear-case K)"))?;
    if run.wall_seconds < 0.0 {
        if let Some(t) = std::fs::read_to_string(dir.join(log_file(run.code))).ok().and_then(|log| loop_time_total(&log)) {
            run.wall_seconds = t;
        }
    }
    if run.version == "log" {
        run.version = lammps_version(dir).unwrap_or(run.version);
    }
    let area = spec.top_area;
    let row = |step: f64, lower: f64, upper: f64, sigma: f64, height: f64| {
        let ratio = lower / area / sigma;
        ShearRow {
            step: step as u64,
            displacement_m: sh.speed * spec.dt * step,
            tau_pa: lower / area,
            tau_upper_pa: upper / area,
            sigma_pa: sigma,
            ratio,
            phi_deg: ratio.atan().to_degrees(),
            dilatancy_m: height - sh.height,
            porosity_bulk: 1.0 - sh.solid / (area * height),
        }
    };
    let start = read_table(&dir.join("shear_start.txt"), 5)?;
    let s0 = start.first().ok_or_else(|| BimixError::Input { what: dir.join("shear_start.txt").display().to_string(), detail: "empty".into() })?;
    let mut rows = vec![row(0.0, s0[1], s0[2], s0[3], s0[4])];
    let heights: std::collections::HashMap<u64, f64> = read_table(&dir.join("shear_heights.txt"), 2)?.into_iter().map(|v| (v[0] as u64, v[1])).collect();
    for v in read_table(&dir.join("shear_forces.txt"), 4)? {
        let h = *heights.get(&(v[0] as u64)).ok_or_else(|| BimixError::Input {
            what: dir.join("shear_heights.txt").display().to_string(),
            detail: format!("no lid height at step {}", v[0]),
        })?;
        if !(v[3].is_finite() && v[3] > 0.0) {
            return Err(BimixError::Unstable {
                step: v[0] as u64,
                particle: None,
                cause: crate::error::Instability::Servo,
                what: format!("{}: the top wall lost contact with the sample (vertical stress {:.1} Pa)", run.code, v[3]),
                advice: "Lower shear.speed or raise compress.max_wall_speed so the servo can follow".into(),
            });
        }
        rows.push(row(v[0], v[1], v[2], v[3], h));
    }
    let c = crate::protocol::shear::ShearContext {
        dim: spec.dim,
        alpha: spec.alpha,
        p_percent: spec.p_percent,
        seed: spec.seed,
        case: sh.case,
        friction: crate::model::FrictionTable { ll: spec.friction_ll, ls: spec.friction_ls, ss: spec.friction_ss, wall: spec.friction_wall },
        speed: sh.speed,
        displacement: sh.displacement,
        width: spec.box_width,
        sample_height_mm: sh.sample_height_mm,
        inertial: sh.inertial_number,
        max_inertial: sh.max_inertial_number,
        n_particles: spec.n_particles,
        dt: run.dt_s,
    };
    let summary = crate::protocol::shear::summarise(&c, &rows, run.code, (run.wall_seconds, run.threads), dir, run.version)?;
    Ok(crate::record::ShearOutcome { summary, rows })
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::io::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })
}
