//! `bench`: throughput on a settled packing, the race against the peers, the scaling study.

use super::progress::with_progress;
use crate::error::{BimixError, Result};
use crate::stats::spread;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(super) struct BenchArgs {
    #[arg(long, default_value_t = 2, value_parser = super::case::dimension)]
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
    /// Race these peers (yade, liggghts, lammps) on the three scenes (or the --dim/--alpha/--n
    /// one with --single); settled scenes and runs are kept under --dir, and the race resumes.
    #[arg(long, value_delimiter = ',')]
    pub(super) vs: Vec<crate::code::Code>,
    /// Thread (rank) counts: of the race, of the scaling study, and of a plain `bench` (each
    /// count timed in turn, the later ones compared with the first, bit for bit).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub(super) threads: Vec<usize>,
    /// Rounds of the race, of the scaling study and of a plain `bench`: every cell (scene, code,
    /// threads) or row is timed this many times, the rounds one after another, and reported as
    /// its median and range (a plain bench: the thread counts alternate, and each round's ratio
    /// is taken within the round).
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
    /// The protocol's own workload: prepare the --dim/--alpha/--n scene (or --scene) with the
    /// engine's clock on, on each of --threads; per stage: particle-steps/s against the settled
    /// result's, and where the time went (DIR/protocol.md, protocol.json).
    #[arg(long)]
    pub(super) protocol: bool,
    /// With --protocol: prepare this scene (a TOML file, as `bimix scene` writes) instead.
    #[arg(long, requires = "protocol")]
    pub(super) scene: Option<PathBuf>,
    /// Working and output folder of the race, the scaling study, --protocol and --processes.
    #[arg(long, default_value = "out/bench")]
    pub(super) dir: PathBuf,
    /// With --from: after each round, the same steps as two one-thread processes at once (each in
    /// its own folder under --dir): what the host gives two independent copies of the work, the
    /// yardstick for x2 that shares no code or memory with it.
    #[arg(long, requires = "from")]
    pub(super) processes: bool,
    /// A two-process copy (`--processes`): time one thread once and write only the rate to --out.
    #[arg(long, hide = true, requires_all = ["from", "out"])]
    pub(super) rate_only: bool,
    /// A two-process copy: hold the timed steps (after the warm-up) until this wall-clock time.
    #[arg(long, hide = true, requires = "rate_only")]
    pub(super) start_at_unix: Option<f64>,
}

impl BenchArgs {
    /// Every thread (rank) count between 1 and 1024, at least one, and 1 to 1000 rounds: checked
    /// before anything is settled or timed.
    pub(super) fn check_counts(&self) -> Result<()> {
        use crate::protocol::MAX_THREADS;
        const MAX_ROUNDS: usize = 1000;
        if self.threads.is_empty() {
            return Err(BimixError::invalid("--threads", "(none)", "give at least one thread count"));
        }
        if let Some(&t) = self.threads.iter().find(|&&t| t == 0 || t > MAX_THREADS) {
            return Err(BimixError::invalid("--threads", t, &format!("a thread count is 1 to {MAX_THREADS}")));
        }
        if !(1..=MAX_ROUNDS).contains(&self.repeats) {
            return Err(BimixError::invalid("--repeats", self.repeats, &format!("1 to {MAX_ROUNDS} rounds")));
        }
        Ok(())
    }

