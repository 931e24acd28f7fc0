//! Running the peer codes as real processes, with their logs kept.

use crate::error::{BimixError, Result};
use crate::export::Code;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn on_path(exe: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).map(|d| d.join(exe)).find(|p| p.is_file())
}

/// The executable and the driver file for `code`, or an error saying how to install it.
pub fn locate(code: Code) -> Result<(PathBuf, PathBuf)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (exe, driver, env) = match code {
        Code::Yade => ("yade", root.join("yade_scripts/prepare.py"), "BIMIX_YADE_DRIVER"),
        Code::Liggghts => ("liggghts", root.join("liggghts_inputs/prepare.in"), "BIMIX_LIGGGHTS_DRIVER"),
    };
    let driver = std::env::var_os(env).map(PathBuf::from).unwrap_or(driver);
    let exe_path = on_path(exe).ok_or_else(|| BimixError::External {
        code: exe.into(),
        detail: format!("`{exe}` is not on PATH; install it with `apt-get update && apt-get install -y {exe}` (Debian)"),
    })?;
    if !driver.is_file() {
        return Err(BimixError::External { code: exe.into(), detail: format!("driver {} not found (set {env})", driver.display()) });
    }
    Ok((exe_path, driver))
}

/// Run the peer's protocol driver on an export folder; stdout and stderr go to `log`.
pub fn run(code: Code, export: &Path, out: &Path, log: &Path) -> Result<()> {
    let (exe, driver) = locate(code)?;
    std::fs::create_dir_all(out).map_err(|e| BimixError::io(out, e))?;
    let logf = std::fs::File::create(log).map_err(|e| BimixError::io(log, e))?;
    let errf = logf.try_clone().map_err(|e| BimixError::io(log, e))?;
    let mut cmd = match code {
        Code::Yade => {
            let mut c = Command::new(&exe);
            c.arg("-n").arg("-x").arg(&driver).arg(export).arg(out);
            c
        }
        Code::Liggghts => {
            // stdbuf keeps the error message when LIGGGHTS calls MPI_Abort (peers.md).
            let mut c = Command::new("stdbuf");
            c.args(["-oL", "-eL"]).arg(&exe).arg("-in").arg(&driver).arg("-var").arg("export").arg(export).arg("-var").arg("out").arg(out);
            c.arg("-log").arg(out.join("log.liggghts"));
            c
        }
    };
    cmd.env("OMP_NUM_THREADS", "1").stdin(Stdio::null()).stdout(logf).stderr(errf);
    let t0 = std::time::Instant::now();
    let status = cmd.status().map_err(|e| BimixError::External { code: exe.display().to_string(), detail: e.to_string() })?;
    let secs = t0.elapsed().as_secs_f64();
    if !status.success() {
        let tail = std::fs::read_to_string(log).unwrap_or_default();
        let tail: Vec<&str> = tail.lines().rev().take(8).collect();
        return Err(BimixError::External {
            code: exe.display().to_string(),
            detail: format!("exited with {status}; last lines of {}:\n{}", log.display(), tail.into_iter().rev().collect::<Vec<_>>().join("\n")),
        });
    }
    let run = out.join("run.json");
    if !run.exists() {
        let tail = std::fs::read_to_string(log).unwrap_or_default();
        let err: Vec<&str> = tail.lines().filter(|l| l.contains("ERROR")).collect();
        return Err(BimixError::External {
            code: exe.display().to_string(),
            detail: format!("finished without writing {}: {}", run.display(), err.join("; ")),
        });
    }
    // The measurement needs the scene; LIGGGHTS cannot time itself (wall_seconds = -1): fill both in.
    std::fs::copy(export.join("scene.toml"), out.join("scene.toml")).map_err(|e| BimixError::io(out.join("scene.toml"), e))?;
    let text = std::fs::read_to_string(&run).map_err(|e| BimixError::io(&run, e))?;
    let mut v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| BimixError::External { code: exe.display().to_string(), detail: format!("{}: {e}", run.display()) })?;
    if v["wall_seconds"].as_f64().unwrap_or(-1.0) < 0.0 {
        v["wall_seconds"] = serde_json::json!(secs);
        crate::io::write_atomic(&run, serde_json::to_string_pretty(&v).expect("json").as_bytes())?;
    }
    Ok(())
}
