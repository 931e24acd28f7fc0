//! Running the peer codes as real processes, with their logs kept.
//!
//! Two drivers per code: the preparation protocol (`prepare.py` / `prepare.in`) and the timed
//! benchmark (`race.py` / `race.in`); both build the model from the same shared scene file
//! (`bimix_scene.py` / `setup.in`). LIGGGHTS and LAMMPS run the same way (`-in`, `-var`, `-log`,
//! MPI ranks through mpirun).

use crate::error::{BimixError, Result};
use crate::code::Peer;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn on_path(exe: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(exe)).find(|p| p.is_file())
}

/// Which of a peer's drivers to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Driver {
    Prepare,
    Race,
    /// The direct shear test of a prepared assembly (LAMMPS and YADE; LIGGGHTS not yet).
    Shear,
}

/// The executable and the driver file for `code`, or an error saying how to install it.
pub fn locate(code: Peer) -> Result<(PathBuf, PathBuf)> {
    locate_driver(code, Driver::Prepare)
}

/// The drivers, compiled in: a pip-installed bimix has no source tree to find them in.
const DRIVERS: [(&str, &str); 14] = [
    ("yade_scripts/prepare.py", include_str!("../../yade_scripts/prepare.py")),
    ("yade_scripts/race.py", include_str!("../../yade_scripts/race.py")),
    ("yade_scripts/shear.py", include_str!("../../yade_scripts/shear.py")),
    ("yade_scripts/bimix_scene.py", include_str!("../../yade_scripts/bimix_scene.py")),
    ("liggghts_inputs/prepare.in", include_str!("../../liggghts_inputs/prepare.in")),
    ("liggghts_inputs/race.in", include_str!("../../liggghts_inputs/race.in")),
    ("liggghts_inputs/readback.in", include_str!("../../liggghts_inputs/readback.in")),
    ("liggghts_inputs/setup.in", include_str!("../../liggghts_inputs/setup.in")),
    ("lammps_inputs/lid.in", include_str!("../../lammps_inputs/lid.in")),
    ("lammps_inputs/prepare.in", include_str!("../../lammps_inputs/prepare.in")),
    ("lammps_inputs/race.in", include_str!("../../lammps_inputs/race.in")),
    ("lammps_inputs/readback.in", include_str!("../../lammps_inputs/readback.in")),
    ("lammps_inputs/setup.in", include_str!("../../lammps_inputs/setup.in")),
    ("lammps_inputs/shear.in", include_str!("../../lammps_inputs/shear.in")),
];

/// Where the drivers are: the source tree this bimix was built from when it is still there (so an
/// edited driver is the one that runs), else the compiled-in copies, written once per version and
/// content into a folder of the temporary directory.
fn driver_root() -> Result<PathBuf> {
    let source = Path::new(env!("CARGO_MANIFEST_DIR"));
    if DRIVERS.iter().all(|(f, _)| source.join(f).is_file()) {
        return Ok(source.to_path_buf());
    }
    embedded_root()
}

fn embedded_root() -> Result<PathBuf> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    DRIVERS.hash(&mut h);
    let root = std::env::temp_dir().join(format!("bimix-drivers-{}-{:016x}", env!("CARGO_PKG_VERSION"), h.finish()));
    for (f, text) in DRIVERS {
        let path = root.join(f);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            crate::io::write_atomic(&path, text.as_bytes())?;
        }
    }
    Ok(root)
}

