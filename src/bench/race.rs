//! The race (`bimix bench --vs yade,liggghts,lammps`): the same settled scenes, the same number of steps,
//! in bimix, YADE, LIGGGHTS and LAMMPS, on 1 and 2 threads (YADE `-j`) or MPI ranks (LIGGGHTS, LAMMPS).
//!
//! Each scene is prepared once by bimix's own protocol (cached under `OUT/scenes/NAME`, reused when
//! its scene.toml is unchanged), exported with `export_prepared`, and run with every wall fixed where
//! the preparation left it (no servo: in YADE it is a Python call per step, which would time Python,
//! not the engine). Gravity, local damping, contact law, timestep and skin are the exported scene's.
//! Only the stepping loop is timed, after 10 warm-up steps, in every code. Every cell (scene,
//! code, threads) is run `repeats` times in rounds (round k runs every code once before round k + 1
//! starts), so that a burst of load on a shared machine hits one round, not one code; the table
//! gives each cell's median and range, and ratios as the median of the same round's ratios. Rows
//! are written to `bench.json` after each run (atomically), so an interrupted race resumes where it
//! stopped.

use super::{bench_scene, rate};
use crate::crosscheck::peers;
use crate::dim::Dim;
use crate::error::{BimixError, Result};
use crate::code::{Code, Peer};
use crate::export::export_prepared_for_race;
use crate::protocol::{load::load_prepared, Monitor};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One benchmark scene: a `bench_scene` of about `n` particles at P = 50 %.
#[derive(Clone, Debug, PartialEq)]
pub struct RaceScene {
    pub name: String,
    pub dim: u32,
    pub alpha: f64,
    pub n: usize,
}

impl RaceScene {
    pub fn new(dim: u32, alpha: f64, n: usize) -> Self {
        RaceScene { name: format!("{dim}d_alpha{alpha}_n{n}"), dim, alpha, n }
    }
    /// In 3D the contact-modulus rule (kn = 4 Ec R_min) is replaced by its value for two small
    /// spheres as a per-particle constant (4e4 N/m, 2e4 per contact): the peers take one
    /// stiffness per contact type, and the race must run the same model in every code.
    pub fn scene(&self) -> Result<Scene> {
        let mut s = bench_scene(self.dim, self.alpha, self.n)?;
        if self.dim == 3 {
            s.override_with(&crate::scene::CaseOptions { kn: Some(4e4), ..Default::default() });
        }
        Ok(s)
    }
}

/// The three scenes: 2D ~10^4 disks, 3D ~10^4 spheres, 2D alpha 9.5.
pub fn default_scenes() -> Vec<RaceScene> {
    vec![RaceScene::new(2, 2.0, 10_000), RaceScene::new(3, 1.4, 10_000), RaceScene::new(2, 9.5, 10_000)]
}

/// A row of bench.json.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RaceRow {
    pub scene: String,
    pub code: crate::code::Code,
    /// Threads (bimix, YADE) or MPI ranks (LIGGGHTS).
    pub threads: usize,
    pub particles: usize,
    pub steps: u64,
    /// The timed steps only, s.
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    /// bimix's rate on the same scene and thread count over this code's: how many times faster
    /// bimix is (1 for bimix itself).
    pub ratio_vs_bimix: f64,
    /// Largest particle displacement over the timed steps, m: a settled packing barely moves, in
    /// every code (a check that the peers ran the same scene).
    pub max_displacement_m: f64,
    /// Which round of the race (0-based); rows of older races, one round, read as 0.
    #[serde(default)]
    pub repeat: usize,
    /// bimix rows: GB/s of the host's memory sweep over as many bytes as the simulation holds, on
    /// the row's thread count, timed right after it ([`super::host`]): what the host gave a
    /// memory-bound loop of that size in that minute. None for the peers and for older rows.
    #[serde(default)]
    pub host_sweep_gbps: Option<f64>,
    /// bimix rows: the host's hand-off costs measured right after the round's bimix cells
    /// ([`super::host::handoff`]). None for the peers and for older rows.
    #[serde(default)]
    pub handoff: Option<super::host::Handoff>,
    /// bimix 1-thread rows: the same steps as two one-thread processes at once, timed right after
    /// the round's bimix cells ([`super::processes`]): what the host gives two independent copies
    /// of the work. None for the peers, other rows and older rows.
    #[serde(default)]
    pub two_processes: Option<super::processes::TwoProcesses>,
}

