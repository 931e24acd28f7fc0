//! What a report covers: the tables' alphas, seeds, P grid, boxes and the shear tests, checked
//! before anything runs.

use crate::analysis::tables::{paper_p_grid, Scale, TablePlan};
use crate::error::{BimixError, Result};
use crate::quantity::Table;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a report covers. `ReportPlan::for_scale` is the default; a TOML file (`--plan`) can
/// narrow it (the tests' tiny plan: two alphas, three P, one seed, small boxes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportPlan {
    pub scale: Scale,
    /// Seeds per point of Tables 6 and 7.
    pub seeds: u64,
    pub table6_alphas: Vec<f64>,
    pub table7_alphas: Vec<f64>,
    /// P grid of the sweeps (% by mass).
    pub p_percent: Vec<f64>,
    /// One box side (mm) for every 2D / 3D alpha instead of the scale's, and the circle clearance
    /// (large diameters) that goes with it.
    #[serde(default)]
    pub box_2d_mm: Option<f64>,
    #[serde(default)]
    pub box_3d_mm: Option<f64>,
    #[serde(default)]
    pub clearance_large_diameters: Option<f64>,
    /// Tables 4-5: the alphas and P whose seed-1 assemblies are sheared (four cases each).
    pub shear_alphas: Vec<f64>,
    pub shear_p: Vec<f64>,
    /// Tables 4-5: the seeds 1..=shear_seeds whose assemblies are sheared (1: the paper's design;
    /// 1 in plans written before it existed).
    #[serde(default = "one_seed")]
    pub shear_seeds: u64,
    /// Fig. 11: the alpha (the paper: 5) and the P levels pictured.
    pub render_alpha: f64,
    pub render_p: Vec<f64>,
}

fn one_seed() -> u64 {
    1
}

impl ReportPlan {
    /// Every alpha of Tables 6 and 7 on the paper's P grid; Tables 4-5 on a subset (alpha 2,
    /// six P: 24 shear tests) unless the scale is the paper's (alpha 2 and 5, every P).
    pub fn for_scale(scale: Scale, seeds: u64) -> ReportPlan {
        let (shear_alphas, shear_p) = match scale {
            Scale::Reduced => (vec![2.0], vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]),
            Scale::Paper => (vec![2.0, 5.0], paper_p_grid()),
        };
        ReportPlan {
            scale,
            seeds,
            table6_alphas: crate::analysis::tables::alphas(Table::Six).to_vec(),
            table7_alphas: crate::analysis::tables::alphas(Table::Seven).to_vec(),
            p_percent: paper_p_grid(),
            box_2d_mm: None,
            box_3d_mm: None,
            clearance_large_diameters: None,
            shear_alphas,
            shear_p,
            shear_seeds: 1,
            render_alpha: 5.0,
            render_p: vec![0.0, 20.0, 40.0, 70.0, 80.0, 100.0],
        }
    }

    pub fn from_toml(text: &str, path: &Path) -> Result<ReportPlan> {
        let plan: ReportPlan = toml::from_str(text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
        plan.check()?;
        Ok(plan)
    }

    pub(super) fn check(&self) -> Result<()> {
        if !(1..=1000).contains(&self.seeds) {
            return Err(BimixError::invalid("seeds", self.seeds, "must lie in [1, 1000]"));
        }
        if self.p_percent.len() < 2 || self.p_percent.iter().any(|p| !(0.0..=100.0).contains(p)) || self.p_percent.windows(2).any(|w| w[0] >= w[1]) {
            return Err(BimixError::invalid("p_percent", format!("{:?}", self.p_percent), "needs at least two increasing values in [0, 100]"));
        }
        for (field, list, table) in [("table6_alphas", &self.table6_alphas, Table::Six), ("table7_alphas", &self.table7_alphas, Table::Seven)] {
            if let Some(a) = list.iter().find(|a| !crate::analysis::tables::alphas(table).contains(a)) {
                return Err(BimixError::invalid(field, a, &format!("Table {table} covers alpha {:?}", crate::analysis::tables::alphas(table))));
            }
        }
        if let Some(a) = self.shear_alphas.iter().find(|a| !self.table6_alphas.contains(a)) {
            return Err(BimixError::invalid("shear_alphas", a, "shears Table 6's assemblies: list the alpha in table6_alphas too"));
        }
        if !(1..=self.seeds).contains(&self.shear_seeds) {
            return Err(BimixError::invalid("shear_seeds", self.shear_seeds, &format!("shears prepared assemblies: 1 to seeds ({})", self.seeds)));
        }
        if let Some(p) = self.shear_p.iter().chain(&self.render_p).find(|p| !self.p_percent.contains(p)) {
            return Err(BimixError::invalid("shear_p / render_p", p, "must be one of p_percent"));
        }
        Ok(())
    }

    pub(super) fn table_plan(&self, table: Table) -> TablePlan {
        let (alphas, box_mm) = if table.dim() == 2 { (&self.table6_alphas, self.box_2d_mm) } else { (&self.table7_alphas, self.box_3d_mm) };
        TablePlan {
            scale: self.scale,
            seeds: self.seeds,
            alphas: alphas.clone(),
            p_percent: self.p_percent.clone(),
            box_mm,
            clearance_large_diameters: box_mm.and(self.clearance_large_diameters),
        }
    }
}
