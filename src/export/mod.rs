//! Exporters: the scene exactly as bimix sees it, for YADE, LIGGGHTS and LAMMPS.
//!
//! An export folder holds `export.json` (every number a driver needs, SI, contact stiffnesses as
//! contact values), `particles.csv` (the generated cloud, bimix's ids), `scene.toml` (the bimix
//! scene, for the record) and, for LIGGGHTS and LAMMPS, `particles.data` and `vars.in` (LIGGGHTS also
//! `top.stl`). The drivers in `yade_scripts/`, `liggghts_inputs/` and `lammps_inputs/` read these and write `particles.csv`, `contacts.csv` and
//! `run.json`; `bimix measure` turns them into `summary.json` with bimix's own measurement code.

pub mod lmp;
mod spec;

pub use spec::{ExportSpec, ShearExport, WallSpec};

use crate::code::Peer;
use crate::dim::Dim;
use crate::engine::Simulation;
use crate::error::Result;
use crate::io::results::particle_rows;
use crate::io::write_atomic;
use crate::protocol::build::build;
use crate::record::Assembly;
use crate::scene::Scene;
use std::path::Path;


/// Write the generated (not yet deposited) scene for `code` into `out`.
pub fn export_scene(s: &Scene, code: Peer, out: &Path) -> Result<ExportSpec> {
    crate::with_dim!(s.dim, D => export_in::<D>(s, code, out))
}

/// Write a prepared assembly (a `prepare` output folder: scene.toml, particles.csv, summary.json)
/// for `code`: the particles where `prepare` left them, the box with its top wall at the measured
/// height. The drivers then run the same stages from there (deposition ends at once, compression
/// re-equilibrates), which is how the peers measure bimix's own packing.
pub fn export_prepared(dir: &Path, code: Peer, out: &Path) -> Result<ExportSpec> {
    export_prepared_as(dir, code, out, false)
}

/// `export_prepared` for the race (`bimix bench --vs`): the lid stays fixed where it is, so the
/// LIGGGHTS box ends just above it instead of leaving headroom for a released packing.
pub fn export_prepared_for_race(dir: &Path, code: Peer, out: &Path) -> Result<ExportSpec> {
    export_prepared_as(dir, code, out, true)
}

/// Write a prepared assembly with the direct shear test of Table 2's `case` for `code`: the split
/// box, the case's friction and the shear's timestep exactly as `bimix shear --from DIR` sets
/// them up (`protocol::shear::shear_start`); `displacement` (m) replaces the scene's.
pub fn export_for_shear(dir: &Path, code: Peer, case: u32, displacement: Option<f64>, out: &Path) -> Result<ExportSpec> {
    use crate::protocol::shear;
    if let Some(why) = code.no_shear_driver() {
        // No driver would read it.
        return Err(crate::error::BimixError::invalid("--to", code, &format!("has no direct shear driver ({why}): --to lammps or --to yade")));
    }
    let friction = shear::table2_case(case)?;
    let s = crate::protocol::load::load_scene(dir)?;
    crate::with_dim!(s.dim, D => {
        let start = shear::shear_start::<D>(dir, friction, displacement)?;
        let mut spec = ExportSpec::of(&start.scene, &start.sim, code)?;
        (spec.friction_ll, spec.friction_ls, spec.friction_ss, spec.friction_wall) = (friction.ll, friction.ls, friction.ss, friction.wall);
        let (steps_per_row, steps) = shear::step_counts(&start.setup, start.sim.dt);
        spec.prepared = true;
        spec.shear = Some(ShearExport {
            case,
            split: start.setup.split,
            speed: start.setup.speed,
            displacement: start.setup.displacement,
            flange: shear::flange_length(&start.sim, start.setup.displacement),
            steps_per_row,
            steps,
            height: start.sim.walls[crate::protocol::build::TOP].position(),
            sample_height_mm: start.prepared.sample_height_mm,
            solid: start.solid(),
            inertial_number: start.inertial,
            max_inertial_number: start.scene.shear.max_inertial_number,
        });
        write_spec(&start.scene, &start.sim, spec, code, out, false)
    })
}

fn export_prepared_as(dir: &Path, code: Peer, out: &Path, race: bool) -> Result<ExportSpec> {
    let s = crate::protocol::load::load_scene(dir)?;
    crate::with_dim!(s.dim, D => {
        let (s, sim) = crate::protocol::load::load_prepared::<D>(dir)?;
        write_export(&s, &sim, code, out, true, race)
    })
}

fn export_in<D: Dim>(s: &Scene, code: Peer, out: &Path) -> Result<ExportSpec> {
    let sim = build::<D>(s)?;
    write_export(s, &sim, code, out, false, false)
}

fn write_export<D: Dim>(s: &Scene, sim: &Simulation<D>, code: Peer, out: &Path, prepared: bool, race: bool) -> Result<ExportSpec> {
    let mut spec = ExportSpec::of(s, sim, code)?;
    spec.prepared = prepared;
    write_spec(s, sim, spec, code, out, race)
}

fn write_spec<D: Dim>(s: &Scene, sim: &Simulation<D>, spec: ExportSpec, code: Peer, out: &Path, race: bool) -> Result<ExportSpec> {
    let a = Assembly::of(sim, vec![]);
    crate::io::write_csv(&out.join("particles.csv"), particle_rows(&a))?;
    write_atomic(&out.join("scene.toml"), s.to_toml().as_bytes())?;
    if matches!(code, Peer::Liggghts | Peer::Lammps) {
        lmp::write_inputs(&spec, code, &a, out, race)?;
    }
    write_atomic(&out.join("export.json"), serde_json::to_string_pretty(&spec).expect("serialises").as_bytes())?;
    Ok(spec)
}