    pub(super) fn run(self) -> Result<()> {
        self.check_counts()?;
        let BenchArgs { dim, alpha, n, steps, out, uniform_grid, from, vs, threads, repeats, single, scaling, replot, protocol, scene, dir: bench_dir, processes, rate_only, start_at_unix } = self;
        if rate_only {
            // One copy of a two-process measurement: the parent reads the file, nothing is printed.
            let (Some(dir), Some(o)) = (from, out) else { unreachable!("clap requires --from and --out") };
            let at = start_at_unix.map(|t| std::time::UNIX_EPOCH + std::time::Duration::from_secs_f64(t.max(0.0)));
            let s = crate::protocol::load::load_scene(&dir)?;
            let rate = crate::with_dim!(s.dim, D => crate::bench::rate_from(&crate::protocol::load::load_prepared::<D>(&dir)?.1, steps, 1, at)?.0);
            return crate::io::write_atomic(&o, serde_json::to_string_pretty(&[rate]).unwrap().as_bytes());
        }
        if protocol {
            let s = match &scene {
                Some(f) => crate::io::read_text(f).and_then(|t| crate::scene::Scene::from_toml(&t)).map_err(|e| super::case::with_flag("--scene", e))?,
                None => crate::bench::bench_scene(dim, alpha, n)?,
            };
            let rows = with_progress(|bar| threads.iter().map(|&t| crate::bench::protocol::protocol_bench(&s, t, steps, bar)).collect::<Result<Vec<_>>>())?;
            let md: String = rows.iter().map(|r| r.markdown() + "\n").collect();
            print!("{md}");
            crate::io::write_atomic(&bench_dir.join("protocol.md"), format!("# The protocol's workload, stage by stage (`bimix bench --protocol`)\n\n{md}").as_bytes())?;
            crate::io::write_atomic(&bench_dir.join("protocol.json"), serde_json::to_string_pretty(&rows).unwrap().as_bytes())?;
            println!("-> {}/protocol.md, protocol.json", bench_dir.display());
            return Ok(());
        }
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
            let processes_exe = Some(std::env::current_exe().map_err(|e| BimixError::io("the bimix executable", e))?);
            let opts = crate::bench::race::RaceOptions { scenes, peers, threads, steps, repeats, out: bench_dir.clone(), processes_exe };
            with_progress(|bar| crate::bench::race::race(&opts, bar))?;
            print!("{}", std::fs::read_to_string(bench_dir.join("bench.md")).map_err(|e| BimixError::io(bench_dir.join("bench.md"), e))?);
            println!("-> {}/bench.json", bench_dir.display());
            return Ok(());
        }
        let rows = if let Some(dir) = from {
            let s = crate::protocol::load::load_scene(&dir)?;
            let copies = if processes {
                let exe = std::env::current_exe().map_err(|e| BimixError::io("the bimix executable", e))?;
                Some(Copies { exe, from: dir.clone(), work: bench_dir.join("processes") })
            } else {
                None
            };
            crate::with_dim!(s.dim, D => bench_sim::<D>(&crate::protocol::load::load_prepared(&dir)?.1, steps, uniform_grid, &threads, repeats, copies.as_ref())?)
        } else {
            let s = crate::bench::bench_scene(dim, alpha, n)?;
            eprintln!("settling a {dim}D packing of ~{n} particles (alpha {alpha}) ...");
            crate::with_dim!(dim, D => bench_sim::<D>(&crate::bench::settled::<D>(&s)?, steps, uniform_grid, &threads, repeats, None)?)
        };
        if let Some(o) = out {
            crate::io::write_atomic(&o, serde_json::to_string_pretty(&rows).unwrap().as_bytes())?;
        }
        Ok(())
    }
}

/// `--processes`: the executable to copy, the folder both copies time, where they run.
struct Copies {
    exe: PathBuf,
    from: PathBuf,
    work: PathBuf,
}

/// "1 thread" or "N threads".
fn threads_label(t: usize) -> String {
    if t == 1 { "1 thread".into() } else { format!("{t} threads") }
}