pub struct RaceOptions {
    pub scenes: Vec<RaceScene>,
    pub peers: Vec<Peer>,
    pub threads: Vec<usize>,
    pub steps: u64,
    /// Rounds of the race: every cell is timed this many times (at least 1).
    pub repeats: usize,
    pub out: PathBuf,
    /// bimix's executable, to time the two-process yardstick beside each round's bimix cells
    /// (None: not timed, e.g. from a test binary, which is not bimix).
    pub processes_exe: Option<PathBuf>,
}

/// The settled scene's `prepare` folder, made (on 2 threads) unless a matching one is there.
pub fn settled_scene(rs: &RaceScene, out: &Path, monitor: &dyn Monitor) -> Result<PathBuf> {
    crate::studies::prepared(&rs.scene()?, &out.join("scenes").join(&rs.name), monitor)
}

/// bimix on the prepared folder, walls fixed, for each thread count; the thread counts must give
/// bit-identical positions (else an error: the result would depend on the machine).
fn run_bimix<D: Dim>(dir: &Path, name: &str, steps: u64, threads: &[usize], repeat: usize, copies: Option<(&Path, &Path)>) -> Result<Vec<RaceRow>>
where
    crate::engine::Simulation<D>: Clone,
{
    let (_, mut sim) = load_prepared::<D>(dir)?;
    sim.servo = None;
    let mut rows = vec![];
    let mut first: Option<(usize, Vec<f64>)> = None;
    for &t in threads {
        let (r, pos) = rate(&sim, steps, t)?;
        let host = super::host::sweep_rate(r.heap_bytes(), t)?;
        match &first {
            None => first = Some((t, pos)),
            Some((t0, p0)) if *p0 != pos => {
                return Err(BimixError::Input {
                    what: format!("race scene {name}"),
                    detail: format!("{t} threads gave other positions than {t0}: the run is not deterministic"),
                })
            }
            _ => {}
        }
        rows.push(RaceRow {
            scene: name.into(),
            code: crate::code::Code::Bimix,
            threads: t,
            particles: r.particles,
            steps,
            wall_seconds: r.wall_seconds,
            particle_steps_per_second: r.particle_steps_per_second,
            ratio_vs_bimix: 1.0,
            max_displacement_m: r.max_displacement_m,
            repeat,
            host_sweep_gbps: Some(host),
            handoff: None,
            two_processes: None,
        });
    }
    let handoff = super::host::handoff()?;
    for r in &mut rows {
        r.handoff = Some(handoff);
    }
    if let (Some((exe, work)), Some(row)) = (copies, rows.iter_mut().find(|r| r.threads == 1)) {
        row.two_processes = Some(super::processes::two_processes(exe, dir, steps, work)?);
    }
    Ok(rows)
}

pub fn read_rows(path: &Path) -> Vec<RaceRow> {
    std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default()
}

