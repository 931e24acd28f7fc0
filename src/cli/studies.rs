//! The method studies: `tradeoff`, `methods`, `equivalence`, `deviations`, `convergence`, `steps`, `stability`.

use super::case::CaseArgs;
use super::progress::with_progress;
use crate::error::{BimixError, Result};
use crate::scene::Scene;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct TradeoffArgs {
    #[command(flatten)]
    pub(super) case: CaseArgs,
    /// Start from this scene file instead of the defaults.
    #[arg(long)]
    pub(super) scene: Option<PathBuf>,
    #[arg(long, default_value_t = 5)]
    pub(super) seeds: u64,
    /// Only these families (protocol, gravity, wall speed, timestep, tolerance, stiffness, damping,
    /// skin, box, mass, threads, density scale; and "table 1 box", which runs only when named).
    #[arg(long, value_delimiter = ',')]
    pub(super) families: Vec<String>,
    /// Also shear each sample with this Table 2 case and compare phi_max.
    #[arg(long = "shear-case")]
    pub(super) shear_case: Option<u32>,
    /// Put these peer codes (yade, liggghts) on the chart: the same case, their full protocol.
    #[arg(long, value_delimiter = ',')]
    pub(super) peers: Vec<crate::code::Code>,
    /// One-thread runs at a time, each on its own core (the 2-thread row runs afterwards, alone).
    /// Costs measured beside another run read a few per cent slower than alone.
    #[arg(long, default_value_t = 1)]
    pub(super) jobs: usize,
    #[arg(long, default_value = "out/tradeoff")]
    pub(super) out: PathBuf,
}