/// Time `sim` on each of `threads`, `rounds` times with the counts alternating, so that each
/// round's ratio to the first count is taken within minutes of the host's state; every run's
/// positions are compared bit for bit with the first's, and after each round the host's memory
/// sweep of the same bytes is timed on each count. Returns every round's rows, in order.
fn bench_sim<D: crate::dim::Dim>(
    sim: &crate::engine::Simulation<D>,
    steps: u64,
    uniform: bool,
    threads: &[usize],
    rounds: usize,
    copies: Option<&Copies>,
) -> Result<Vec<crate::bench::Rate>> {
    let first = threads[0]; // at least one: `BenchArgs::check_counts`
    if uniform {
        let mut u = sim.clone();
        u.use_uniform_grid();
        let (ru, _) = crate::bench::rate(&u, steps, 1)?;
        println!("uniform grid, 1 thread: {:.3e} particle-steps/s, one rebuild {:.2} ms", ru.particle_steps_per_second, ru.rebuild_ms);
    }
    // runs[k][c]: round k, thread count c; sweeps[k][c] likewise, in GB/s.
    let (mut runs, mut sweeps, mut pairs) = (vec![], vec![], vec![]);
    for _ in 0..rounds {
        let round = threads.iter().map(|&t| crate::bench::rate(sim, steps, t)).collect::<Result<Vec<_>>>()?;
        let bytes = round[0].0.heap_bytes();
        sweeps.push(threads.iter().map(|&t| crate::bench::host::sweep_rate(bytes, t)).collect::<Result<Vec<_>>>()?);
        if let Some(c) = copies {
            pairs.push(crate::bench::processes::two_processes(&c.exe, &c.from, steps, &c.work)?);
        }
        runs.push(round);
    }
    let (r0, x0) = &runs[0][0];
    let rate = |k: usize, c: usize| runs[k][c].0.particle_steps_per_second;
    let per_round = |f: &dyn Fn(usize) -> f64| (0..rounds).map(f).collect::<Vec<f64>>();
    let sci = |x: f64| format!("{x:.3e}");
    let two = |x: f64| format!("{x:.2}");
    let one = |x: f64| format!("{x:.1}");
    let rounds_note = if rounds > 1 { format!(", median [range] of {rounds} rounds") } else { String::new() };
    println!("particles {}  steps {}  grid levels {}  candidate pairs {}{rounds_note}", r0.particles, steps, sim.neighbours().n_levels(), r0.candidate_pairs);
    let width = threads.iter().map(|&t| threads_label(t).len()).max().unwrap_or(0);
    println!("{:width$}: {} particle-steps/s ({} rebuilds; one rebuild {:.2} ms)", threads_label(first), spread(&per_round(&|k| rate(k, 0)), sci, sci), r0.rebuilds, r0.rebuild_ms);
    for (c, &t) in threads.iter().enumerate().skip(1) {
        let same = runs.iter().all(|round| round[c].1 == *x0);
        println!(
            "{:width$}: {} particle-steps/s (x{}), positions identical to {}: {same}",
            threads_label(t),
            spread(&per_round(&|k| rate(k, c)), sci, sci),
            spread(&per_round(&|k| rate(k, c) / rate(k, 0)), two, two),
            threads_label(first),
        );
    }
    if rounds > 1 {
        println!("every round's positions identical to the first's: {}", runs.iter().all(|round| round[0].1 == *x0));
    }
    // The host's yardstick for the ratios: a memory-bound loop over as many bytes, right after.
    let each: Vec<String> = threads.iter().enumerate().map(|(c, &t)| format!("{} {} GB/s", threads_label(t), spread(&per_round(&|k| sweeps[k][c]), one, one))).collect();
    let last = threads.len() - 1;
    let ratio = if last > 0 { format!(" (x{})", spread(&per_round(&|k| sweeps[k][last] / sweeps[k][0]), two, two)) } else { String::new() };
    println!("memory sweep of the same {:.1} MB: {}{ratio}", r0.heap_bytes() as f64 / 1e6, each.join(", "));
    // Two independent copies of the one-thread work, as two processes at once.
    if !pairs.is_empty() {
        let alone = |k: usize| threads.iter().position(|&t| t == 1).map_or(f64::NAN, |c| rate(k, c));
        println!(
            "two 1-thread processes at once: {} particle-steps/s together (x{} of 1 thread alone in the same round), timed windows overlapping {}",
            spread(&per_round(&|k| pairs[k].total()), sci, sci),
            spread(&per_round(&|k| pairs[k].total() / alone(k)), two, two),
            spread(&per_round(&|k| 100.0 * pairs[k].overlap), |x| format!("{x:.0} %"), |x| format!("{x:.0}")),
        );
    }
    // What a fork costs the second thread: parked, or held awake (engine::KeepAwake).
    let h = crate::bench::host::handoff()?;
    println!(
        "hand-off to the other worker of a 2-thread pool: parked {:.1} us, held awake {:.2} us; std threads' round trip: condvar {:.1} us, spinning {:.2} us",
        h.rayon_parked_us, h.rayon_awake_us, h.condvar_round_trip_us, h.spin_round_trip_us
    );
    Ok(runs.into_iter().flatten().map(|(r, _)| r).collect())
}