/// Run the race; returns all rows (kept ones from an earlier run included) with ratios filled in.
pub fn race(o: &RaceOptions, monitor: &dyn Monitor) -> Result<Vec<RaceRow>> {
    for &t in &o.threads {
        if t == 0 {
            return Err(BimixError::Input { what: "--threads".into(), detail: "0 threads".into() });
        }
    }
    let json = o.out.join("bench.json");
    let mut rows: Vec<RaceRow> = read_rows(&json).into_iter().filter(|r| r.steps == o.steps).collect();
    if o.repeats == 0 {
        return Err(BimixError::Input { what: "--repeats".into(), detail: "0 rounds: at least one is needed".into() });
    }
    let have = |rows: &[RaceRow], scene: &str, code: Code, t: usize, k: usize| {
        rows.iter().any(|r| r.scene == scene && r.code == code && r.threads == t && r.repeat == k)
    };
    let save = |rows: &mut Vec<RaceRow>| -> Result<()> {
        fill_ratios(rows);
        crate::io::write_atomic(&json, serde_json::to_string_pretty(rows).expect("json").as_bytes())
    };
    for rs in &o.scenes {
        monitor.stage(&rs.name);
        // Rows are kept by scene name: a scene settled anew (its definition changed) voids them.
        let was_settled = crate::studies::holds(&o.out.join("scenes").join(&rs.name), &rs.scene()?);
        let dir = settled_scene(rs, &o.out, monitor)?;
        if !was_settled {
            rows.retain(|r| r.scene != rs.name);
        }
        let export_dir = |code: Peer| o.out.join("runs").join(&rs.name).join(code.name()).join("export");
        for &code in &o.peers {
            export_prepared_for_race(&dir, code, &export_dir(code))?;
        }
        for k in 0..o.repeats {
            if o.threads.iter().any(|&t| !have(&rows, &rs.name, Code::Bimix, t, k)) {
                rows.retain(|r| !(r.scene == rs.name && r.code == Code::Bimix && r.repeat == k));
                monitor.tick(0, &format!("bimix, round {} of {}", k + 1, o.repeats));
                let work = o.out.join("runs").join(&rs.name).join("bimix").join(format!("processes_r{k}"));
                let copies = o.processes_exe.as_deref().map(|exe| (exe, work.as_path()));
                let new = crate::with_dim!(rs.dim, D => run_bimix::<D>(&dir, &rs.name, o.steps, &o.threads, k, copies)?);
                rows.extend(new);
                save(&mut rows)?;
            }
            for &code in &o.peers {
                let cname = code.name();
                let export = export_dir(code);
                for &t in &o.threads {
                    if have(&rows, &rs.name, code.code(), t, k) {
                        continue;
                    }
                    monitor.tick(0, &format!("{cname} on {t} thread(s), round {} of {}", k + 1, o.repeats));
                    let run_dir = o.out.join("runs").join(&rs.name).join(cname).join(format!("t{t}_r{k}"));
                    let r = peers::race(code, &export, &run_dir, o.steps, t)?;
                    rows.push(RaceRow {
                        scene: rs.name.clone(),
                        code: code.code(),
                        threads: t,
                        particles: r.particles,
                        steps: o.steps,
                        wall_seconds: r.wall_seconds,
                        particle_steps_per_second: r.particles as f64 * o.steps as f64 / r.wall_seconds,
                        ratio_vs_bimix: f64::NAN,
                        max_displacement_m: r.max_displacement_m,
                        repeat: k,
                        host_sweep_gbps: None,
                        handoff: None,
                        two_processes: None,
                    });
                    save(&mut rows)?;
                }
            }
        }
    }
    save(&mut rows)?;
    write_table(&rows, &o.out.join("bench.md"))?;
    Ok(rows)
}

/// ratio_vs_bimix = bimix's rate / the row's rate, same scene, thread count and round.
pub fn fill_ratios(rows: &mut [RaceRow]) {
    let base: Vec<(String, usize, usize, f64)> =
        rows.iter().filter(|r| r.code == Code::Bimix).map(|r| (r.scene.clone(), r.threads, r.repeat, r.particle_steps_per_second)).collect();
    for r in rows.iter_mut() {
        let b = base.iter().find(|b| b.0 == r.scene && b.1 == r.threads && b.2 == r.repeat).map(|b| b.3);
        r.ratio_vs_bimix = b.map_or(f64::NAN, |b| b / r.particle_steps_per_second);
    }
}

