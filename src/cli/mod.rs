//! The `bimix` command line: parsed by clap, shared by the binary (`src/main.rs`) and the Python
//! module's `bimix` script. Each command is an argument struct with a thin `run` beside its
//! siblings of the same domain (`cases`, `tables`, `studies`, `crosscheck`, `bench`); this file
//! parses, checks the output folder, dispatches and turns errors into exit codes.

mod bench;
mod case;
mod cases;
mod crosscheck;
mod gate;
mod progress;
mod studies;
mod tables;

use bench::BenchArgs;
use case::{check_out, CaseArgs};
use cases::{DemoArgs, ExportArgs, MeasureArgs, PrepareArgs, SceneArgs, ShearArgs};
use crosscheck::CrosscheckArgs;
use gate::GateArgs;
use studies::{ConvergenceArgs, DeviationsArgs, EquivalenceArgs, MethodsArgs, StabilityArgs, StepsArgs, TradeoffArgs};
use tables::{RenderArgs, ReproduceArgs, SweepArgs, TablesArgs};

use crate::error::{BimixError, Result};
use crate::scene::Scene;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::path::PathBuf;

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
    Reproduce(ReproduceArgs),
    /// Picture of a prepared folder (the paper's Fig. 11): particles by kind, large-large force
    /// chains; a section at mid-depth for 3D. Writes OUT.png and OUT.svg.
    Render(RenderArgs),
    /// The embedded default: a small reproduction (2D alpha 2 and 3D alpha 1.4, P = 50 %).
    Demo(DemoArgs),
    /// Prepare one case: deposit, compress to the target stress, measure.
    Prepare(PrepareArgs),
    /// Direct shear test of a prepared assembly (a `prepare` output) with Table 2's friction case.
    Shear(ShearArgs),
    /// Run `prepare` over P (and seeds); resumes, and writes curves.csv and charts.
    Sweep(SweepArgs),
    /// Regenerate Table 4 or 5 (2D direct shear), 6 (2D) or 7 (3D) beside the paper's values.
    Tables(TablesArgs),
    /// Write a case's scene (the generated cloud, walls, materials, stages) for YADE, LIGGGHTS or LAMMPS.
    Export(ExportArgs),
    /// Run the same scenes in bimix and the peer codes and compare them case by case.
    Crosscheck(CrosscheckArgs),
    /// Measure a peer code's result folder (particles.csv, run.json, scene.toml) -> summary.json.
    Measure(MeasureArgs),
    /// Print the full default scene of a case as TOML.
    Scene(SceneArgs),
    /// The speed-accuracy chart: one case under a grid of method choices (timestep, tolerances,
    /// stiffness, damping, skin, box, mass, threads, and the protocol's levers: deposition gravity,
    /// servo wall speed, the legacy protocol), each against a converged reference
    /// (OUT/tradeoff.csv, tradeoff_zl/porosity[/phi].png). Defaults: 2D alpha 2, P 50 %, B 40 mm.
    Tradeoff(TradeoffArgs),
    /// Regenerate every method study: the stability map (OUT/stability), where the steps go
    /// (OUT/steps), the equivalence of the default protocol with the legacy one (OUT/equivalence,
    /// 16 seeds), the speed-accuracy chart (OUT/tradeoff, 2D alpha 2 P 50 % B 40 mm, 5 seeds, shear
    /// case 2, peers on the chart), the race against the peers (OUT/bench/bench.json) and the
    /// scaling study (OUT/bench/scaling_t1, _t2). Each part resumes from what is already there.
    Methods(MethodsArgs),
    /// The equivalence study: each case over the same seeds with a baseline protocol and each
    /// candidate; the 90 % CI of the mean difference in porosity, ZL and Z against the margins
    /// (0.005, 0.1, 0.1), and the steps and time each candidate saves (OUT/equivalence.md, .csv,
    /// runs.csv, charts). A protocol: `legacy` (before the fewer-steps work) or `default`,
    /// optionally followed by `:field=value;field=value` (scene fields, as `bimix scene` shows).
    Equivalence(EquivalenceArgs),
    /// Why the paper's thresholds sit lower than bimix's: every open reading of the paper
    /// (stiffness, friction in the preparation, size distribution, 2D mass, box; what counts as a
    /// contact and where) on the same seeds, against Tables 6-7 (OUT/deviations.md, .csv, chart).
    /// Resumable; readings run before are reported when complete.
    Deviations(DeviationsArgs),
    /// The box-convergence study: the thresholds of Tables 6 and 7 against the box width (B/DL),
    /// several seeds a box, from the report's reduced boxes to Table 1's (2D) / 12 Dmax (3D), each
    /// box judged against its alpha's largest by an equivalence test (+-1 point of P;
    /// OUT/convergence.md, .csv, a chart per alpha). Resumable: each box is a sweep folder.
    Convergence(ConvergenceArgs),
    /// Where the steps go: the demo's two cases under each protocol with every stage traced;
    /// the step each stage criterion first held against the stage's end (OUT/steps.md, .csv,
    /// traces and charts).
    Steps(StepsArgs),
    /// The stability map: timestep, servo gain, stiffness and shear speed pushed past where they
    /// work; what bimix does there (OUT/stability.csv, stability.md, charts).
    Stability(StabilityArgs),
    /// Throughput (particle-steps per second) on settled packings, on each of --threads (default 1 and 2). With
    /// `--vs yade,liggghts,lammps`: the race on the same settled scenes (OUT/bench.json, bench.md); with
    /// `--scaling`: cost per particle-step against N (10^3 to 10^5) and alpha (OUT/scaling.csv).
    Bench(BenchArgs),
    /// The regression gate for CI: the recorded gate sets (reference/gate/, compiled in) run with
    /// this build (and with `--codes`, the installed peers), each quantity against its recorded
    /// distribution; exit 0 all within, 1 a shift found (case, quantity, size, interval), 2 could
    /// not run. Writes OUT/gate.md (a CI job summary), OUT/junit.xml, OUT/gate.csv, gate_runs.csv.
    /// `--record DIR` makes a new baseline from this build.
    Gate(GateArgs),
}