pub fn locate_driver(code: Peer, driver: Driver) -> Result<(PathBuf, PathBuf)> {
    let root = driver_root()?;
    let (exe, file, env) = match (code, driver) {
        (Peer::Yade, Driver::Prepare) => ("yade", "yade_scripts/prepare.py", "BIMIX_YADE_DRIVER"),
        (Peer::Liggghts, Driver::Prepare) => ("liggghts", "liggghts_inputs/prepare.in", "BIMIX_LIGGGHTS_DRIVER"),
        (Peer::Yade, Driver::Race) => ("yade", "yade_scripts/race.py", "BIMIX_YADE_RACE"),
        (Peer::Liggghts, Driver::Race) => ("liggghts", "liggghts_inputs/race.in", "BIMIX_LIGGGHTS_RACE"),
        (Peer::Lammps, Driver::Prepare) => ("lmp", "lammps_inputs/prepare.in", "BIMIX_LAMMPS_DRIVER"),
        (Peer::Lammps, Driver::Race) => ("lmp", "lammps_inputs/race.in", "BIMIX_LAMMPS_RACE"),
        (Peer::Lammps, Driver::Shear) => ("lmp", "lammps_inputs/shear.in", "BIMIX_LAMMPS_SHEAR"),
        (Peer::Yade, Driver::Shear) => ("yade", "yade_scripts/shear.py", "BIMIX_YADE_SHEAR"),
        (Peer::Liggghts, Driver::Shear) => {
            let why = code.no_shear_driver().unwrap_or_default();
            return Err(BimixError::External {
                code: code.to_string(),
                detail: format!("bimix has no direct shear driver for {code} ({why}); lammps_inputs/shear.in and yade_scripts/shear.py are the ones there are"),
            });
        }
    };
    let driver = std::env::var_os(env).map(PathBuf::from).unwrap_or_else(|| root.join(file));
    let package = if code == Peer::Lammps { "lammps" } else { exe };
    let exe_path = on_path(exe).ok_or_else(|| BimixError::External {
        code: exe.into(),
        detail: format!("`{exe}` is not on PATH; install it with `apt-get update && apt-get install -y {package}` (Debian)"),
    })?;
    if !driver.is_file() {
        return Err(BimixError::External { code: exe.into(), detail: format!("driver {} not found (set {env})", driver.display()) });
    }
    Ok((exe_path, driver))
}

/// The command line of `driver` for `code` on `threads` threads (YADE -j) or MPI ranks (LIGGGHTS).
fn command(code: Peer, driver: Driver, export: &Path, out: &Path, threads: usize, steps: u64) -> Result<(PathBuf, Command)> {
    let (exe, file) = locate_driver(code, driver)?;
    // Absolute paths: the peer runs with its output folder as working directory.
    let absolute = |p: &Path| std::path::absolute(p).map_err(|e| BimixError::io(p, e));
    let (export, out, file) = (&absolute(export)?, &absolute(out)?, &absolute(&file)?);
    let cmd = match code {
        Peer::Yade => {
            let mut c = Command::new(&exe);
            c.arg("-n").arg(format!("-j{threads}")).arg("-x").arg(file).arg(export).arg(out);
            if driver == Driver::Race {
                c.arg(steps.to_string());
            }
            c
        }
        Peer::Liggghts | Peer::Lammps => {
            // stdbuf keeps the error message when LIGGGHTS calls MPI_Abort (peers.md).
            let mut c = Command::new("stdbuf");
            c.args(["-oL", "-eL"]);
            if threads > 1 {
                let mpirun = on_path("mpirun").ok_or_else(|| BimixError::External {
                    code: "mpirun".into(),
                    detail: format!("{code} on {threads} ranks needs `mpirun` (apt-get install -y openmpi-bin)"),
                })?;
                c.arg(mpirun).args(["--allow-run-as-root", "--oversubscribe", "-np"]).arg(threads.to_string());
            }
            c.arg(&exe).arg("-in").arg(file);
            let dir = file.parent().unwrap_or(Path::new("."));
            c.arg("-var").arg("drivers").arg(dir).arg("-var").arg("export").arg(export).arg("-var").arg("out").arg(out);
            if driver == Driver::Race {
                c.arg("-var").arg("steps").arg(steps.to_string()).arg("-var").arg("ranks").arg(threads.to_string());
            }
            c.arg("-log").arg(out.join(crate::protocol::load::log_file(code.code())));
            c
        }
    };
    Ok((exe, cmd))
}

/// LAMMPS' decks cannot print their own version: they write "log", and this puts in the one
/// the log's first line names ("LAMMPS (29 Sep 2021 - Update 2)").
fn fill_version(v: &mut serde_json::Value, out: &Path) {
    if v["version"] == "log" {
        if let Some(ver) = crate::protocol::load::lammps_version(out) {
            v["version"] = serde_json::json!(ver);
        }
    }
}

/// Start `cmd` in its own folder `out` (made if missing; its working directory), stdin empty, stdout
/// and stderr into `log`. The peers' runs and bimix's own copies (`bench --processes`) start so.
pub(crate) fn spawn_logged(exe: &Path, mut cmd: Command, out: &Path, log: &Path) -> Result<std::process::Child> {
    std::fs::create_dir_all(out).map_err(|e| BimixError::io(out, e))?;
    let logf = std::fs::File::create(log).map_err(|e| BimixError::io(log, e))?;
    let errf = logf.try_clone().map_err(|e| BimixError::io(log, e))?;
    // The run's own folder is its working directory: whatever a peer writes beside its outputs
    // (LIGGGHTS' restart_forced_*.data when it is signalled, YADE's history) stays there.
    cmd.current_dir(out).stdin(Stdio::null()).stdout(logf).stderr(errf);
    cmd.spawn().map_err(|e| BimixError::External { code: exe.display().to_string(), detail: e.to_string() })
}