/// bench.md: one line per scene and code; per thread count the median rate over the rounds with
/// its range, the ratios as medians of the same round's ratios, and x2 likewise.
pub fn write_table(rows: &[RaceRow], path: &Path) -> Result<()> {
    use crate::stats::{median, spread};
    use std::fmt::Write;
    let rounds = rows.iter().map(|r| r.repeat + 1).max().unwrap_or(0);
    let mut s = String::new();
    let _ = writeln!(s, "# The race: particle-steps per second on the same settled scenes\n");
    let _ = writeln!(
        s,
        "Written by `bimix bench --vs yade,liggghts,lammps`; rows in bench.json ({rounds} round(s): every cell timed once per round, each round running every code before the next starts). Rates: the median over the rounds, [min - max] beside it. bimix / code = how many times faster bimix is on the same thread count (the median of the same round's ratios); x2 = the code's own rate on 2 threads (ranks) over 1 (median of the rounds' ratios); host x2 (bimix rows) = the same for a memory-bound sweep over as many bytes as bimix's simulation holds, timed right after each bimix cell on as many long-lived threads: what this host gives a loop of that working set from a second core, in the same minutes; 2 processes (bimix rows) = the same steps as two one-thread bimix processes at once (no shared code, memory or hand-off; their timed windows start together) over one thread alone in the same round, median [range] of the rounds: what this host gives two independent copies of the work, the yardstick for x2; hand-off (bimix rows) = how long a job forked in a two-thread rayon pool takes to start on the other worker when that worker has parked / when bimix holds it awake (`engine::KeepAwake`), microseconds, median of the rounds.\n"
    );
    let _ = writeln!(
        s,
        "Each peer at its best settings for these scenes: the box trimmed to the lid (`export_prepared_for_race`: no empty headroom for a domain decomposition to split); LIGGGHTS `processors * 1 1` in 2D and `* * 1` in 3D (ranks split the width the particles fill, so each of 2 ranks holds half of them), `newton off`, `neighbor SKIN bin` (SKIN: the scene's Verlet skin, `integration.skin_fraction` x DS, the same for every code), `pair_style gran model hooke/stiffness` with `tangential no_history` for these frictionless scenes; LAMMPS the same decomposition and skin, `pair_style granular` `hooke` with `tangential linear_nohistory 0 0`, `fix nve/sphere disc` in 2D (no newton setting: its default); YADE `-jT` (OpenMP threads), `InsertionSortCollider` with `verletDist` = the skin and `Law2_ScGeom_FrictPhys_CundallStrack` with friction 0; bimix `--threads T`. Timed: the stepping loop only, after 10 warm-up steps, walls fixed.\n"
    );
    let _ = writeln!(s, "| scene | code | particles | steps | 1 thread | 2 threads | bimix / code (1) | bimix / code (2) | x2 | 2 processes | host x2 | hand-off parked / awake (us) | max displacement (m) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut keys: Vec<(String, Code)> = vec![];
    for r in rows {
        if !keys.contains(&(r.scene.clone(), r.code)) {
            keys.push((r.scene.clone(), r.code));
        }
    }
    for (scene, code) in keys {
        let cell = |t: usize| -> Vec<&RaceRow> { rows.iter().filter(|r| r.scene == scene && r.code == code && r.threads == t).collect() };
        let (c1, c2) = (cell(1), cell(2));
        let any = c1.first().or(c2.first()).expect("key from rows");
        let rate = |c: &[&RaceRow]| -> String {
            if c.is_empty() {
                return "-".into();
            }
            let v: Vec<f64> = c.iter().map(|r| r.particle_steps_per_second).collect();
            spread(&v, |m| format!("{m:.3e}"), |x| format!("{x:.2e}"))
        };
        let ratio = |c: &[&RaceRow]| -> String {
            let v: Vec<f64> = c.iter().map(|r| r.ratio_vs_bimix).filter(|x| x.is_finite()).collect();
            if v.is_empty() {
                "-".into()
            } else {
                format!("{:.1}", median(&v))
            }
        };
        // 2 threads over 1 of the same round, for each round that has both (and the value).
        let per_round = |of: &dyn Fn(&RaceRow) -> Option<f64>| -> Vec<f64> {
            c1.iter().filter_map(|a| Some(of(c2.iter().find(|b| b.repeat == a.repeat)?)? / of(a)?)).collect()
        };
        let x2 = per_round(&|r| Some(r.particle_steps_per_second));
        let x2 = if x2.is_empty() { "-".to_string() } else { format!("{:.2}", median(&x2)) };
        let host = per_round(&|r| r.host_sweep_gbps);
        let two = |x: f64| format!("{x:.2}");
        let host = if host.is_empty() { "-".to_string() } else { spread(&host, two, two) };
        let procs: Vec<f64> = c1.iter().filter_map(|r| Some(r.two_processes?.total() / r.particle_steps_per_second)).collect();
        let procs = if procs.is_empty() { "-".to_string() } else { spread(&procs, two, two) };
        let hand = |of: fn(&super::host::Handoff) -> f64| -> Vec<f64> { c1.iter().chain(&c2).filter_map(|r| r.handoff.as_ref().map(of)).collect() };
        let (parked, awake) = (hand(|h| h.rayon_parked_us), hand(|h| h.rayon_awake_us));
        let hand = if parked.is_empty() { "-".to_string() } else { format!("{:.1} / {:.2}", median(&parked), median(&awake)) };
        let dmax = rows.iter().filter(|r| r.scene == scene && r.code == code).map(|r| r.max_displacement_m).fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "| {scene} | {code} | {} | {} | {} | {} | {} | {} | {x2} | {procs} | {host} | {hand} | {dmax:.1e} |",
            any.particles,
            any.steps,
            rate(&c1),
            rate(&c2),
            ratio(&c1),
            ratio(&c2),
        );
    }
    crate::io::write_atomic(path, s.as_bytes())
}
