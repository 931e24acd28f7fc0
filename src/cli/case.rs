//! The flags that make one case (a scene from a file, the defaults of (dim, alpha, P), overrides),
//! and what every command checks of the folders its flags name.

use crate::error::{BimixError, Result};
use crate::scene::{CaseOptions, Scene};
use std::path::PathBuf;

/// `--dim`'s value: 2 (disks) or 3 (spheres), anything else refused saying so (clap's own
/// message for `-1` was "-1 is not in 0..=4294967295").
pub(super) fn dimension(s: &str) -> std::result::Result<u32, String> {
    match s.trim() {
        "2" => Ok(2),
        "3" => Ok(3),
        _ => Err(format!("{s} is not a dimension: 2 (disks) or 3 (spheres)")),
    }
}

#[derive(clap::Args, Clone)]
pub(super) struct CaseArgs {
    #[arg(long, value_parser = dimension)]
    pub(super) dim: Option<u32>,
    /// Size ratio DL/DS.
    #[arg(long)]
    pub(super) alpha: Option<f64>,
    /// Large content by mass, percent (`sweep`: a comma-separated list, default 0,10,...,100).
    #[arg(long, value_delimiter = ',')]
    pub(super) p: Vec<f64>,
    /// Box side B in mm.
    #[arg(long = "box-mm")]
    pub(super) box_mm: Option<f64>,
    /// Particle normal stiffness in N/m (replaces the 3D 4 Ec R rule).
    #[arg(long)]
    pub(super) kn: Option<f64>,
    /// Seed of the random streams (`sweep`: the first of --seeds).
    #[arg(long)]
    pub(super) seed: Option<u64>,
    /// Change one scene field, `field.path=value` as `bimix scene` names it (repeatable),
    /// applied before the scene is validated, e.g. `--set measure.clearance_large_diameters=1.5`.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub(super) set: Vec<String>,
}

impl CaseArgs {
    /// These flags, each missing one taken from `d`.
    pub(super) fn or(self, d: &CaseOptions) -> CaseArgs {
        CaseArgs {
            dim: self.dim.or(d.dim),
            alpha: self.alpha.or(d.alpha),
            p: if self.p.is_empty() { d.p_percent.into_iter().collect() } else { self.p },
            box_mm: self.box_mm.or(d.box_mm),
            kn: self.kn.or(d.kn),
            seed: self.seed.or(d.seed),
            set: self.set,
        }
    }

    pub(super) fn scene(&self, file: Option<&PathBuf>) -> Result<Scene> {
        let base = match file {
            Some(f) => Some(crate::io::read_text(f).and_then(|t| Scene::from_toml(&t)).map_err(|e| with_flag("--scene", e))?),
            None => None,
        };
        if self.p.len() > 1 {
            let list = self.p.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(",");
            return Err(BimixError::invalid("--p", list, "takes one value here (a list of P is for `bimix sweep`)"));
        }
        let case = CaseOptions { dim: self.dim, alpha: self.alpha, p_percent: self.p.first().copied(), box_mm: self.box_mm, kn: self.kn, seed: self.seed };
        let patch = self.set.iter().map(|a| crate::scene::patch::Assignment::parse(a)).collect::<Result<Vec<_>>>()?;
        Scene::for_case_with(base, &case, "--", &patch)
    }
}

/// An error about the file or folder a flag named, said with the flag.
pub(super) fn with_flag(flag: &str, e: BimixError) -> BimixError {
    BimixError::Input { what: format!("`{flag}`"), detail: e.to_string() }
}

/// An output folder must be a folder we can write: refuse a file (`--out /dev/null`) or an
/// unwritable place before the run, not after it.
pub(super) fn check_out(flag: &str, dir: &std::path::Path) -> Result<()> {
    let not_folder = |p: &std::path::Path| with_flag(flag, BimixError::Input { what: p.display().to_string(), detail: "exists and is not a folder".into() });
    // The folder itself, or the nearest part of its path that exists (nothing is created here).
    let mut probe = dir.to_path_buf();
    while !probe.exists() {
        match probe.parent() {
            Some(p) if !p.as_os_str().is_empty() => probe = p.to_path_buf(),
            _ => {
                probe = PathBuf::from(".");
                break;
            }
        }
    }
    if !probe.is_dir() {
        return Err(not_folder(&probe));
    }
    tempfile::NamedTempFile::new_in(&probe).map(drop).map_err(|e| with_flag(flag, BimixError::io(&probe, e)))
}