impl TradeoffArgs {
    pub(super) fn run(self) -> Result<()> {
        let TradeoffArgs { mut case, scene, seeds, families, shear_case, peers, jobs, out } = self;
        use crate::studies::tradeoff as tr;
        if scene.is_none() {
            case = case.or(&tr::default_case());
        }
        let base = case.scene(scene.as_ref())?;
        let opts = tr::TradeoffOptions { base, seeds, families, shear_case, peers: crate::code::Code::peers(&peers), jobs, out: out.clone() };
        opts.check()?;
        let rows = with_progress(|bar| tr::tradeoff(&opts, bar))?;
        print!("{}", tr::table_text(&rows));
        println!("-> {}/tradeoff.csv, tradeoff_zl.png, tradeoff_porosity.png", out.display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct MethodsArgs {
    #[arg(long, default_value = "out/methods")]
    pub(super) out: PathBuf,
    /// Peer codes for the chart and the race (empty: bimix only).
    #[arg(long, value_delimiter = ',', default_value = "yade,liggghts")]
    pub(super) peers: Vec<crate::code::Code>,
}

impl MethodsArgs {
    pub(super) fn run(self) -> Result<()> {
        let MethodsArgs { out, peers } = self;
        let peers = crate::code::Code::peers(&peers);
        with_progress(|bar| {
            crate::studies::stability::stability_map(&out.join("stability"), bar)?;
            use crate::studies::equivalence as eq;
            let protocols = [eq::Protocol::parse("legacy")?, eq::Protocol::parse("default")?];
            crate::studies::steps::run(&out.join("steps"), &protocols)?;
            let [legacy, default] = protocols;
            eq::run(&eq::Options { cases: eq::standard_cases(), baseline: legacy, candidates: vec![default], seeds: 16, jobs: 2, out: out.join("equivalence") })?;
            let base = Scene::for_case(None, &crate::studies::tradeoff::default_case(), "--")?;
            let t = crate::studies::tradeoff::TradeoffOptions { base, seeds: 5, families: vec![], shear_case: Some(2), peers: peers.clone(), jobs: 1, out: out.join("tradeoff") };
            crate::studies::tradeoff::tradeoff(&t, bar)?;
            if !peers.is_empty() {
                let r = crate::bench::race::RaceOptions { scenes: crate::bench::race::default_scenes(), peers: peers.clone(), threads: vec![1, 2], steps: 2000, repeats: 3, out: out.join("bench"), processes_exe: std::env::current_exe().ok() };
                crate::bench::race::race(&r, bar)?;
            }
            for t in [1, 2] {
                crate::bench::scaling::scaling(&out.join("bench").join(format!("scaling_t{t}")), &out.join("bench"), t, 3, bar)?;
            }
            Ok(())
        })?;
        println!("-> {}: stability/, steps/, equivalence/, tradeoff/, bench/bench.md, bench/scaling_t1/, bench/scaling_t2/", out.display());
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct EquivalenceArgs {
    /// Case labels or prefixes: 2d_a2_p50_b40, 2d_a9.5_p70_b64, 3d_a1.4_p50_b13 (default: all), or any case written as {dim}d_a{alpha}_p{P}_b{box mm} (default scene).
    #[arg(long, value_delimiter = ',')]
    pub(super) cases: Vec<String>,
    #[arg(long, default_value = "legacy")]
    pub(super) baseline: String,
    /// Repeatable.
    #[arg(long, default_values_t = vec!["default".to_string()])]
    pub(super) candidate: Vec<String>,
    #[arg(long, default_value_t = 8)]
    pub(super) seeds: u64,
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long, default_value = "out/equivalence")]
    pub(super) out: PathBuf,
}

impl EquivalenceArgs {
    pub(super) fn run(self) -> Result<()> {
        let EquivalenceArgs { cases, baseline, candidate, seeds, jobs, out } = self;
        use crate::studies::equivalence as eq;
        let o = eq::Options {
            cases: eq::select_cases(&cases)?,
            baseline: eq::Protocol::parse(&baseline)?,
            candidates: candidate.iter().map(|c| eq::Protocol::parse(c)).collect::<Result<_>>()?,
            seeds,
            jobs,
            out: out.clone(),
        };
        eq::run(&o)?;
        print!("{}", std::fs::read_to_string(out.join("equivalence.md")).map_err(|e| BimixError::io(out.join("equivalence.md"), e))?);
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct DeviationsArgs {
    /// Run readings to run now (default: all): default, kn_x10, kn_x100, kn_per_mm,
    /// friction_servo, friction_after, size_sd, size_mass_uniform, size_normal, mass_sphere,
    /// box_table1.
    #[arg(long, value_delimiter = ',')]
    pub(super) readings: Vec<String>,
    #[arg(long, default_value_t = 3)]
    pub(super) seeds: u64,
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long, default_value = "out/deviations")]
    pub(super) out: PathBuf,
}

impl DeviationsArgs {
    pub(super) fn run(self) -> Result<()> {
        let DeviationsArgs { readings, seeds, jobs, out } = self;
        let o = crate::studies::deviations::Options { out, seeds, readings, jobs };
        let outcome = crate::studies::deviations::run(&o)?;
        print!("{}", outcome.markdown);
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct ConvergenceArgs {
    /// Seeds per box (at least 2).
    #[arg(long, default_value_t = 3)]
    pub(super) seeds: u64,
    /// Only these tables (6: 2D, 7: 3D) of the default boxes.
    #[arg(long, value_delimiter = ',')]
    pub(super) tables: Vec<crate::quantity::Table>,
    /// Only these alphas of the default boxes.
    #[arg(long, value_delimiter = ',')]
    pub(super) alphas: Vec<f64>,
    /// Boxes instead of the defaults, each `table:alpha:box_mm:clearance_DL` (e.g. `6:5:80:4`).
    #[arg(long, value_delimiter = ',')]
    pub(super) points: Vec<String>,
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long, default_value = "out/convergence")]
    pub(super) out: PathBuf,
}

impl ConvergenceArgs {
    pub(super) fn run(self) -> Result<()> {
        use crate::studies::convergence::{default_points, run, BoxPoint};
        let ConvergenceArgs { seeds, tables, alphas, points, jobs, out } = self;
        let mut list = if points.is_empty() {
            default_points()
        } else {
            points.iter().map(|t| parse_point(t)).collect::<Result<Vec<BoxPoint>>>()?
        };
        list.retain(|p| (tables.is_empty() || tables.contains(&p.table)) && (alphas.is_empty() || alphas.contains(&p.alpha)));
        let outcome = run(&list, seeds, jobs, &out)?;
        print!("{}", outcome.markdown);
        eprintln!("-> {}", out.join("convergence.md").display());
        Ok(())
    }
}

/// `table:alpha:box_mm:clearance_DL`, each field checked by name.
fn parse_point(text: &str) -> Result<crate::studies::convergence::BoxPoint> {
    let f: Vec<&str> = text.split(':').collect();
    let bad = |why: &str| BimixError::invalid("--points", text, why);
    if f.len() != 4 {
        return Err(bad("is table:alpha:box_mm:clearance_DL, e.g. 6:5:80:4"));
    }
    let num = |k: usize, name: &str| f[k].trim().parse::<f64>().map_err(|_| bad(&format!("its {name} `{}` is not a number", f[k])));
    let (alpha, box_mm, clearance_dl) = (num(1, "alpha")?, num(2, "box_mm")?, num(3, "clearance")?);
    let table = match f[0].trim().parse::<crate::quantity::Table>() {
        Ok(t) if !t.is_shear() => t,
        _ => return Err(bad("names Table 6 (2D) or 7 (3D)")),
    };
    if !crate::analysis::tables::alphas(table).contains(&alpha) {
        return Err(bad(&format!("Table {table} covers alpha {:?}", crate::analysis::tables::alphas(table))));
    }
    if !(box_mm.is_finite() && box_mm > 0.0) || !(clearance_dl.is_finite() && clearance_dl >= 0.0) {
        return Err(bad("needs a positive box and a clearance >= 0"));
    }
    Ok(crate::studies::convergence::BoxPoint { table, alpha, box_mm, clearance_dl })
}

#[derive(clap::Args)]
pub(super) struct StepsArgs {
    /// Protocols as for `equivalence` (default: legacy and default).
    #[arg(long, default_values_t = vec!["legacy".to_string(), "default".to_string()])]
    pub(super) protocol: Vec<String>,
    #[arg(long, default_value = "out/steps")]
    pub(super) out: PathBuf,
}

impl StepsArgs {
    pub(super) fn run(self) -> Result<()> {
        let StepsArgs { protocol, out } = self;
        let ps = protocol.iter().map(|c| crate::studies::equivalence::Protocol::parse(c)).collect::<Result<Vec<_>>>()?;
        crate::studies::steps::run(&out, &ps)?;
        print!("{}", std::fs::read_to_string(out.join("steps.md")).map_err(|e| BimixError::io(out.join("steps.md"), e))?);
        Ok(())
    }
}

#[derive(clap::Args)]
pub(super) struct StabilityArgs {
    #[arg(long, default_value = "out/stability")]
    pub(super) out: PathBuf,
}

impl StabilityArgs {
    pub(super) fn run(self) -> Result<()> {
        let StabilityArgs { out } = self;
        let rows = with_progress(|bar| crate::studies::stability::stability_map(&out, bar))?;
        for r in &rows {
            println!("{:9} {:12} {:>6} {:10} {:10.3e}  {}", r.family, r.parameter, r.value, r.outcome, r.metric, r.message.lines().next().unwrap_or(""));
        }
        println!("-> {}/stability.csv, stability.md, stability_*.png", out.display());
        Ok(())
    }
}

