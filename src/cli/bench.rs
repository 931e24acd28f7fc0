//! `bench`: throughput on a settled packing, the race against the peers, the scaling study.

use super::progress::with_progress;
use crate::error::{BimixError, Result};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct BenchArgs {
    #[arg(long, default_value_t = 2)]
    pub(super) dim: u32,
    #[arg(long, default_value_t = 1.0)]
    pub(super) alpha: f64,
    /// Target particle count.
    #[arg(long, default_value_t = 10_000)]
    pub(super) n: usize,
    #[arg(long, default_value_t = 2_000)]
    pub(super) steps: u64,
    /// Write the rows as JSON here.
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// Also time a single uniform grid sized by the largest particle.
    #[arg(long)]
    pub(super) uniform_grid: bool,
    /// Time this prepared assembly (a `prepare` output folder) instead of settling one.
    #[arg(long)]
    pub(super) from: Option<PathBuf>,
    /// Race these peers (yade, liggghts) on the three scenes (or the --dim/--alpha/--n
    /// one with --single); settled scenes and runs are kept under --dir, and the race resumes.
    #[arg(long, value_delimiter = ',')]
    pub(super) vs: Vec<crate::code::Code>,
    /// Thread (rank) counts for the race and the scaling study.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub(super) threads: Vec<usize>,
    /// Rounds of the race and of the scaling study: every cell (scene, code, threads) or row is
    /// timed this many times, the rounds one after another, and reported as its median and range.
    #[arg(long, default_value_t = 3)]
    pub(super) repeats: usize,
    /// Race only the scene given by --dim, --alpha and --n.
    #[arg(long)]
    pub(super) single: bool,
    /// Cost per particle-step against N and alpha.
    #[arg(long)]
    pub(super) scaling: bool,
    /// With --scaling: redraw the charts from the recorded scaling.csv of each thread count, no timing.
    #[arg(long, requires = "scaling")]
    pub(super) replot: bool,
    /// Working and output folder of the race and the scaling study.
    #[arg(long, default_value = "out/bench")]
    pub(super) dir: PathBuf,
}

impl BenchArgs {
    pub(super) fn run(self) -> Result<()> {
        let BenchArgs { dim, alpha, n, steps, out, uniform_grid, from, vs, threads, repeats, single, scaling, replot, dir: bench_dir } = self;
        if scaling && replot {
            for &t in &threads {
                let dir = bench_dir.join(format!("scaling_t{t}"));
                crate::bench::scaling::replot(&dir)?;
                println!("-> {}/scaling_n.png, scaling_alpha.png", dir.display());
            }
            return Ok(());
        }
        if scaling {
            let rows = with_progress(|bar| {
                let mut rows = vec![];
                for &t in &threads {
                    rows.extend(crate::bench::scaling::scaling(&bench_dir.join(format!("scaling_t{t}")), &bench_dir, t, repeats, bar)?);
                }
                Ok(rows)
            })?;
            println!("study  dim  alpha  tiles x layers  particles  steps  threads  ns/particle-step  pairs/particle");
            for r in &rows {
                println!(
                    "{:5}  {:3}  {:5}  {:>14}  {:9}  {:5}  {:7}  {:16.1}  {:14.2}",
                    r.study, r.dim, r.alpha, format!("{} x {}", r.tiles, r.layers), r.particles, r.steps, r.threads, r.ns_per_particle_step, r.pairs_per_particle
                );
            }
            println!("-> {}/scaling_t*/scaling.csv, scaling_n.png, scaling_alpha.png", bench_dir.display());
            return Ok(());
        }
        if !vs.is_empty() {
            let peers = crate::code::Code::peers(&vs);
            let scenes = if single { vec![crate::bench::race::RaceScene::new(dim, alpha, n)] } else { crate::bench::race::default_scenes() };
            let opts = crate::bench::race::RaceOptions { scenes, peers, threads, steps, repeats, out: bench_dir.clone() };
            with_progress(|bar| crate::bench::race::race(&opts, bar))?;
            print!("{}", std::fs::read_to_string(bench_dir.join("bench.md")).map_err(|e| BimixError::io(bench_dir.join("bench.md"), e))?);
            println!("-> {}/bench.json", bench_dir.display());
            return Ok(());
        }
        let rows = if let Some(dir) = from {
            let s = crate::protocol::load::load_scene(&dir)?;
            crate::with_dim!(s.dim, D => bench_sim::<D>(&crate::protocol::load::load_prepared(&dir)?.1, steps, uniform_grid)?)
        } else {
            let s = crate::bench::bench_scene(dim, alpha, n)?;
            eprintln!("settling a {dim}D packing of ~{n} particles (alpha {alpha}) ...");
            crate::with_dim!(dim, D => bench_sim::<D>(&crate::bench::settled::<D>(&s)?, steps, uniform_grid)?)
        };
        if let Some(o) = out {
            crate::io::write_atomic(&o, serde_json::to_string_pretty(&rows).unwrap().as_bytes())?;
        }
        Ok(())
    }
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
    // The host's yardstick for x2: a memory-bound loop over as many bytes, right after.
    let bytes = r1.heap_bytes();
    let (g1, g2) = (crate::bench::host::sweep_rate(bytes, 1)?, crate::bench::host::sweep_rate(bytes, 2)?);
    println!("memory sweep of the same {:.1} MB: 1 thread {g1:.1} GB/s, 2 threads {g2:.1} GB/s (x{:.2})", bytes as f64 / 1e6, g2 / g1);
    Ok(vec![r1, r2])
}

