//! The `bimix` command line: parsed by clap, shared by the binary (`src/main.rs`) and the Python
//! module's `bimix` script.

use crate::dim::{D2, D3};
use crate::error::{BimixError, Result};
use crate::protocol::{prepare::prepare, Monitor};
use crate::scene::{CaseOptions, Scene};
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "bimix", version, about = "DEM and cross-code validation for binary granular mixtures")]
struct Cli {
    /// Without a command: the embedded default job, the reviewer's report (`bimix reproduce`:
    /// reduced scale, 3 seeds, into out/report).
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// The reviewer's report: every table and figure of the paper bimix regenerates, side by side
    /// with the paper's values and a verdict per threshold (OUT/REPORT.md, OUT/report.html).
    /// Resumable: finished cases are reused.
    Reproduce {
        #[arg(long, value_enum, default_value = "reduced")]
        scale: crate::analysis::tables::Scale,
        /// Seeds per point of Tables 6 and 7.
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// A TOML plan (alphas, P grid, boxes, shear subset, Fig. 11 levels) instead of the
        /// scale's default; --scale and --seeds are then taken from it.
        #[arg(long)]
        plan: Option<PathBuf>,
        /// Cases run at a time.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
    },
    /// Picture of a prepared folder (the paper's Fig. 11): particles by kind, large-large force
    /// chains; a section at mid-depth for 3D. Writes OUT.png and OUT.svg.
    Render {
        #[arg(long)]
        from: PathBuf,
        /// Output stem (default: FROM/render).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The embedded default: a small reproduction (2D alpha 2 and 3D alpha 1.4, P = 50 %).
    Demo {
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
    /// Prepare one case: deposit, compress to the target stress, measure.
    Prepare {
        #[command(flatten)]
        case: CaseArgs,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output folder.
        #[arg(long, default_value = "out/prepare")]
        out: PathBuf,
        /// A TOML scene with every parameter; flags override it.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Also write OUT/trace.csv: what every stage criterion saw at each check (unbalanced
        /// ratio, floating fraction, top speed, kinetic energy, pile top, wall stress).
        #[arg(long)]
        trace: bool,
    },
    /// Direct shear test of a prepared assembly (a `prepare` output) with Table 2's friction case.
    Shear {
        /// The `prepare` output folder.
        #[arg(long)]
        from: PathBuf,
        /// Table 2 case: 1 (fLL 0.5 fLS 0.5 fSS 1), 2 (all 1), 3 (1, 0.5, 0.5), 4 (all 0.5).
        #[arg(long)]
        case: u32,
        /// Shear displacement in mm (default: shear.displacement_fraction x B of the scene).
        #[arg(long = "displacement-mm")]
        displacement_mm: Option<f64>,
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Output folder (default: FROM/shear_caseK).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run `prepare` over P (and seeds); resumes, and writes curves.csv and charts.
    Sweep {
        #[arg(long)]
        dim: Option<u32>,
        #[arg(long)]
        alpha: Option<f64>,
        /// P values in percent, comma-separated.
        #[arg(long = "p", value_delimiter = ',', default_value = "0,10,20,30,40,50,60,70,80,90,100")]
        p_list: Vec<f64>,
        #[arg(long = "box-mm")]
        box_mm: Option<f64>,
        #[arg(long)]
        kn: Option<f64>,
        /// First seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Seeds per P (seed, seed + 1, ...).
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        #[arg(long)]
        scene: Option<PathBuf>,
        /// List the cases (index, P, seed, folder, finished) and exit.
        #[arg(long)]
        plan: bool,
        /// Run only case K (e.g. from a Slurm array task), then exit.
        #[arg(long = "case")]
        case_index: Option<usize>,
        /// Cases run at once (each on --threads threads).
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Regenerate Table 4 or 5 (2D direct shear), 6 (2D) or 7 (3D) beside the paper's values.
    Tables {
        #[arg(long)]
        table: u32,
        #[arg(long, value_enum, default_value = "reduced")]
        scale: crate::analysis::tables::Scale,
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Restrict to some of the table's alphas (comma-separated).
        #[arg(long, value_delimiter = ',')]
        alphas: Option<Vec<f64>>,
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write a case's scene (the generated cloud, walls, materials, stages) for YADE or LIGGGHTS.
    Export {
        #[arg(long, value_enum)]
        to: crate::export::Code,
        /// Export a prepared assembly (a `prepare` output folder) instead of a generated cloud.
        #[arg(long)]
        from: Option<PathBuf>,
        #[command(flatten)]
        case: CaseArgs,
        #[arg(long)]
        scene: Option<PathBuf>,
        #[arg(long, default_value = "out/export")]
        out: PathBuf,
    },
    /// Run the same scenes in bimix and the peer codes and compare them case by case.
    Crosscheck {
        #[arg(long)]
        dim: u32,
        #[arg(long)]
        alpha: f64,
        #[arg(long = "p", value_delimiter = ',', default_value = "0,25,50,75,100")]
        p_list: Vec<f64>,
        #[arg(long = "box-mm")]
        box_mm: Option<f64>,
        /// Particle normal stiffness, N/m (3D default 4e4: the peers need a constant stiffness).
        #[arg(long)]
        kn: Option<f64>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value_t = 2)]
        seeds: u64,
        /// Codes besides bimix (always run).
        #[arg(long, value_delimiter = ',', default_value = "yade,liggghts")]
        codes: Vec<String>,
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run nothing: judge the runs recorded in DIR/crosscheck_runs.csv again (verdicts,
        /// crosscheck.md, charts), e.g. a recorded folder under reference/crosscheck/.
        #[arg(long)]
        rejudge: Option<PathBuf>,
    },
    /// Measure a peer code's result folder (particles.csv, run.json, scene.toml) -> summary.json.
    Measure {
        #[arg(long)]
        from: PathBuf,
    },
    /// Print the full default scene of a case as TOML.
    Scene {
        #[command(flatten)]
        case: CaseArgs,
    },
    /// The speed-accuracy chart: one case under a grid of method choices (timestep, tolerances,
    /// stiffness, damping, skin, box, mass, threads, and the protocol's levers: deposition gravity,
    /// servo wall speed, the legacy protocol), each against a converged reference
    /// (OUT/tradeoff.csv, tradeoff_zl/porosity[/phi].png). Defaults: 2D alpha 2, P 50 %, B 40 mm.
    Tradeoff {
        #[command(flatten)]
        case: CaseArgs,
        /// Start from this scene file instead of the defaults.
        #[arg(long)]
        scene: Option<PathBuf>,
        #[arg(long, default_value_t = 5)]
        seeds: u64,
        /// Only these families (protocol, gravity, wall speed, timestep, tolerance, stiffness, damping,
        /// skin, box, mass, threads, density scale; and "table 1 box", which runs only when named).
        #[arg(long, value_delimiter = ',')]
        families: Vec<String>,
        /// Also shear each sample with this Table 2 case and compare phi_max.
        #[arg(long = "shear-case")]
        shear_case: Option<u32>,
        /// Put these peer codes (yade, liggghts) on the chart: the same case, their full protocol.
        #[arg(long, value_delimiter = ',')]
        peers: Vec<String>,
        #[arg(long, default_value = "out/tradeoff")]
        out: PathBuf,
    },
    /// Regenerate every method study: the stability map (OUT/stability), where the steps go
    /// (OUT/steps), the equivalence of the default protocol with the legacy one (OUT/equivalence,
    /// 16 seeds), the speed-accuracy chart (OUT/tradeoff, 2D alpha 2 P 50 % B 40 mm, 5 seeds, shear
    /// case 2, peers on the chart), the race against the peers (OUT/bench/bench.json) and the
    /// scaling study (OUT/bench/scaling_t1, _t2). Each part resumes from what is already there.
    Methods {
        #[arg(long, default_value = "out/methods")]
        out: PathBuf,
        /// Peer codes for the chart and the race (empty: bimix only).
        #[arg(long, value_delimiter = ',', default_value = "yade,liggghts")]
        peers: Vec<String>,
    },
    /// The equivalence study: each case over the same seeds with a baseline protocol and each
    /// candidate; the 90 % CI of the mean difference in porosity, ZL and Z against the margins
    /// (0.005, 0.1, 0.1), and the steps and time each candidate saves (OUT/equivalence.md, .csv,
    /// runs.csv, charts). A protocol: `legacy` (before the fewer-steps work) or `default`,
    /// optionally followed by `:field=value;field=value` (scene fields, as `bimix scene` shows).
    Equivalence {
        /// Case labels or prefixes: 2d_a2_p50_b40, 2d_a9.5_p70_b64, 3d_a1.4_p50_b13 (default: all), or any case written as {dim}d_a{alpha}_p{P}_b{box mm} (default scene).
        #[arg(long, value_delimiter = ',')]
        cases: Vec<String>,
        #[arg(long, default_value = "legacy")]
        baseline: String,
        /// Repeatable.
        #[arg(long, default_values_t = vec!["default".to_string()])]
        candidate: Vec<String>,
        #[arg(long, default_value_t = 8)]
        seeds: u64,
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long, default_value = "out/equivalence")]
        out: PathBuf,
    },
    /// Why the paper's thresholds sit lower than bimix's: every open reading of the paper
    /// (stiffness, friction in the preparation, size distribution, 2D mass, box; what counts as a
    /// contact and where) on the same seeds, against Tables 6-7 (OUT/deviations.md, .csv, chart).
    /// Resumable; readings run before are reported when complete.
    Deviations {
        /// Run readings to run now (default: all): default, kn_x10, kn_x100, kn_per_mm,
        /// friction_servo, friction_after, size_sd, size_mass_uniform, size_normal, mass_sphere,
        /// box_table1.
        #[arg(long, value_delimiter = ',')]
        readings: Vec<String>,
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        #[arg(long, default_value = "out/deviations")]
        out: PathBuf,
    },
    /// Where the steps go: the demo's two cases under each protocol with every stage traced;
    /// the step each stage criterion first held against the stage's end (OUT/steps.md, .csv,
    /// traces and charts).
    Steps {
        /// Protocols as for `equivalence` (default: legacy and default).
        #[arg(long, default_values_t = vec!["legacy".to_string(), "default".to_string()])]
        protocol: Vec<String>,
        #[arg(long, default_value = "out/steps")]
        out: PathBuf,
    },
    /// The stability map: timestep, servo gain, stiffness and shear speed pushed past where they
    /// work; what bimix does there (OUT/stability.csv, stability.md, charts).
    Stability {
        #[arg(long, default_value = "out/stability")]
        out: PathBuf,
    },
    /// Throughput (particle-steps per second) on settled packings, 1 and 2 threads. With
    /// `--vs yade,liggghts`: the race on the same settled scenes (OUT/bench.json, bench.md); with
    /// `--scaling`: cost per particle-step against N (10^3 to 10^5) and alpha (OUT/scaling.csv).
    Bench {
        #[arg(long, default_value_t = 2)]
        dim: u32,
        #[arg(long, default_value_t = 1.0)]
        alpha: f64,
        /// Target particle count.
        #[arg(long, default_value_t = 10_000)]
        n: usize,
        #[arg(long, default_value_t = 2_000)]
        steps: u64,
        /// Write the rows as JSON here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also time a single uniform grid sized by the largest particle.
        #[arg(long)]
        uniform_grid: bool,
        /// Time this prepared assembly (a `prepare` output folder) instead of settling one.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Race these peers (yade, liggghts) on the three scenes (or the --dim/--alpha/--n
        /// one with --single); settled scenes and runs are kept under --dir, and the race resumes.
        #[arg(long, value_delimiter = ',')]
        vs: Vec<String>,
        /// Thread (rank) counts for the race and the scaling study.
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Race only the scene given by --dim, --alpha and --n.
        #[arg(long)]
        single: bool,
        /// Cost per particle-step against N and alpha.
        #[arg(long)]
        scaling: bool,
        /// Working and output folder of the race and the scaling study.
        #[arg(long, default_value = "out/bench")]
        dir: PathBuf,
    },
}

#[derive(clap::Args)]
struct CaseArgs {
    #[arg(long)]
    dim: Option<u32>,
    /// Size ratio DL/DS.
    #[arg(long)]
    alpha: Option<f64>,
    /// Large content by mass, percent.
    #[arg(long)]
    p: Option<f64>,
    /// Box side B in mm.
    #[arg(long = "box-mm")]
    box_mm: Option<f64>,
    /// Particle normal stiffness in N/m (replaces the 3D 4 Ec R rule).
    #[arg(long)]
    kn: Option<f64>,
    #[arg(long)]
    seed: Option<u64>,
}

impl CaseArgs {
    fn scene(&self, file: Option<&PathBuf>) -> Result<Scene> {
        let base = match file {
            Some(f) => Some(crate::io::read_text(f).and_then(|t| Scene::from_toml(&t)).map_err(|e| with_flag("--scene", e))?),
            None => None,
        };
        let case = CaseOptions { dim: self.dim, alpha: self.alpha, p_percent: self.p, box_mm: self.box_mm, kn: self.kn, seed: self.seed };
        Scene::for_case(base, &case, "--")
    }
}

/// An error about the file or folder a flag named, said with the flag.
fn with_flag(flag: &str, e: BimixError) -> BimixError {
    BimixError::Input { what: format!("`{flag}`"), detail: e.to_string() }
}

/// An output folder must be a folder we can write: refuse a file (`--out /dev/null`) or an
/// unwritable place before the run, not after it.
fn check_out(flag: &str, dir: &std::path::Path) -> Result<()> {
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

impl Cmd {
    /// The sweep a `sweep` or `crosscheck` command runs (its scene validated), built once for
    /// `run` and for `check_args` alike; `None` for the other commands and for `--rejudge`.
    fn sweep_spec(&self) -> Result<Option<crate::sweep::SweepSpec>> {
        Ok(Some(match self {
            Cmd::Sweep { dim, alpha, p_list, box_mm, kn, seed, seeds, scene, .. } => {
                let case = CaseArgs { dim: *dim, alpha: *alpha, p: p_list.first().copied(), box_mm: *box_mm, kn: *kn, seed: *seed };
                crate::sweep::SweepSpec::new(case.scene(scene.as_ref())?, p_list.clone(), *seeds)?
            }
            Cmd::Crosscheck { dim, alpha, p_list, box_mm, kn, seed, seeds, rejudge: None, .. } => {
                crate::sweep::SweepSpec::new(crate::crosscheck::scene(*dim, *alpha, *box_mm, *kn, *seed)?, p_list.clone(), *seeds)?
            }
            _ => return Ok(None),
        }))
    }

    /// The output folder a command writes into, with its flag.
    fn out_dir(&self) -> Option<(&'static str, &PathBuf)> {
        match self {
            Cmd::Demo { out } | Cmd::Prepare { out, .. } | Cmd::Sweep { out, .. } | Cmd::Export { out, .. } => Some(("--out", out)),
            Cmd::Reproduce { out, .. } => Some(("--out", out)),
            Cmd::Tradeoff { out, .. } | Cmd::Methods { out, .. } | Cmd::Equivalence { out, .. } => Some(("--out", out)),
            Cmd::Steps { out, .. } | Cmd::Stability { out } | Cmd::Deviations { out, .. } => Some(("--out", out)),
            Cmd::Shear { out: Some(out), .. } | Cmd::Tables { out: Some(out), .. } | Cmd::Crosscheck { out: Some(out), .. } => Some(("--out", out)),
            Cmd::Bench { dir, vs, scaling, .. } if !vs.is_empty() || *scaling => Some(("--dir", dir)),
            _ => None,
        }
    }
}

/// What `bimix` without a command runs.
fn default_job() -> Cmd {
    Cmd::Reproduce { scale: crate::analysis::tables::Scale::Reduced, seeds: 3, plan: None, jobs: 2, out: PathBuf::from("out/report") }
}

/// indicatif spinner: stage name, steps, and the stage's convergence message.
struct Bar(ProgressBar);

impl Bar {
    fn new() -> Self {
        let pb = ProgressBar::new_spinner();
        pb.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {prefix:>9} {pos:>9} steps  {msg}").unwrap());
        pb.enable_steady_tick(Duration::from_millis(200));
        Bar(pb)
    }
}

impl Monitor for Bar {
    fn stage(&self, name: &str) {
        self.0.set_prefix(name.to_string());
        self.0.set_position(0);
    }
    fn tick(&self, step: u64, message: &str) {
        self.0.set_position(step);
        self.0.set_message(message.to_string());
    }
}

/// The parser, with every numeric flag taking a value that starts with a minus (`--dim -1`,
/// `--alpha -inf`): the value's own check then refuses it and names the flag, where clap alone
/// would read `-inf` as the unknown flag `-i`.
fn command() -> clap::Command {
    use std::any::TypeId;
    let numbers = [TypeId::of::<f64>(), TypeId::of::<u32>(), TypeId::of::<u64>(), TypeId::of::<usize>()];
    let numeric = move |a: &clap::Arg| {
        let t = a.get_value_parser().type_id();
        numbers.iter().any(|id| t == *id)
    };
    Cli::command().mut_subcommands(move |c| c.mut_args(|a| if numeric(&a) { a.allow_hyphen_values(true) } else { a }))
}

/// Parse `args` and check them as the command would before it runs anything (flags, the scene
/// they make, bounds on threads and seeds), without running it: `Ok` with the scenes the command
/// would run, or the message the command would print. The fuzz tests drive the CLI through this.
pub fn check_args<I, T>(args: I) -> std::result::Result<Vec<Scene>, String>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = command().try_get_matches_from(args).and_then(|m| Cli::from_arg_matches(&m)).map_err(|e| e.to_string())?;
    let cmd = cli.cmd.unwrap_or_else(default_job);
    let check = || -> Result<Vec<Scene>> {
        if let Some((flag, dir)) = cmd.out_dir() {
            check_out(flag, dir)?;
        }
        Ok(match &cmd {
            Cmd::Prepare { case, threads, scene, .. } => {
                crate::protocol::thread_pool(*threads, "--threads")?;
                vec![case.scene(scene.as_ref())?]
            }
            Cmd::Scene { case } => vec![case.scene(None)?],
            Cmd::Export { from: None, case, scene, .. } => vec![case.scene(scene.as_ref())?],
            Cmd::Sweep { jobs, threads, .. } => {
                crate::protocol::thread_pool(*threads, "--threads")?;
                crate::protocol::thread_pool(*jobs, "--jobs")?;
                cmd.sweep_spec()?.into_iter().map(|spec| spec.scene).collect()
            }
            Cmd::Bench { dim, alpha, n, from: None, vs, scaling: false, .. } if vs.is_empty() => vec![crate::bench::bench_scene(*dim, *alpha, *n)?],
            Cmd::Crosscheck { codes, .. } => {
                crate::export::Code::peers(codes, "--codes")?;
                cmd.sweep_spec()?.into_iter().map(|spec| spec.scene).collect()
            }
            _ => vec![],
        })
    };
    check().map_err(|e| e.to_string())
}

/// Parse `args` (the program name first) and run; returns the process exit code (0 ok, 2 error).
pub fn main_with<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let parsed = command().try_get_matches_from(args).and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    // Ctrl-C asks every stage to stop at its next check (the run then returns Interrupted); a
    // second Ctrl-C is the default signal and ends the process at once. (In a process that
    // already has a handler, e.g. Python's, keep that one.)
    let _ = ctrlc::set_handler(|| {
        if crate::protocol::stop_requested() {
            std::process::exit(130);
        }
        eprintln!("\nstopping at the next check (Ctrl-C again to kill at once) ...");
        crate::protocol::request_stop();
    });
    match run(cli) {
        Ok(()) => 0,
        Err(e @ BimixError::Interrupted { .. }) => {
            eprintln!("{e}: stopped by Ctrl-C. Nothing half-written was left (each output is written whole, summary.json last); finished cases are kept, and the same command resumes.");
            130
        }
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let cmd = cli.cmd.unwrap_or_else(default_job);
    if let Some((flag, dir)) = cmd.out_dir() {
        check_out(flag, dir)?;
    }
    let spec = cmd.sweep_spec()?;
    match cmd {
        Cmd::Reproduce { scale, seeds, plan, jobs, out } => {
            crate::protocol::thread_pool(jobs, "--jobs")?;
            let plan = match plan {
                Some(path) => crate::report::ReportPlan::from_toml(&crate::io::read_text(&path)?, &path)?,
                None => crate::report::ReportPlan::for_scale(scale, seeds),
            };
            let r = crate::report::reproduce(&plan, &out, jobs)?;
            let reproduced = r.judgements.iter().filter(|j| j.verdict.starts_with("reproduced")).count();
            println!(
                "report: {} of {} paper thresholds reproduced inside bimix's seed interval; {:.0} s -> {}",
                reproduced,
                r.judgements.len(),
                r.wall_seconds,
                out.join("REPORT.md").display()
            );
            println!("        the same page with its images inline: {}", out.join("report.html").display());
        }
        Cmd::Render { from, out } => {
            let stem = out.unwrap_or_else(|| from.join("render"));
            crate::report::render::render(&from, &stem)?;
            println!("-> {}.png, {}.svg", stem.display(), stem.display());
        }
        Cmd::Demo { out } => {
            for (dim, alpha, b) in [(2u32, 2.0, Some(40.0)), (3, 1.4, None)] {
                let case = CaseArgs { dim: Some(dim), alpha: Some(alpha), p: Some(50.0), box_mm: b, kn: None, seed: None };
                let dir = out.join(format!("{dim}d_alpha{alpha}_p50"));
                eprintln!("demo: bimix prepare --dim {dim} --alpha {alpha} --p 50{}", b.map(|b| format!(" --box-mm {b}")).unwrap_or_default());
                prepare_case(&case.scene(None)?, 0, &dir, true)?;
            }
        }
        Cmd::Export { to, from, case, scene, out } => {
            let spec = match from {
                Some(dir) => {
                    if case.dim.is_some() || case.alpha.is_some() || case.p.is_some() || scene.is_some() {
                        return Err(BimixError::invalid("--from", dir.display(), "takes the scene from the folder: drop --dim/--alpha/--p/--scene"));
                    }
                    crate::export::export_prepared(&dir, to, &out)?
                }
                None => crate::export::export_scene(&case.scene(scene.as_ref())?, to, &out)?,
            };
            println!("exported {} particles for {:?} -> {}", spec.n_particles, to, out.display());
        }
        Cmd::Crosscheck { rejudge: Some(dir), dim, alpha, .. } => {
            let rows = crate::crosscheck::read_rows(&dir.join("crosscheck_runs.csv"))?;
            let v = crate::crosscheck::write_judgement(&dir, &rows, &format!("{dim}D alpha {alpha}"), dim)?;
            print!("{}", std::fs::read_to_string(dir.join("crosscheck.md")).unwrap_or_default());
            println!("-> {} ({} comparisons)", dir.join("crosscheck.csv").display(), v.len());
        }
        Cmd::Crosscheck { dim, alpha, codes, jobs, out, rejudge: None, .. } => {
            let list = crate::export::Code::peers(&codes, "--codes")?;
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
        }
        Cmd::Shear { from, case, displacement_mm, threads, out } => {
            let out = out.unwrap_or_else(|| from.join(format!("shear_case{case}")));
            let bar = Bar::new();
            let res = crate::protocol::shear::shear_prepared(&from, case, displacement_mm.map(|d| d * 1e-3), threads, &bar);
            bar.0.finish_and_clear();
            let o = res?;
            crate::io::write_shear(&out, &o)?;
            let m = &o.summary;
            for w in &m.warnings {
                eprintln!("warning: {w}");
            }
            println!(
                "case {} (fLL {} fLS {} fSS {}): phi_max {:.2} deg (tau {:.1} kPa, sigma {:.1} kPa) at {:.3} mm; \
                 inertial number {:.1e}; {} steps in {:.1} s ({:.2e} particle-steps/s) -> {}",
                m.case,
                m.f_ll,
                m.f_ls,
                m.f_ss,
                m.phi_max_deg,
                m.tau_peak_pa / 1e3,
                m.sigma_pa / 1e3,
                m.displacement_at_peak_m * 1e3,
                m.inertial_number,
                m.steps,
                m.wall_seconds,
                m.particle_steps_per_second,
                out.display()
            );
        }
        Cmd::Measure { from } => {
            let m = crate::protocol::load::measure_peer(&from)?;
            crate::io::write_atomic(&from.join("summary.json"), serde_json::to_string_pretty(&m).unwrap().as_bytes())?;
            println!("{}: porosity {:.4}, Z {:.3}, ZL {:.3}, stress {:.1} kPa -> {}", m.code, m.porosity, m.z, m.zl, m.stress_top_pa / 1e3, from.join("summary.json").display());
        }
        Cmd::Scene { case } => {
            print!("{}", case.scene(None)?.to_toml());
        }
        Cmd::Prepare { case, threads, out, scene, trace } => {
            prepare_case(&case.scene(scene.as_ref())?, threads, &out, trace)?;
        }
        Cmd::Sweep { out, plan, case_index, jobs, threads, .. } => {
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
                let m = spec.run_case(&out, c, threads)?;
                println!("case {k}: P {}% seed {}: porosity {:.4}, ZL {:.3}", c.p_percent, c.seed, m.porosity, m.zl);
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
        }
        Cmd::Tables { table, scale, seeds, alphas, jobs, out } => {
            let scale_name = format!("{scale:?}").to_lowercase();
            let r = if table == 4 || table == 5 {
                if seeds != 1 {
                    return Err(BimixError::invalid("--seeds", seeds, "Tables 4 and 5 run one assembly per case (the paper's design)"));
                }
                // Tables 4-6 share the 2D assemblies: Table 6's folder by default.
                let out = out.unwrap_or_else(|| PathBuf::from(format!("out/table6_{scale_name}")));
                let plan = crate::analysis::tables::TablePlan::new(6, scale, 1, alphas.as_deref())?;
                let r = crate::analysis::shear_tables::run_shear_tables(table, &plan, None, &out, jobs)?;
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
        }
        Cmd::Tradeoff { mut case, scene, seeds, families, shear_case, peers, out } => {
            if scene.is_none() {
                case.dim = case.dim.or(Some(2));
                case.alpha = case.alpha.or(Some(2.0));
                case.p = case.p.or(Some(50.0));
                case.box_mm = case.box_mm.or(Some(40.0));
            }
            let base = case.scene(scene.as_ref())?;
            let known = crate::studies::tradeoff::families(&base);
            for f in &families {
                if !known.contains(&f.as_str()) {
                    return Err(BimixError::invalid("--families", f, &format!("one of {}", known.join(", "))));
                }
            }
            if let Some(c) = shear_case {
                crate::protocol::shear::table2_case(c)?;
            }
            let opts = crate::studies::tradeoff::TradeoffOptions { base, seeds, families, shear_case, peers: crate::export::Code::peers(&peers, "--peers")?, out: out.clone() };
            let bar = Bar::new();
            let res = crate::studies::tradeoff::tradeoff(&opts, &bar);
            bar.0.finish_and_clear();
            let rows = res?;
            println!("{:10} {:36} {:>9} {:>8} {:>9} {:>8} {:>9} {:>7}  pareto(ZL)", "family", "choice", "time (s)", "porosity", "err", "ZL", "err", "phi");
            for r in &rows {
                println!(
                    "{:10} {:36} {:9.2} {:8.4} {:9.2e} {:8.3} {:9.2e} {:7.2}  {}{}",
                    r.family,
                    r.label,
                    r.wall_seconds,
                    r.porosity,
                    r.err_porosity,
                    r.zl,
                    r.err_zl,
                    r.phi_max_deg,
                    if r.pareto_zl { "*" } else { "" },
                    if r.failed.is_empty() { String::new() } else { format!(" FAILED: {}", r.failed) }
                );
            }
            println!("-> {}/tradeoff.csv, tradeoff_zl.png, tradeoff_porosity.png", out.display());
        }
        Cmd::Methods { out, peers } => {
            let peers = crate::export::Code::peers(&peers, "--peers")?;
            let bar = Bar::new();
            let res = (|| -> Result<()> {
                crate::studies::stability::stability_map(&out.join("stability"), &bar)?;
                use crate::studies::equivalence as eq;
                let protocols = [eq::Protocol::parse("legacy")?, eq::Protocol::parse("default")?];
                crate::studies::steps::run(&out.join("steps"), &protocols)?;
                let [legacy, default] = protocols;
                eq::run(&eq::Options { cases: eq::standard_cases(), baseline: legacy, candidates: vec![default], seeds: 16, jobs: 2, out: out.join("equivalence") })?;
                let base = CaseArgs { dim: Some(2), alpha: Some(2.0), p: Some(50.0), box_mm: Some(40.0), kn: None, seed: None }.scene(None)?;
                let t = crate::studies::tradeoff::TradeoffOptions { base, seeds: 5, families: vec![], shear_case: Some(2), peers: peers.clone(), out: out.join("tradeoff") };
                crate::studies::tradeoff::tradeoff(&t, &bar)?;
                if !peers.is_empty() {
                    let r = crate::bench::race::RaceOptions { scenes: crate::bench::race::default_scenes(), peers: peers.clone(), threads: vec![1, 2], steps: 2000, out: out.join("bench") };
                    crate::bench::race::race(&r, &bar)?;
                }
                for t in [1, 2] {
                    crate::bench::scaling::scaling(&out.join("bench").join(format!("scaling_t{t}")), &out.join("bench"), t, &bar)?;
                }
                Ok(())
            })();
            bar.0.finish_and_clear();
            res?;
            println!("-> {}: stability/, steps/, equivalence/, tradeoff/, bench/bench.md, bench/scaling_t1/, bench/scaling_t2/", out.display());
        }
        Cmd::Equivalence { cases, baseline, candidate, seeds, jobs, out } => {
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
        }
        Cmd::Deviations { readings, seeds, jobs, out } => {
            let o = crate::studies::deviations::Options { out, seeds, readings, jobs };
            let outcome = crate::studies::deviations::run(&o)?;
            print!("{}", outcome.markdown);
        }
        Cmd::Steps { protocol, out } => {
            let ps = protocol.iter().map(|c| crate::studies::equivalence::Protocol::parse(c)).collect::<Result<Vec<_>>>()?;
            crate::studies::steps::run(&out, &ps)?;
            print!("{}", std::fs::read_to_string(out.join("steps.md")).map_err(|e| BimixError::io(out.join("steps.md"), e))?);
        }
        Cmd::Stability { out } => {
            let bar = Bar::new();
            let res = crate::studies::stability::stability_map(&out, &bar);
            bar.0.finish_and_clear();
            let rows = res?;
            for r in &rows {
                println!("{:9} {:12} {:>6} {:10} {:10.3e}  {}", r.family, r.parameter, r.value, r.outcome, r.metric, r.message.lines().next().unwrap_or(""));
            }
            println!("-> {}/stability.csv, stability.md, stability_*.png", out.display());
        }
        Cmd::Bench { dim, alpha, n, steps, out, uniform_grid, from, vs, threads, single, scaling, dir: bench_dir } => {
            if scaling {
                let bar = Bar::new();
                let mut rows = vec![];
                for &t in &threads {
                    rows.extend(crate::bench::scaling::scaling(&bench_dir.join(format!("scaling_t{t}")), &bench_dir, t, &bar)?);
                }
                bar.0.finish_and_clear();
                println!("study  dim  alpha  tiles  particles  steps  threads  ns/particle-step  pairs/particle");
                for r in &rows {
                    println!(
                        "{:5}  {:3}  {:5}  {:5}  {:9}  {:5}  {:7}  {:16.1}  {:14.2}",
                        r.study, r.dim, r.alpha, r.tiles, r.particles, r.steps, r.threads, r.ns_per_particle_step, r.pairs_per_particle
                    );
                }
                println!("-> {}/scaling_t*/scaling.csv, scaling_n.png, scaling_alpha.png", bench_dir.display());
                return Ok(());
            }
            if !vs.is_empty() {
                let peers = crate::export::Code::peers(&vs, "--vs")?;
                let scenes = if single { vec![crate::bench::race::RaceScene::new(dim, alpha, n)] } else { crate::bench::race::default_scenes() };
                let opts = crate::bench::race::RaceOptions { scenes, peers, threads, steps, out: bench_dir.clone() };
                let bar = Bar::new();
                let res = crate::bench::race::race(&opts, &bar);
                bar.0.finish_and_clear();
                res?;
                print!("{}", std::fs::read_to_string(bench_dir.join("bench.md")).map_err(|e| BimixError::io(bench_dir.join("bench.md"), e))?);
                println!("-> {}/bench.json", bench_dir.display());
                return Ok(());
            }
            let rows = if let Some(dir) = from {
                let s = crate::protocol::load::load_scene(&dir)?;
                if s.dim == 2 {
                    bench_sim::<D2>(&crate::protocol::load::load_prepared(&dir)?.1, steps, uniform_grid)?
                } else {
                    bench_sim::<D3>(&crate::protocol::load::load_prepared(&dir)?.1, steps, uniform_grid)?
                }
            } else {
                let s = crate::bench::bench_scene(dim, alpha, n)?;
                eprintln!("settling a {dim}D packing of ~{n} particles (alpha {alpha}) ...");
                if dim == 2 {
                    bench_sim::<D2>(&crate::bench::settled::<D2>(&s)?, steps, uniform_grid)?
                } else {
                    bench_sim::<D3>(&crate::bench::settled::<D3>(&s)?, steps, uniform_grid)?
                }
            };
            if let Some(o) = out {
                crate::io::write_atomic(&o, serde_json::to_string_pretty(&rows).unwrap().as_bytes())?;
            }
        }
    }
    Ok(())
}

fn prepare_case(s: &Scene, threads: usize, out: &std::path::Path, trace: bool) -> Result<()> {
    let bar = Bar::new();
    let recorder = crate::protocol::Trace::new(&bar);
    let monitor: &dyn Monitor = if trace { &recorder } else { &bar };
    let res = prepare(s, threads, monitor);
    bar.0.finish_and_clear();
    let p = res?;
    if trace {
        // Before summary.json, whose presence marks a finished case.
        crate::io::write_trace(&out.join("trace.csv"), &recorder.take())?;
    }
    crate::io::write_prepared(out, &p)?;
    let m = &p.summary;
    println!(
        "{}D alpha {} P {}%: N = {} ({} large), porosity {:.4}, Z {:.3}, ZL {:.3}, ZS {:.3}, Z_nr {:.3}, \
         stress {:.1} kPa, {} steps in {:.1} s ({:.2e} particle-steps/s, {} threads) -> {}",
        m.dim,
        m.alpha,
        m.p_percent,
        m.n_small + m.n_large,
        m.n_large,
        m.porosity,
        m.z,
        m.zl,
        m.zs,
        m.z_nr,
        m.stress_top_pa / 1e3,
        m.steps,
        m.wall_seconds,
        m.particle_steps_per_second,
        m.threads,
        out.display()
    );
    Ok(())
}

fn bench_sim<D: crate::dim::Dim>(sim: &crate::engine::Simulation<D>, steps: u64, uniform: bool) -> Result<Vec<crate::bench::Rate>> {
    if uniform {
        let mut u = sim.clone();
        u.use_uniform_grid();
        let (ru, _) = crate::bench::rate(&u, steps, 1)?;
        println!("uniform grid, 1 thread: {:.3e} particle-steps/s, one rebuild {:.2} ms", ru.particle_steps_per_second, ru.rebuild_ms);
    }
    let (r1, x1) = crate::bench::rate(sim, steps, 1)?;
    let (r2, x2) = crate::bench::rate(sim, steps, 2)?;
    println!("particles {}  steps {}  grid levels {}  candidate pairs {}", r1.particles, steps, sim.neighbours.n_levels(), r1.candidate_pairs);
    println!("1 thread : {:.3e} particle-steps/s ({} rebuilds; one rebuild {:.2} ms)", r1.particle_steps_per_second, r1.rebuilds, r1.rebuild_ms);
    println!(
        "2 threads: {:.3e} particle-steps/s (x{:.2}), positions identical to 1 thread: {}",
        r2.particle_steps_per_second,
        r2.particle_steps_per_second / r1.particle_steps_per_second,
        x1 == x2
    );
    Ok(vec![r1, r2])
}