impl Cmd {
    /// The sweep a `sweep` or `crosscheck` command runs (its scene validated), built once for
    /// `run` and for `check_args` alike; `None` for the other commands and for `--rejudge`.
    fn sweep_spec(&self) -> Result<Option<crate::sweep::SweepSpec>> {
        Ok(Some(match self {
            Cmd::Sweep(SweepArgs { case, seeds, scene, .. }) => {
                // The paper's grid unless --p lists the P values; the scene is built at the first.
                let p_list = if case.p.is_empty() { crate::analysis::tables::paper_p_grid() } else { case.p.clone() };
                let first = CaseArgs { p: vec![p_list[0]], ..case.clone() };
                crate::sweep::SweepSpec::new(first.scene(scene.as_ref())?, p_list, *seeds)?
            }
            Cmd::Crosscheck(CrosscheckArgs { dim, alpha, p_list, box_mm, kn, seed, seeds, set, scene, rejudge: None, .. }) => {
                let patch = set.iter().map(|a| crate::scene::patch::Assignment::parse(a)).collect::<Result<Vec<_>>>()?;
                let base = match scene {
                    Some(f) => Some(crate::io::read_text(f).and_then(|t| crate::scene::Scene::from_toml(&t)).map_err(|e| BimixError::invalid("--scene", f.display(), &e.to_string()))?),
                    None => None,
                };
                let scene = crate::crosscheck::scene_from(base, *dim, *alpha, *box_mm, *kn, *seed, &patch)?;
                crate::sweep::SweepSpec::new(scene, p_list.clone(), *seeds)?
            }
            _ => return Ok(None),
        }))
    }