/// An exit failure of `exe` as an error quoting the last lines of its log.
pub(crate) fn check_exit(exe: &Path, status: std::process::ExitStatus, log: &Path) -> Result<()> {
    if status.success() {
        return Ok(());
    }
    let tail = std::fs::read_to_string(log).unwrap_or_default();
    let tail: Vec<&str> = tail.lines().rev().take(8).collect();
    Err(BimixError::External {
        code: exe.display().to_string(),
        detail: format!("exited with {status}; last lines of {}:\n{}", log.display(), tail.into_iter().rev().collect::<Vec<_>>().join("\n")),
    })
}

/// Run `cmd` with stdout and stderr into `log`; an exit failure is an error quoting the log's end.
/// Returns the process's wall time, s.
fn run_logged(exe: &Path, mut cmd: Command, out: &Path, log: &Path) -> Result<f64> {
    cmd.env("OMP_NUM_THREADS", "1");
    let t0 = std::time::Instant::now();
    let status = spawn_logged(exe, cmd, out, log)?.wait().map_err(|e| BimixError::External { code: exe.display().to_string(), detail: e.to_string() })?;
    let secs = t0.elapsed().as_secs_f64();
    check_exit(exe, status, log)?;
    Ok(secs)
}

/// Read the JSON file a driver must leave behind, or say that it did not (quoting ERROR lines).
fn driver_output(exe: &Path, path: &Path, log: &Path) -> Result<serde_json::Value> {
    if !path.exists() {
        let tail = std::fs::read_to_string(log).unwrap_or_default();
        let err: Vec<&str> = tail.lines().filter(|l| l.contains("ERROR")).collect();
        return Err(BimixError::External {
            code: exe.display().to_string(),
            detail: format!("finished without writing {}: {}", path.display(), err.join("; ")),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|e| BimixError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| BimixError::External { code: exe.display().to_string(), detail: format!("{}: {e}", path.display()) })
}

/// Run the peer's protocol driver on an export folder; stdout and stderr go to `log`.
pub fn run(code: Peer, export: &Path, out: &Path, log: &Path) -> Result<()> {
    let (exe, cmd) = command(code, Driver::Prepare, export, out, 1, 0)?;
    let secs = run_logged(&exe, cmd, out, log)?;
    let run = out.join("run.json");
    let mut v = driver_output(&exe, &run, log)?;
    // The measurement needs the scene; the LAMMPS-family decks cannot time themselves
    // (wall_seconds = -1) and LAMMPS' cannot name its version ("log"): fill them in.
    std::fs::copy(export.join("scene.toml"), out.join("scene.toml")).map_err(|e| BimixError::io(out.join("scene.toml"), e))?;
    let untimed = v["wall_seconds"].as_f64().unwrap_or(-1.0) < 0.0;
    let unversioned = v["version"] == "log";
    if untimed {
        v["wall_seconds"] = serde_json::json!(secs);
    }
    fill_version(&mut v, out);
    if untimed || unversioned {
        crate::io::write_atomic(&run, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
    }
    Ok(())
}

/// Run the peer's direct shear driver on a shear export (`bimix export --from DIR --shear-case K`)
/// and read its test back into bimix's shear schema (OUT/shear.csv, OUT/summary.json).
pub fn shear(code: Peer, export: &Path, out: &Path) -> Result<crate::record::ShearOutcome> {
    let log = out.join(format!("{code}.log"));
    let _ = std::fs::remove_file(out.join("run.json"));
    let (exe, cmd) = command(code, Driver::Shear, export, out, 1, 0)?;
    let run = out.join("run.json");
    let (secs, mut v) = match run_logged(&exe, cmd, out, &log).and_then(|secs| Ok((secs, driver_output(&exe, &run, &log)?))) {
        Ok(r) => r,
        Err(e) => {
            // The rotations' damping is a Python callback: say which packages it needs.
            let lammps_log = std::fs::read_to_string(out.join(crate::protocol::load::log_file(code.code()))).unwrap_or_default();
            let text = std::fs::read_to_string(&log).unwrap_or_default() + &lammps_log;
            if text.contains("No module named") {
                return Err(BimixError::External {
                    code: exe.display().to_string(),
                    detail: "the shear driver's Python callback cannot import lammps or numpy: apt-get install -y python3-lammps python3-numpy".into(),
                });
            }
            return Err(e);
        }
    };
    if v["wall_seconds"].as_f64().unwrap_or(-1.0) < 0.0 {
        v["wall_seconds"] = serde_json::json!(secs);
    }
    fill_version(&mut v, out);
    crate::io::write_atomic(&run, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
    let o = crate::protocol::load::measure_peer_shear(out)?;
    crate::io::write_shear(out, &o)?;
    Ok(o)
}

/// What a peer's race driver reports (race.json).
#[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
pub struct RaceRun {
    pub code: crate::code::Code,
    pub version: String,
    pub threads: usize,
    pub particles: usize,
    pub steps: u64,
    /// The timed steps only (LIGGGHTS: its "Loop time" line), s.
    pub wall_seconds: f64,
    pub max_displacement_m: f64,
}

/// Time `steps` steps of the exported scene in `code` on `threads` threads/ranks.
pub fn race(code: Peer, export: &Path, out: &Path, steps: u64, threads: usize) -> Result<RaceRun> {
    let log = out.join("race.log");
    let _ = std::fs::remove_file(out.join("race.json"));
    let (exe, cmd) = command(code, Driver::Race, export, out, threads, steps)?;
    run_logged(&exe, cmd, out, &log)?;
    let mut v = driver_output(&exe, &out.join("race.json"), &log)?;
    fill_version(&mut v, out);
    if v["wall_seconds"].as_f64().unwrap_or(-1.0) < 0.0 {
        let log = out.join(crate::protocol::load::log_file(code.code()));
        let text = std::fs::read_to_string(&log).unwrap_or_default();
        v["wall_seconds"] = serde_json::json!(loop_time(&text, steps).ok_or_else(|| BimixError::External {
            code: exe.display().to_string(),
            detail: format!("no \"Loop time of ... for {steps} steps\" line in {}", log.display()),
        })?);
    }
    let run: RaceRun = serde_json::from_value(v)
        .map_err(|e| BimixError::External { code: exe.display().to_string(), detail: format!("race.json: {e}") })?;
    if run.steps != steps || run.threads != threads {
        return Err(BimixError::External {
            code: exe.display().to_string(),
            detail: format!("ran {} steps on {} threads, asked for {steps} on {threads}", run.steps, run.threads),
        });
    }
    Ok(run)
}

/// The time of the last LAMMPS/LIGGGHTS run of `steps` steps: "Loop time of T on R procs for S steps".
pub fn loop_time(log: &str, steps: u64) -> Option<f64> {
    crate::protocol::load::loop_times(log).into_iter().rev().find(|t| t.1 == steps).map(|t| t.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn reads_the_loop_time_of_the_timed_run() {
        let log = "Loop time of 0.0123 on 1 procs for 10 steps with 100 atoms\n\nLoop time of 4.56 on 2 procs for 2000 steps with 10000 atoms\n";
        assert_eq!(crate::crosscheck::peers::loop_time(log, 2000), Some(4.56));
        assert_eq!(crate::crosscheck::peers::loop_time(log, 10), Some(0.0123));
        assert_eq!(crate::crosscheck::peers::loop_time(log, 5), None);
    }

    #[test]
    fn the_compiled_in_drivers_are_written_whole_for_an_installed_bimix() {
        let root = crate::crosscheck::peers::embedded_root().unwrap();
        let source = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for (f, _) in crate::crosscheck::peers::DRIVERS {
            assert_eq!(std::fs::read(root.join(f)).unwrap(), std::fs::read(source.join(f)).unwrap(), "{f}");
        }
        // Every driver file of the source tree is compiled in.
        for d in ["yade_scripts", "liggghts_inputs", "lammps_inputs"] {
            for e in std::fs::read_dir(source.join(d)).unwrap() {
                let name = format!("{d}/{}", e.unwrap().file_name().to_string_lossy());
                if name.ends_with(".py") || name.ends_with(".in") {
                    assert!(crate::crosscheck::peers::DRIVERS.iter().any(|(f, _)| *f == name), "{name} is not compiled in");
                }
            }
        }
    }
}
