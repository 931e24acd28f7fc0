//! `crosscheck`: the same sweep in bimix, YADE, LIGGGHTS and LAMMPS, judged case by case.

use crate::error::Result;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct CrosscheckArgs {
    #[arg(long, value_parser = super::case::dimension)]
    pub(super) dim: u32,
    #[arg(long)]
    pub(super) alpha: f64,
    #[arg(long = "p", value_delimiter = ',', default_value = "0,25,50,75,100")]
    pub(super) p_list: Vec<f64>,
    #[arg(long = "box-mm")]
    pub(super) box_mm: Option<f64>,
    /// Particle normal stiffness, N/m (3D default 4e4: the peers need a constant stiffness).
    #[arg(long)]
    pub(super) kn: Option<f64>,
    #[arg(long, default_value_t = 1)]
    pub(super) seed: u64,
    #[arg(long, default_value_t = 2)]
    pub(super) seeds: u64,
    /// Codes besides bimix (always run). Default: yade,liggghts,lammps; with --shear, lammps (the
    /// peers with a shear driver: lammps, yade).
    #[arg(long, value_delimiter = ',')]
    pub(super) codes: Vec<crate::code::Code>,
    /// The direct shear test instead of the preparation: each sample prepared by bimix, then
    /// sheared with every --cases by bimix and by each peer (the same packing, box, friction,
    /// speed and displacement); phi_max judged per P, case and peer by a paired equivalence test
    /// (+-1 deg). Writes crosscheck_shear_runs.csv, crosscheck_shear.csv, crosscheck_shear.md and
    /// crosscheck_shear_diff.png.
    #[arg(long)]
    pub(super) shear: bool,
    /// With --shear: Table 2's friction cases.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4", requires = "shear")]
    pub(super) cases: Vec<u32>,
    /// With --shear: the shear displacement in mm (default: shear.displacement_fraction x B).
    #[arg(long = "displacement-mm", requires = "shear")]
    pub(super) displacement_mm: Option<f64>,
    /// Change one scene field for every code, `field.path=value` as `bimix scene` names it
    /// (repeatable), e.g. `--set deposit.max_floating_fraction=0.01` to extend a set recorded
    /// under that protocol. The peers get the change through the export.
    #[arg(long = "set", value_name = "FIELD=VALUE")]
    pub(super) set: Vec<String>,
    /// Start every code from this scene file instead of the defaults (its dim and alpha must be
    /// --dim and --alpha); --box-mm, --kn, --seed and --set then change it.
    #[arg(long)]
    pub(super) scene: Option<PathBuf>,
    #[arg(long, default_value_t = 2)]
    pub(super) jobs: usize,
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Run nothing: judge the runs recorded in DIR/crosscheck_runs.csv again (verdicts,
    /// crosscheck.md, charts), e.g. a recorded folder under reference/crosscheck/.
    #[arg(long)]
    pub(super) rejudge: Option<PathBuf>,
}

impl CrosscheckArgs {
    pub(super) fn run(self, spec: Option<crate::sweep::SweepSpec>) -> Result<()> {
        let CrosscheckArgs { dim, alpha, codes, jobs, out, rejudge, shear, cases, displacement_mm, .. } = self;
        if shear {
            return shear_run(dim, alpha, codes, cases, displacement_mm, jobs, out, rejudge, spec);
        }
        let codes = if codes.is_empty() { crate::code::Peer::ALL.iter().map(|p| p.code()).collect() } else { codes };
        if let Some(dir) = rejudge {
            let rows = crate::crosscheck::read_rows(&dir.join("crosscheck_runs.csv"))?;
            let v = crate::crosscheck::write_judgement(&dir, &rows, &format!("{dim}D alpha {alpha}"), dim)?;
            print!("{}", std::fs::read_to_string(dir.join("crosscheck.md")).unwrap_or_default());
            println!("-> {} ({} comparisons)", dir.join("crosscheck.csv").display(), v.len());
            return Ok(());
        }
        let list = crate::code::Code::peers(&codes);
        let spec = spec.expect("a crosscheck has a sweep spec");
        let out = out.unwrap_or_else(|| crate::crosscheck::default_out(dim, alpha));
        let (_, v) = crate::crosscheck::run(&spec, &out, &list, jobs)?;
        print!("{}", std::fs::read_to_string(out.join("crosscheck.md")).unwrap_or_default());
        let n = |k: crate::stats::Verdict| v.iter().filter(|x| x.verdict == k).count();
        println!(
            "-> {}, crosscheck.csv ({} comparisons: {} agree, {} differ, {} inconclusive)",
            out.join("crosscheck.md").display(),
            v.len(),
            n(crate::stats::Verdict::Agree),
            n(crate::stats::Verdict::Differ),
            n(crate::stats::Verdict::Inconclusive)
        );
        Ok(())
    }
}


#[allow(clippy::too_many_arguments)]
fn shear_run(
    dim: u32,
    alpha: f64,
    codes: Vec<crate::code::Code>,
    cases: Vec<u32>,
    displacement_mm: Option<f64>,
    jobs: usize,
    out: Option<PathBuf>,
    rejudge: Option<PathBuf>,
    spec: Option<crate::sweep::SweepSpec>,
) -> Result<()> {
    use crate::crosscheck::shear;
    let title = format!("{dim}D alpha {alpha}");
    let (dir, v) = match rejudge {
        Some(dir) => {
            let runs = shear::read_runs(&dir.join("crosscheck_shear_runs.csv"))?;
            let v = shear::write_judgement(&dir, &runs, &title)?;
            let curves = dir.join("crosscheck_shear_curves.csv");
            if curves.exists() {
                shear::curves_chart(&dir, &crate::io::read_csv(&curves)?, &title)?;
            }
            (dir, v)
        }
        None => {
            let codes = if codes.is_empty() { vec![crate::code::Code::Lammps] } else { codes };
            let plan = shear::ShearPlan { cases, codes: crate::code::Code::peers(&codes), displacement: displacement_mm.map(|d| d * 1e-3) };
            let spec = spec.expect("a crosscheck has a sweep spec");
            let out = out.unwrap_or_else(|| shear::default_out(dim, alpha));
            let (_, v) = shear::run(&spec, &out, &plan, jobs, &crate::protocol::Silent)?;
            (out, v)
        }
    };
    print!("{}", std::fs::read_to_string(dir.join("crosscheck_shear.md")).unwrap_or_default());
    let n = |k: crate::stats::Verdict| v.iter().filter(|x| x.verdict == k).count();
    println!(
        "-> {}, crosscheck_shear.csv ({} comparisons: {} agree, {} differ, {} inconclusive)",
        dir.join("crosscheck_shear.md").display(),
        v.len(),
        n(crate::stats::Verdict::Agree),
        n(crate::stats::Verdict::Differ),
        n(crate::stats::Verdict::Inconclusive)
    );
    Ok(())
}
