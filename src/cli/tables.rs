//! The commands that run many cases: `sweep`, `tables`, `reproduce` (the reviewer's report) and
//! `render`.

use crate::error::{BimixError, Result};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct ReproduceArgs {
    #[arg(long, value_enum, default_value = "reduced")]
    pub(super) scale: crate::analysis::tables::Scale,
    /// Seeds per point of Tables 6 and 7.
    #[arg(long, default_value_t = 3)]
    pub(super) seeds: u64,
    /// A TOML plan (alphas, P grid, boxes, shear subset, Fig. 11 levels) instead of the
    /// scale's default; --scale and --seeds are then taken from it.
    #[arg(long)]
    pub(super) plan: Option<PathBuf>,
    /// Seeds whose assemblies Tables 4-5 shear (1: the paper's design; at most --seeds): Table 5's
    /// onset then gets an interval over the seeds.
    #[arg(long, default_value_t = 1)]
    pub(super) shear_seeds: u64,
    /// Cases run at a time.
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long, default_value = "out/report")]
    pub(super) out: PathBuf,
}

impl ReproduceArgs {
    pub(super) fn run(self) -> Result<()> {
        let ReproduceArgs { scale, seeds, plan, shear_seeds, jobs, out } = self;
        crate::protocol::thread_pool(jobs, "--jobs")?;
        let plan = match plan {
            Some(path) => crate::report::ReportPlan::from_toml(&crate::io::read_text(&path)?, &path)?,
            None => crate::report::ReportPlan { shear_seeds, ..crate::report::ReportPlan::for_scale(scale, seeds) },
        };
        let r = crate::report::reproduce(&plan, &out, jobs)?;
        let t = crate::report::verdict::tally(&r.judgements);
        println!(
            "report: {} of {} paper thresholds reproduced (inside bimix's one-run interval, itself within +-{:.0} points), {} differ, {} inconclusive; {:.0} s -> {}",
            t.reproduced,
            r.judgements.len(),
            crate::report::verdict::MARGIN_POINTS,
            t.differs,
            t.inconclusive,
            r.wall_seconds,
            out.join("REPORT.md").display()
        );
        println!("        the same page with its images inline: {}", out.join("report.html").display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct RenderArgs {
    #[arg(long)]
    pub(super) from: PathBuf,
    /// Output stem (default: FROM/render).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
}

impl RenderArgs {
    pub(super) fn run(self) -> Result<()> {
        let RenderArgs { from, out } = self;
        let stem = out.unwrap_or_else(|| from.join("render"));
        crate::report::render::render(&from, &stem)?;
        println!("-> {}.png, {}.svg", stem.display(), stem.display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct SweepArgs {
    /// The case; `--p` a list of P, `--seed` the first seed.
    #[command(flatten)]
    pub(super) case: super::case::CaseArgs,
    /// Seeds per P (seed, seed + 1, ...).
    #[arg(long, default_value_t = 1)]
    pub(super) seeds: u64,
    #[arg(long, default_value = "out/sweep")]
    pub(super) out: PathBuf,
    #[arg(long)]
    pub(super) scene: Option<PathBuf>,
    /// List the cases (index, P, seed, folder, finished) and exit.
    #[arg(long)]
    pub(super) plan: bool,
    /// Run only case K (e.g. from a Slurm array task), then exit.
    #[arg(long = "case")]
    pub(super) case_index: Option<usize>,
    /// Cases run at once (each on --threads threads).
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long, default_value_t = 1)]
    pub(super) threads: usize,
}

impl SweepArgs {
    pub(super) fn run(self, spec: Option<crate::sweep::SweepSpec>) -> Result<()> {
        let SweepArgs { out, plan, case_index, jobs, threads, .. } = self;
        let spec = spec.expect("a sweep has a sweep spec");
        let cases = spec.cases();
        if plan {
            println!("index,p_percent,seed,folder,finished");
            for c in &cases {
                let done = spec.finished(&out, c)?.is_some();
                println!("{},{},{},{},{}", c.index, c.p_percent, c.seed, spec.case_dir(&out, c).display(), done);
            }
            return Ok(());
        }
        if let Some(k) = case_index {
            let c = cases.get(k).ok_or_else(|| {
                BimixError::invalid("--case", k, &format!("the sweep has cases 0..{}", cases.len().saturating_sub(1)))
            })?;
            spec.claim(&out)?;
            let reused = spec.finished(&out, c)?.is_some();
            let m = spec.run_case(&out, c, threads)?;
            let how = if reused { format!(" (reused: already finished in {})", spec.case_dir(&out, c).display()) } else { String::new() };
            println!("case {k}: P {}% seed {}: porosity {:.4}, ZL {:.3}{how}", c.p_percent, c.seed, m.porosity, m.zl);
            return Ok(());
        }
        let rows = spec.run(&out, jobs, threads, "sweep")?;
        println!("{} cases -> {}", rows.len(), out.join("curves.csv").display());
        for c in crate::sweep::curves::mean_curve(&rows) {
            println!(
                "P {:5.1}%: porosity {:.4} +- {:.4}, ZL {:.3} +- {:.3}, Z {:.3} ({} seeds)",
                c.p_percent, c.porosity, c.porosity_std, c.zl, c.zl_std, c.z, c.seeds
            );
        }
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct TablesArgs {
    /// 4 or 5 (2D direct shear), 6 (2D thresholds) or 7 (3D thresholds).
    #[arg(long)]
    pub(super) table: crate::quantity::Table,
    #[arg(long, value_enum, default_value = "reduced")]
    pub(super) scale: crate::analysis::tables::Scale,
    /// Seeds per point (Tables 4-5: the assemblies of seeds 1..N are sheared, and Table 5's onset
    /// gets an interval over them; 1 is the paper's design).
    #[arg(long, default_value_t = 1)]
    pub(super) seeds: u64,
    /// Restrict to some of the table's alphas (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub(super) alphas: Option<Vec<f64>>,
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
}

impl TablesArgs {
    pub(super) fn run(self) -> Result<()> {
        let TablesArgs { table, scale, seeds, alphas, jobs, out } = self;
        let scale_name = format!("{scale:?}").to_lowercase();
        let r = if table.is_shear() {
            // Tables 4-6 share the 2D assemblies: Table 6's folder by default. --seeds N shears
            // the assemblies of seeds 1..N (1: the paper's design).
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/table6_{scale_name}")));
            let plan = crate::analysis::tables::TablePlan::new(crate::quantity::Table::Six, scale, seeds, alphas.as_deref())?;
            let both = crate::analysis::shear_tables::run_shear_tables(&plan, None, seeds, &out, jobs)?;
            let r = if table == crate::quantity::Table::Four { both.table4 } else { both.table5 };
            println!("-> {}", out.join(format!("table{table}.md")).display());
            r
        } else {
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/table{table}_{scale_name}")));
            let plan = crate::analysis::tables::TablePlan::new(table, scale, seeds, alphas.as_deref())?;
            let r = crate::analysis::tables::run_table(table, &plan, &out, jobs)?;
            println!("-> {}", out.join(format!("table{table}.md")).display());
            r
        };
        println!("{}", r.markdown);
        Ok(())
    }
}