    /// The output folder a command writes into, with its flag.
    fn out_dir(&self) -> Option<(&'static str, &PathBuf)> {
        match self {
            Cmd::Demo(DemoArgs { out }) | Cmd::Prepare(PrepareArgs { out, .. }) | Cmd::Sweep(SweepArgs { out, .. }) | Cmd::Export(ExportArgs { out, .. }) => Some(("--out", out)),
            Cmd::Reproduce(ReproduceArgs { out, .. }) => Some(("--out", out)),
            Cmd::Tradeoff(TradeoffArgs { out, .. }) | Cmd::Methods(MethodsArgs { out, .. }) | Cmd::Equivalence(EquivalenceArgs { out, .. }) => Some(("--out", out)),
            Cmd::Steps(StepsArgs { out, .. }) | Cmd::Stability(StabilityArgs { out }) | Cmd::Deviations(DeviationsArgs { out, .. }) | Cmd::Convergence(ConvergenceArgs { out, .. }) => Some(("--out", out)),
            Cmd::Shear(ShearArgs { out: Some(out), .. }) | Cmd::Tables(TablesArgs { out: Some(out), .. }) | Cmd::Crosscheck(CrosscheckArgs { out: Some(out), .. }) => Some(("--out", out)),
            Cmd::Bench(BenchArgs { dir, vs, scaling, .. }) if !vs.is_empty() || *scaling => Some(("--dir", dir)),
            Cmd::Gate(GateArgs { out, .. }) => Some(("--out", out)),
            _ => None,
        }
    }
}

/// What `bimix` without a command runs.
fn default_job() -> Cmd {
    Cmd::Reproduce(ReproduceArgs { scale: crate::analysis::tables::Scale::Reduced, seeds: 3, plan: None, shear_seeds: 1, jobs: 2, out: PathBuf::from("out/report") })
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
        if let Cmd::Bench(b) = &cmd {
            b.check_counts()?;
        }
        Ok(match &cmd {
            Cmd::Prepare(PrepareArgs { case, threads, scene, .. }) => {
                crate::protocol::thread_pool(*threads, "--threads")?;
                vec![case.scene(scene.as_ref())?]
            }
            Cmd::Scene(SceneArgs { case }) => vec![case.scene(None)?],
            Cmd::Export(ExportArgs { from: None, case, scene, .. }) => vec![case.scene(scene.as_ref())?],
            Cmd::Sweep(SweepArgs { jobs, threads, .. }) => {
                crate::protocol::thread_pool(*threads, "--threads")?;
                crate::protocol::thread_pool(*jobs, "--jobs")?;
                cmd.sweep_spec()?.into_iter().map(|spec| spec.scene).collect()
            }
            Cmd::Bench(BenchArgs { dim, alpha, n, from: None, vs, scaling: false, .. }) if vs.is_empty() => vec![crate::bench::bench_scene(*dim, *alpha, *n)?],
            Cmd::Crosscheck(_) => cmd.sweep_spec()?.into_iter().map(|spec| spec.scene).collect(),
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
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    // The command as a user would type it again (the program's own path as `bimix`).
    let command_line = std::iter::once("bimix".to_string()).chain(args.iter().skip(1).map(|a| a.to_string_lossy().into_owned())).collect::<Vec<_>>().join(" ");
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
    match run(cli, command_line) {
        Ok(code) => code,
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

/// Run the command; the exit code of a command that has its own (the gate's 1), else 0.
fn run(cli: Cli, command_line: String) -> Result<i32> {
    let cmd = cli.cmd.unwrap_or_else(default_job);
    if let Cmd::Gate(a) = cmd {
        if let Some((flag, dir)) = Some(("--out", &a.out)) {
            check_out(flag, dir)?;
        }
        return a.run(command_line);
    }
    if let Some((flag, dir)) = cmd.out_dir() {
        check_out(flag, dir)?;
    }
    let spec = cmd.sweep_spec()?;
    (match cmd {
        Cmd::Reproduce(a) => a.run(),
        Cmd::Render(a) => a.run(),
        Cmd::Demo(a) => a.run(),
        Cmd::Export(a) => a.run(),
        Cmd::Shear(a) => a.run(),
        Cmd::Measure(a) => a.run(),
        Cmd::Scene(a) => a.run(),
        Cmd::Prepare(a) => a.run(),
        Cmd::Sweep(a) => a.run(spec),
        Cmd::Tables(a) => a.run(),
        Cmd::Tradeoff(a) => a.run(),
        Cmd::Methods(a) => a.run(),
        Cmd::Equivalence(a) => a.run(),
        Cmd::Deviations(a) => a.run(),
        Cmd::Convergence(a) => a.run(),
        Cmd::Steps(a) => a.run(),
        Cmd::Stability(a) => a.run(),
        Cmd::Bench(a) => a.run(),
        Cmd::Crosscheck(a) => a.run(spec),
        Cmd::Gate(_) => unreachable!("the gate returned above"),
    })
    .map(|()| 0)
}

