//! The commands on one case: `prepare`, `shear`, `measure`, `scene`, `export`, and `demo`.

use super::case::CaseArgs;
use super::progress::with_progress;
use crate::error::{BimixError, Result};
use crate::protocol::{prepare::prepare, Monitor};
use crate::scene::Scene;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct DemoArgs {
    #[arg(long, default_value = "out/demo")]
    pub(super) out: PathBuf,
}

impl DemoArgs {
    pub(super) fn run(self) -> Result<()> {
        let DemoArgs { out } = self;
        for (dim, alpha, b) in [(2u32, 2.0, Some(40.0)), (3, 1.4, None)] {
            let case = CaseArgs { dim: Some(dim), alpha: Some(alpha), p: vec![50.0], box_mm: b, kn: None, seed: None, set: vec![] };
            let dir = out.join(format!("{dim}d_alpha{alpha}_p50"));
            eprintln!("demo: bimix prepare --dim {dim} --alpha {alpha} --p 50{}", b.map(|b| format!(" --box-mm {b}")).unwrap_or_default());
            prepare_case(&case.scene(None)?, 0, &dir, true)?;
        }
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct ExportArgs {
    #[arg(long, value_enum)]
    pub(super) to: crate::code::Peer,
    /// Export a prepared assembly (a `prepare` output folder) instead of a generated cloud.
    #[arg(long)]
    pub(super) from: Option<PathBuf>,
    /// With --from: export the direct shear test of Table 2's case (1-4) on the prepared
    /// assembly (the split box, the case's friction, the shear's timestep), for the peers'
    /// shear drivers (lammps_inputs/shear.in, yade_scripts/shear.py).
    #[arg(long = "shear-case", requires = "from")]
    pub(super) shear_case: Option<u32>,
    /// With --shear-case: the shear displacement in mm (default: shear.displacement_fraction x B).
    #[arg(long = "displacement-mm", requires = "shear_case")]
    pub(super) displacement_mm: Option<f64>,
    #[command(flatten)]
    pub(super) case: CaseArgs,
    #[arg(long)]
    pub(super) scene: Option<PathBuf>,
    #[arg(long, default_value = "out/export")]
    pub(super) out: PathBuf,
}

impl ExportArgs {
    pub(super) fn run(self) -> Result<()> {
        let ExportArgs { to, from, shear_case, displacement_mm, case, scene, out } = self;
        let spec = match from {
            Some(dir) => {
                if case.dim.is_some() || case.alpha.is_some() || !case.p.is_empty() || scene.is_some() {
                    return Err(BimixError::invalid("--from", dir.display(), "takes the scene from the folder: drop --dim/--alpha/--p/--scene"));
                }
                match shear_case {
                    Some(k) => crate::export::export_for_shear(&dir, to, k, displacement_mm.map(|d| d * 1e-3), &out)?,
                    None => crate::export::export_prepared(&dir, to, &out)?,
                }
            }
            None => crate::export::export_scene(&case.scene(scene.as_ref())?, to, &out)?,
        };
        println!("exported {} particles for {} -> {}", spec.n_particles, to, out.display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct ShearArgs {
    /// The `prepare` output folder.
    #[arg(long)]
    pub(super) from: PathBuf,
    /// Table 2 case: 1 (fLL 0.5 fLS 0.5 fSS 1), 2 (all 1), 3 (1, 0.5, 0.5), 4 (all 0.5).
    #[arg(long)]
    pub(super) case: u32,
    /// Shear displacement in mm (default: shear.displacement_fraction x B of the scene).
    #[arg(long = "displacement-mm")]
    pub(super) displacement_mm: Option<f64>,
    #[arg(long, default_value_t = 0)]
    pub(super) threads: usize,
    /// Output folder (default: FROM/shear_caseK).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
}

impl ShearArgs {
    pub(super) fn run(self) -> Result<()> {
        let ShearArgs { from, case, displacement_mm, threads, out } = self;
        let out = out.unwrap_or_else(|| from.join(format!("shear_case{case}")));
        let o = with_progress(|bar| crate::protocol::shear::shear_prepared(&from, case, displacement_mm.map(|d| d * 1e-3), threads, bar))?;
        crate::io::write_shear(&out, &o)?;
        let m = &o.summary;
        for w in &m.warnings {
            eprintln!("warning: {w}");
        }
        println!("{} -> {}", m.headline(), out.display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct MeasureArgs {
    #[arg(long)]
    pub(super) from: PathBuf,
}

impl MeasureArgs {
    pub(super) fn run(self) -> Result<()> {
        let MeasureArgs { from } = self;
        if from.join("shear_forces.txt").exists() {
            // A peer's direct shear test (lammps_inputs/shear.in): shear.csv and summary.json as `bimix shear` writes them.
            let o = crate::protocol::load::measure_peer_shear(&from)?;
            crate::io::write_shear(&from, &o)?;
            println!("{}: {} -> {}", o.summary.code, o.summary.headline(), from.join("summary.json").display());
            return Ok(());
        }
        let m = crate::protocol::load::measure_peer(&from)?;
        crate::io::write_atomic(&from.join("summary.json"), serde_json::to_string_pretty(&m).unwrap().as_bytes())?;
        println!("{}: porosity {:.4}, Z {:.3}, ZL {:.3}, stress {:.1} kPa -> {}", m.code, m.porosity, m.z, m.zl, m.stress_top_pa / 1e3, from.join("summary.json").display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct SceneArgs {
    #[command(flatten)]
    pub(super) case: CaseArgs,
}

impl SceneArgs {
    pub(super) fn run(self) -> Result<()> {
        let SceneArgs { case } = self;
        print!("{}", case.scene(None)?.to_toml());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct PrepareArgs {
    #[command(flatten)]
    pub(super) case: CaseArgs,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub(super) threads: usize,
    /// Output folder.
    #[arg(long, default_value = "out/prepare")]
    pub(super) out: PathBuf,
    /// A TOML scene with every parameter; flags override it.
    #[arg(long)]
    pub(super) scene: Option<PathBuf>,
    /// Also write OUT/trace.csv: what every stage criterion saw at each check (unbalanced
    /// ratio, floating fraction, top speed, kinetic energy, pile top, wall stress).
    #[arg(long)]
    pub(super) trace: bool,
}

impl PrepareArgs {
    pub(super) fn run(self) -> Result<()> {
        let PrepareArgs { case, threads, out, scene, trace } = self;
        prepare_case(&case.scene(scene.as_ref())?, threads, &out, trace)?;
        Ok(())
    }
}

pub(super) fn prepare_case(s: &Scene, threads: usize, out: &std::path::Path, trace: bool) -> Result<()> {
    let (p, rows) = with_progress(|bar| {
        let recorder = crate::protocol::Trace::new(bar);
        let monitor: &dyn Monitor = if trace { &recorder } else { bar };
        Ok((prepare(s, threads, monitor)?, recorder.take()))
    })?;
    // A folder that held an earlier case gets none of its files mixed with this one's (its old
    // render or shear tests beside the new packing), and is told so.
    let removed = crate::io::clear_case(out)?;
    if !removed.is_empty() {
        eprintln!("prepare: {} held an earlier case; removed its files first: {}", out.display(), removed.join(", "));
    }
    if trace {
        // Before summary.json, whose presence marks a finished case.
        crate::io::write_trace(&out.join("trace.csv"), &rows)?;
    }
    crate::io::write_prepared(out, &p)?;
    let m = &p.summary;
    println!("{} -> {}", m.headline(), out.display());
    Ok(())
}

