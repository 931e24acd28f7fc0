//! What the host gives, beside each two-thread ratio: a memory-bound sweep and the cost of handing
//! work to another thread.
//!
//! The sweep `a[k] = b[k] + 1.5 c[k]` runs over three arrays of f64 as large together as a race
//! scene's simulation (its state, lists and slots), on 1 and on 2 long-lived threads, each sweeping
//! its own part over and over between one start and one end barrier: it measures the memory, not a
//! hand-off. (Until 2026-12-19 it ran as a rayon fork-join per sweep, and at a few MB, where a
//! sweep lasts tens of microseconds, it measured the same parked-thread wake-up as the engine:
//! 1x at 2-4 MB, 1.9-2x at 40 MB.)
//!
//! The hand-offs: how long a job forked by one worker of a two-thread rayon pool takes to start
//! on the other, when that worker has parked (it slept between forks, as between two steps of the
//! engine before [`crate::engine::KeepAwake`]) and when it is held awake by `KeepAwake`; and, as a
//! yardstick that shares no code with rayon or bimix, the round trip of a token between two
//! std threads through a mutex and condition variable (the waiter sleeps in the kernel) and
//! through an atomic flag the waiter spins on.

use crate::error::{BimixError, Result};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Barrier, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Bytes swept in one measurement (about 0.05-0.2 s on this host).
const BYTES_SWEPT: f64 = 4.0e9;

fn refuse_zero(threads: usize, what: &str) -> Result<()> {
    if threads == 0 {
        return Err(BimixError::Input { what: what.into(), detail: "0 threads".into() });
    }
    Ok(())
}

/// GB/s of the sweep over `bytes` (at least 24 entries per array) on `threads` long-lived threads.
pub fn sweep_rate(bytes: usize, threads: usize) -> Result<f64> {
    refuse_zero(threads, "memory sweep")?;
    let n = (bytes / 24).max(24 * threads);
    let (mut a, b, c) = (vec![0.0f64; n], vec![1.0f64; n], vec![2.0f64; n]);
    let sweeps = (BYTES_SWEPT / (24 * n) as f64).ceil().max(4.0) as usize;
    let part = n.div_ceil(threads);
    // Every thread starts at the first barrier and ends at the second: the time between them is
    // the slowest part's, as a step's is.
    let (start, end) = (Barrier::new(threads + 1), Barrier::new(threads + 1));
    let secs = std::thread::scope(|s| {
        for ((a, b), c) in a.chunks_mut(part).zip(b.chunks(part)).zip(c.chunks(part)) {
            let (start, end) = (&start, &end);
            s.spawn(move || {
                let sweep = |a: &mut [f64]| {
                    for ((x, y), z) in a.iter_mut().zip(b).zip(c) {
                        *x = y + 1.5 * z;
                    }
                };
                sweep(a); // pages touched, caches warm
                start.wait();
                for _ in 0..sweeps {
                    sweep(std::hint::black_box(&mut *a));
                }
                end.wait();
            });
        }
        start.wait();
        let t = Instant::now();
        end.wait();
        t.elapsed().as_secs_f64()
    });
    // The result is read, so the sweeps cannot be optimised away.
    if a.iter().any(|&x| x != 4.0) {
        return Err(BimixError::Input { what: "memory sweep".into(), detail: "a wrong sum: the sweep is broken".into() });
    }
    Ok((24 * n * sweeps) as f64 / secs / 1e9)
}

/// Hand-off costs on this host, microseconds (medians of many hand-offs).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Handoff {
    /// A job forked in a two-thread rayon pool until it starts on the other worker, parked.
    pub rayon_parked_us: f64,
    /// The same with the other worker held awake ([`crate::engine::KeepAwake`]).
    pub rayon_awake_us: f64,
    /// A token's round trip between two std threads through a mutex and condition variable.
    pub condvar_round_trip_us: f64,
    /// The same through an atomic flag that each side spins on.
    pub spin_round_trip_us: f64,
}

/// Hand-offs per measurement.
const HANDOFFS: usize = 200;

