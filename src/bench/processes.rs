//! Two one-thread copies of the same timed steps as two separate processes at once: what this
//! host gives two independent copies of the work, the yardstick for a two-thread ratio that shares
//! no code with it (no rayon, no shared memory, no hand-off between threads, no cache lines moving
//! between the cores), only the host's cores, caches and memory.
//!
//! Each copy is `bimix bench --from DIR --threads 1 --repeats 1 --rate-only`: it loads the
//! prepared folder, runs the warm-up, waits for a wall-clock start time the parent chose (so that
//! the two timed windows coincide, whatever each copy's load time), times the steps and writes its
//! [`Rate`] (with its window) as JSON. The windows' overlap is reported beside the rates: a ratio
//! from windows that did not coincide says so.

use super::Rate;
use crate::error::{BimixError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, SystemTime};

/// The two copies' rates and how much of their timed windows coincided.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct TwoProcesses {
    /// Each copy's particle-steps per second.
    pub rates: [f64; 2],
    /// The windows' intersection over their union (1: the same seconds).
    pub overlap: f64,
}

impl TwoProcesses {
    /// Both copies' work per second together.
    pub fn total(&self) -> f64 {
        self.rates[0] + self.rates[1]
    }
}

/// Seconds between launching the copies and their common start: a 10^5-particle folder loads
/// and warms in about a second here.
const LEAD: Duration = Duration::from_secs(3);

/// Run two copies of `exe bench --from dir --threads 1 --rate-only --steps steps` at once, each
/// in its own folder under `work` (its log and rate file there), and read their rates back. An
/// exit failure is an error quoting the copy's log.
pub fn two_processes(exe: &Path, dir: &Path, steps: u64, work: &Path) -> Result<TwoProcesses> {
    let absolute = |p: &Path| std::path::absolute(p).map_err(|e| BimixError::io(p, e));
    let dir = absolute(dir)?;
    let start_unix = super::unix_seconds(SystemTime::now() + LEAD);
    let mut children = vec![];
    for k in 0..2 {
        let own = absolute(&work.join(format!("copy{k}")))?;
        let (log, out) = (own.join("log.txt"), own.join("rate.json"));
        let _ = std::fs::remove_file(&out);
        let mut cmd = Command::new(exe);
        cmd.args(["bench", "--threads", "1", "--repeats", "1", "--rate-only"])
            .arg("--from")
            .arg(&dir)
            .arg("--steps")
            .arg(steps.to_string())
            .arg("--start-at-unix")
            .arg(format!("{start_unix:.6}"))
            .arg("--out")
            .arg(&out);
        children.push((crate::crosscheck::peers::spawn_logged(exe, cmd, &own, &log)?, log, out));
    }
    let mut rates: Vec<Rate> = vec![];
    for (mut child, log, out) in children {
        let status = child.wait().map_err(|e| BimixError::io(&log, e))?;
        crate::crosscheck::peers::check_exit(exe, status, &log)?;
        rates.push(read_rate(&out)?);
    }
    Ok(TwoProcesses { rates: [rates[0].particle_steps_per_second, rates[1].particle_steps_per_second], overlap: overlap(&rates[0], &rates[1]) })
}

fn read_rate(path: &Path) -> Result<Rate> {
    let text = std::fs::read_to_string(path).map_err(|e| BimixError::io(path, e))?;
    let rows: Vec<Rate> = serde_json::from_str(&text).map_err(|e| BimixError::Input { what: path.display().to_string(), detail: e.to_string() })?;
    rows.into_iter().next().ok_or_else(|| BimixError::Input { what: path.display().to_string(), detail: "no rate in the copy's output".into() })
}

/// Intersection over union of two timed windows (0 when they do not meet).
pub fn overlap(a: &Rate, b: &Rate) -> f64 {
    let inter = (a.ended_unix_s.min(b.ended_unix_s) - a.started_unix_s.max(b.started_unix_s)).max(0.0);
    let union = a.ended_unix_s.max(b.ended_unix_s) - a.started_unix_s.min(b.started_unix_s);
    if union > 0.0 { inter / union } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(a: f64, b: f64) -> Rate {
        Rate {
            threads: 1,
            particles: 1,
            steps: 1,
            wall_seconds: b - a,
            particle_steps_per_second: 1.0,
            rebuilds: 0,
            rebuild_ms: 0.0,
            candidate_pairs: 0,
            max_displacement_m: 0.0,
            bytes_per_particle: 0.0,
            started_unix_s: a,
            ended_unix_s: b,
        }
    }

    #[test]
    fn overlap_is_intersection_over_union_of_the_windows() {
        assert_eq!(overlap(&window(0.0, 2.0), &window(0.0, 2.0)), 1.0);
        assert_eq!(overlap(&window(0.0, 2.0), &window(1.0, 3.0)), 1.0 / 3.0);
        assert_eq!(overlap(&window(0.0, 1.0), &window(2.0, 3.0)), 0.0);
        assert_eq!(overlap(&window(0.0, 4.0), &window(1.0, 2.0)), 0.25);
    }
}
