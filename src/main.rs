//! The `bimix` command line.

use bimix::dim::{D2, D3};
use bimix::error::{BimixError, Result};
use bimix::protocol::{prepare::prepare, Monitor};
use bimix::scene::{Overrides, Scene};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "bimix", version, about = "DEM and cross-code validation for binary granular mixtures")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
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
    },
    /// Print the full default scene of a case as TOML.
    Scene {
        #[command(flatten)]
        case: CaseArgs,
    },
    /// Throughput (particle-steps per second) on settled packings, 1 and 2 threads.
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
        let mut s = match file {
            Some(f) => {
                let text = std::fs::read_to_string(f).map_err(|e| BimixError::io(f, e))?;
                let s = Scene::from_toml(&text)?;
                if let Some(d) = self.dim {
                    if d != s.dim {
                        return Err(BimixError::invalid("--dim", d, &format!("the scene file says dim = {}", s.dim)));
                    }
                }
                s
            }
            None => {
                let dim = self.dim.ok_or_else(|| BimixError::invalid("--dim", "(missing)", "give --dim 2 or 3, or --scene"))?;
                if dim != 2 && dim != 3 {
                    return Err(BimixError::invalid("--dim", dim, "must be 2 or 3"));
                }
                let alpha = self.alpha.ok_or_else(|| BimixError::invalid("--alpha", "(missing)", "give the size ratio"))?;
                let p = self.p.ok_or_else(|| BimixError::invalid("--p", "(missing)", "give P in percent"))?;
                if !(alpha.is_finite() && alpha >= 1.0) {
                    return Err(BimixError::invalid("--alpha", alpha, "the size ratio DL/DS must be >= 1"));
                }
                Scene::default_for(dim, alpha, p)
            }
        };
        s.override_with(&Overrides { alpha: self.alpha, p_percent: self.p, box_mm: self.box_mm, kn: self.kn, seed: self.seed });
        s.validate()?;
        Ok(s)
    }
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

fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Scene { case } => {
            print!("{}", case.scene(None)?.to_toml());
        }
        Cmd::Prepare { case, threads, out, scene } => {
            let s = case.scene(scene.as_ref())?;
            let bar = Bar::new();
            let res = prepare(&s, threads, &bar);
            bar.0.finish_and_clear();
            let p = res?;
            bimix::io::write_prepared(&out, &p)?;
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
        }
        Cmd::Bench { dim, alpha, n, steps, out } => {
            let s = bimix::bench::bench_scene(dim, alpha, n);
            eprintln!("settling a {dim}D packing of ~{n} particles (alpha {alpha}) ...");
            let rows = if dim == 2 { bench_rows::<D2>(&s, steps)? } else { bench_rows::<D3>(&s, steps)? };
            if let Some(o) = out {
                bimix::io::write_atomic(&o, serde_json::to_string_pretty(&rows).unwrap().as_bytes())?;
            }
        }
    }
    Ok(())
}

fn bench_rows<D: bimix::dim::Dim>(s: &Scene, steps: u64) -> Result<Vec<bimix::bench::Rate>> {
    let sim = bimix::bench::settled::<D>(s)?;
    let (r1, x1) = bimix::bench::rate(&sim, steps, 1)?;
    let (r2, x2) = bimix::bench::rate(&sim, steps, 2)?;
    println!("particles {}  steps {}  levels {}", r1.particles, steps, sim.neighbours.n_levels());
    println!("1 thread : {:.3e} particle-steps/s", r1.particle_steps_per_second);
    println!(
        "2 threads: {:.3e} particle-steps/s (x{:.2}), positions identical to 1 thread: {}",
        r2.particle_steps_per_second,
        r2.particle_steps_per_second / r1.particle_steps_per_second,
        x1 == x2
    );
    Ok(vec![r1, r2])
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
