//! One process per case: a case folder being computed holds `.bimix.lock` (the holder's host and
//! pid, created atomically), so that two sweeps on the same `--out` (two shells, a cluster array
//! that overlaps a full sweep) never compute a case twice. A second process waits for a live
//! holder on this host and then reuses the case; a lock whose process is gone (a killed run) is
//! taken over, saying so; a lock held from another host is refused by name (its liveness cannot
//! be seen from here).

use crate::error::{BimixError, Result};
use std::path::{Path, PathBuf};
use std::time::Duration;

const NAME: &str = ".bimix.lock";

/// A held lock; dropping it removes the file.
pub struct CaseLock(PathBuf);

impl Drop for CaseLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// This machine's name (Linux: the kernel's), to tell a lock from another host.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname").map(|h| h.trim().to_string()).unwrap_or_else(|_| "localhost".into())
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists() || !Path::new("/proc/self").exists()
}

/// What taking the lock found.
pub enum Taken {
    /// The lock is ours: compute the case.
    Mine(CaseLock),
    /// Another live process on this host held it and has let it go: look at the case again.
    WaitedFor { pid: u32 },
}

/// Take the lock of the case folder `dir` (made if needed), or wait for its live holder.
pub fn take(dir: &Path) -> Result<Taken> {
    std::fs::create_dir_all(dir).map_err(|e| BimixError::io(dir, e))?;
    let path = dir.join(NAME);
    let me = format!("{} {}", host(), std::process::id());
    let mut empty_polls = 0;
    loop {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(mut f) => {
                use std::io::Write;
                f.write_all(me.as_bytes()).map_err(|e| BimixError::io(&path, e))?;
                return Ok(Taken::Mine(CaseLock(path)));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let text = std::fs::read_to_string(&path).unwrap_or_default();
                let mut w = text.split_whitespace();
                let (h, pid) = (w.next().unwrap_or("").to_string(), w.next().and_then(|p| p.parse::<u32>().ok()));
                match pid {
                    // Just created, its holder about to write it: look again (a lock left empty
                    // by a crash for longer is stale).
                    None if text.is_empty() && empty_polls < 40 => {
                        empty_polls += 1;
                        std::thread::sleep(Duration::from_millis(50));
                    }
                    Some(pid) if h == host() && alive(pid) => {
                        eprintln!("{}: being computed by process {pid}; waiting for it, then reusing the case", dir.display());
                        while path.exists() {
                            if crate::protocol::stop_requested() {
                                return Err(BimixError::Interrupted { stage: format!("waiting for process {pid} on {}", dir.display()), step: 0 });
                            }
                            if !alive(pid) {
                                break;
                            }
                            std::thread::sleep(Duration::from_millis(500));
                        }
                        if !path.exists() {
                            return Ok(Taken::WaitedFor { pid });
                        }
                    }
                    Some(pid) if h == host() => {
                        eprintln!("{}: a stale lock of process {pid}, which is gone (a killed run): taking it over", dir.display());
                        std::fs::remove_file(&path).map_err(|e| BimixError::io(&path, e))?;
                    }
                    None if text.is_empty() => {
                        eprintln!("{}: an empty stale lock: taking it over", dir.display());
                        std::fs::remove_file(&path).map_err(|e| BimixError::io(&path, e))?;
                    }
                    _ => {
                        return Err(BimixError::Input {
                            what: path.display().to_string(),
                            detail: format!(
                                "the case is locked by `{}` (another host, or a lock bimix did not write); if that run is gone, remove the file",
                                text.trim()
                            ),
                        })
                    }
                }
            }
            Err(e) => return Err(BimixError::io(&path, e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_taker_waits_for_a_live_holder_then_looks_again() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("case");
        let Taken::Mine(held) = take(&d).unwrap() else { panic!("a free case is ours") };
        let d2 = d.clone();
        let t0 = std::time::Instant::now();
        let other = std::thread::spawn(move || match take(&d2).unwrap() {
            Taken::WaitedFor { pid } => (pid, t0.elapsed()),
            Taken::Mine(_) => panic!("took a lock that a live process holds"),
        });
        std::thread::sleep(Duration::from_millis(700));
        drop(held);
        let (pid, waited) = other.join().unwrap();
        assert_eq!(pid, std::process::id());
        assert!(waited >= Duration::from_millis(700), "it did not wait: {waited:?}");
        assert!(matches!(take(&d).unwrap(), Taken::Mine(_)), "free again once let go");
    }

    #[test]
    fn a_dead_holders_lock_is_taken_over_and_another_hosts_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("case");
        std::fs::create_dir_all(&d).unwrap();
        // A pid that no process has (the highest below Linux's default pid_max that is free).
        let dead = (1..4_194_304u32).rev().find(|p| !Path::new(&format!("/proc/{p}")).exists()).unwrap();
        std::fs::write(d.join(NAME), format!("{} {dead}", host())).unwrap();
        assert!(matches!(take(&d).unwrap(), Taken::Mine(_)), "a stale lock is taken over");
        std::fs::write(d.join(NAME), "some-other-node 12345").unwrap();
        let e = take(&d).err().expect("another host's lock is refused").to_string();
        assert!(e.contains(".bimix.lock") && e.contains("some-other-node 12345"), "{e}");
    }
}