/// Measure [`Handoff`]'s four figures (about a second).
pub fn handoff() -> Result<Handoff> {
    let (rayon_parked_us, rayon_awake_us) = rayon_handoff()?;
    Ok(Handoff { rayon_parked_us, rayon_awake_us, condvar_round_trip_us: condvar_round_trip(), spin_round_trip_us: spin_round_trip() })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Fork a job from worker 0 (a spawn onto its own deque, which the other worker must steal) and
/// wait for it to start, parked (a 2 ms pause before each fork lets the other worker park) and
/// held awake.
fn rayon_handoff() -> Result<(f64, f64)> {
    let pool = crate::protocol::thread_pool(2, "hand-off pool")?;
    let started = std::sync::Arc::new(AtomicU64::new(0));
    let clock = Instant::now();
    let once = |awake: Option<&crate::engine::KeepAwake>| {
        if let Some(k) = awake {
            k.touch();
        }
        let flag = std::sync::Arc::clone(&started);
        flag.store(0, Ordering::SeqCst);
        let t0 = clock.elapsed().as_nanos() as u64;
        rayon::spawn(move || flag.store(clock.elapsed().as_nanos() as u64, Ordering::SeqCst));
        // This worker spins without taking jobs, so the other one has to run it.
        let mut seen;
        loop {
            seen = started.load(Ordering::SeqCst);
            if seen != 0 {
                break;
            }
            std::hint::spin_loop();
        }
        (seen.saturating_sub(t0)) as f64 / 1e3
    };
    Ok(pool.install(|| crate::engine::awake::on_own_pool(|| {
        let parked = (0..HANDOFFS / 4)
            .map(|_| {
                std::thread::sleep(Duration::from_millis(2));
                once(None)
            })
            .collect();
        let awake = crate::engine::KeepAwake::start();
        let spinning = (0..HANDOFFS).map(|_| once(Some(&awake))).collect();
        drop(awake);
        (median(parked), median(spinning))
    })))
}

/// A token bounced between two threads through a mutex and condition variable.
fn condvar_round_trip() -> f64 {
    let turn = Mutex::new(0u64);
    let cv = Condvar::new();
    let rounds = HANDOFFS as u64;
    let t = std::thread::scope(|s| {
        s.spawn(|| {
            for k in 0..rounds {
                let mut g = cv.wait_while(turn.lock().expect("no panic"), |t| *t != 2 * k + 1).expect("no panic");
                *g += 1;
                cv.notify_all();
            }
        });
        let t = Instant::now();
        for k in 0..rounds {
            let mut g = turn.lock().expect("no panic");
            *g += 1;
            cv.notify_all();
            drop(cv.wait_while(g, |t| *t != 2 * k + 2).expect("no panic"));
        }
        t.elapsed()
    });
    t.as_secs_f64() * 1e6 / rounds as f64
}

/// A token bounced between two threads through an atomic flag that each side spins on.
fn spin_round_trip() -> f64 {
    let turn = AtomicU64::new(0);
    let rounds = (HANDOFFS * 50) as u64;
    let done = AtomicBool::new(false);
    let t = std::thread::scope(|s| {
        s.spawn(|| {
            for k in 0..rounds {
                while turn.load(Ordering::Acquire) != 2 * k + 1 {
                    std::hint::spin_loop();
                }
                turn.store(2 * k + 2, Ordering::Release);
            }
            done.store(true, Ordering::Release);
        });
        let t = Instant::now();
        for k in 0..rounds {
            turn.store(2 * k + 1, Ordering::Release);
            while turn.load(Ordering::Acquire) != 2 * k + 2 {
                std::hint::spin_loop();
            }
        }
        t.elapsed()
    });
    debug_assert!(done.load(Ordering::Acquire));
    t.as_secs_f64() * 1e6 / rounds as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_runs_on_one_and_two_threads_and_refuses_zero() {
        for t in [1, 2, 3] {
            let g = sweep_rate(1 << 20, t).unwrap();
            // Any real machine moves between 0.1 and 10^4 GB/s through 1 MB.
            assert!(g > 0.1 && g < 1.0e4, "{t} thread(s): {g} GB/s");
        }
        let e = sweep_rate(1 << 20, 0).unwrap_err().to_string();
        assert!(e.contains("0 threads"), "{e}");
    }

    #[test]
    fn every_handoff_is_measured_and_finite() {
        let h = handoff().unwrap();
        for (name, v) in [("parked", h.rayon_parked_us), ("awake", h.rayon_awake_us), ("condvar", h.condvar_round_trip_us), ("spin", h.spin_round_trip_us)] {
            // Between a few nanoseconds and a tenth of a second, on any machine.
            assert!(v.is_finite() && v > 0.0 && v < 1e5, "{name}: {v} us");
        }
    }
}
