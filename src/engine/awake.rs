//! Keeping a stepping loop's threads awake between the passes of a step and across steps.
//!
//! A step has two fork-joins (the pair and wall passes, then the law of motion), a few hundred
//! microseconds of work at 10^4 particles. rayon parks a worker that has found no work for a few
//! dozen rounds of `yield`, and on the project's VMs waking a parked thread costs 80-1,800 us (a
//! futex hand-off through the host's scheduler; `bimix bench` prints it as "hand-off ... parked"):
//! a fork that finds the other worker parked runs mostly on one thread. [`KeepAwake`] holds the
//! pool's other workers in a polling loop for the duration of a stepping loop: each polls the pool
//! for work ([`rayon::yield_now`], which steals a forked half as soon as it is pushed), spins with
//! [`std::hint::spin_loop`] between polls and yields its core to the OS now and then (so that an
//! oversubscribed host, e.g. several jobs of several threads each, loses little to it). The work
//! split is rayon's as before (fixed chunks, deterministic reductions): the same bits on any
//! number of threads.
//!
//! A spinner that has found no work for [`SPIN_BOUND`] leaves (its thread parks in rayon as
//! usual), so a stage that waits on I/O, a check that writes a file, or a process that waits on a
//! peer code burns no core; the next step's [`KeepAwake::touch`] brings it back. Dropping the
//! guard stops every spinner and waits for them to leave, so no spinner outlives its loop.
//! On a one-thread pool (or outside any pool) the guard does nothing, and so it does on a pool
//! that was not given to the loop alone ([`on_own_pool`]): in a sweep's pool the other workers run
//! other cases, and a spinner picked up by one of them in a join would hold its own case back for
//! as long as this loop forks.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a spinner waits for work before it parks: a few steps of a 10^4-particle packing
/// (~0.1-0.3 ms a step on one core), far below anything a user would see as a busy idle core.
pub const SPIN_BOUND: Duration = Duration::from_millis(2);

/// Polls between two reads of the clock and yields to the OS (a clock read costs ~20 ns, a
/// `sched_yield` with nothing else to run under a microsecond).
const POLLS_PER_CLOCK: u32 = 64;

struct Shared {
    stop: AtomicBool,
    /// Spinners running now.
    live: AtomicUsize,
    /// Spinners wanted (the pool's threads but the caller's).
    wanted: usize,
    /// The caller's index in the pool: a spinner job that lands on the caller's own thread (it
    /// took it from its deque while waiting in a join) leaves at once.
    owner: usize,
}

thread_local! {
    /// Set while this thread runs `on_own_pool`'s closure: the current pool is the loop's own.
    static OWN_POOL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `f` (on a pool made for one case or one benchmark: `prepare`, `shear`, `bench`) with its
/// stepping loops allowed to hold the pool's other workers awake.
pub fn on_own_pool<R>(f: impl FnOnce() -> R) -> R {
    let before = OWN_POOL.with(|o| o.replace(true));
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            OWN_POOL.with(|o| o.set(self.0));
        }
    }
    let _restore = Restore(before);
    f()
}

/// The guard of one stepping loop (see the module's doc).
pub struct KeepAwake {
    shared: Option<Arc<Shared>>,
}

impl KeepAwake {
    /// Keep the current rayon pool's other workers polling until the guard drops.
    pub fn start() -> KeepAwake {
        if !OWN_POOL.with(|o| o.get()) {
            return KeepAwake { shared: None };
        }
        let Some(owner) = rayon::current_thread_index() else { return KeepAwake { shared: None } };
        let wanted = rayon::current_num_threads().saturating_sub(1);
        if wanted == 0 {
            return KeepAwake { shared: None };
        }
        let guard = KeepAwake { shared: Some(Arc::new(Shared { stop: AtomicBool::new(false), live: AtomicUsize::new(0), wanted, owner })) };
        guard.touch();
        guard
    }

    /// Bring back the spinners that have parked since the last call (one atomic read when all
    /// are there). Called once a step.
    #[inline]
    pub fn touch(&self) {
        let Some(shared) = &self.shared else { return };
        let mut live = shared.live.load(Ordering::Acquire);
        while live < shared.wanted {
            match shared.live.compare_exchange_weak(live, live + 1, Ordering::AcqRel, Ordering::Acquire) {
                Ok(_) => {
                    let s = Arc::clone(shared);
                    rayon::spawn(move || spin(&s));
                    live += 1;
                }
                Err(now) => live = now,
            }
        }
    }

    /// Spinners running now.
    pub fn live(&self) -> usize {
        self.shared.as_ref().map_or(0, |s| s.live.load(Ordering::Acquire))
    }
}

impl Drop for KeepAwake {
    fn drop(&mut self) {
        if let Some(shared) = &self.shared {
            shared.stop.store(true, Ordering::Release);
            // A spinner leaves within one poll (or one stolen job, which is ours and done by now).
            while shared.live.load(Ordering::Acquire) > 0 {
                if rayon::yield_now() != Some(rayon::Yield::Executed) {
                    std::thread::yield_now();
                }
            }
        }
    }
}

/// One spinner: run whatever the pool forks, spin between polls, leave on stop or after
/// [`SPIN_BOUND`] without work.
fn spin(shared: &Shared) {
    if rayon::current_thread_index() != Some(shared.owner) {
        let mut idle_since = Instant::now();
        let mut polls = 0u32;
        while !shared.stop.load(Ordering::Acquire) {
            if rayon::yield_now() == Some(rayon::Yield::Executed) {
                polls = 0;
                idle_since = Instant::now();
                continue;
            }
            std::hint::spin_loop();
            polls += 1;
            if polls == POLLS_PER_CLOCK {
                polls = 0;
                if idle_since.elapsed() > SPIN_BOUND {
                    break;
                }
                std::thread::yield_now();
            }
        }
    }
    shared.live.fetch_sub(1, Ordering::AcqRel);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CPU time (user + system) of one thread of this process, from /proc/self/task/TID/stat
    /// (a thread's own, so that tests running beside it do not count); None off Linux.
    fn thread_cpu_seconds(tid: &str) -> Option<f64> {
        let stat = std::fs::read_to_string(format!("/proc/self/task/{tid}/stat")).ok()?;
        // Fields after the command's closing parenthesis: state is field 3, utime 14, stime 15.
        let rest = &stat[stat.rfind(')')? + 2..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
        Some(ticks / 100.0) // USER_HZ, 100 on every Linux
    }

    #[test]
    fn a_spinner_runs_while_touched_and_parks_when_left_alone() {
        // Each worker's thread id (Linux: /proc/thread-self is "PID/task/TID"), to read the
        // spinner's own CPU time below.
        let tids = Arc::new(std::sync::Mutex::new(vec![None; 2]));
        let t = Arc::clone(&tids);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .start_handler(move |i| {
                let tid = std::fs::read_link("/proc/thread-self").ok().and_then(|p| p.file_name().map(|f| f.to_string_lossy().into_owned()));
                t.lock().unwrap()[i] = tid;
            })
            .build()
            .unwrap();
        pool.install(|| on_own_pool(|| {
            let awake = KeepAwake::start();
            assert_eq!(awake.live(), 1, "one spinner for the pool's other worker");
            // Work forked while it spins runs, and the spinner is still there afterwards.
            let (a, b) = rayon::join(|| (0..1000u64).sum::<u64>(), || (1..20u64).product::<u64>());
            assert_eq!((a, b), (499_500, 121_645_100_408_832_000));
            awake.touch();
            assert_eq!(awake.live(), 1);
            // Left alone far past the spin bound, it parks (polled for up to a second: on a
            // loaded host the spinner may start late).
            for _ in 0..200 {
                if awake.live() == 0 {
                    break;
                }
                std::thread::sleep(SPIN_BOUND * 2);
            }
            assert_eq!(awake.live(), 0, "the spinner left after {SPIN_BOUND:?} without work");
            let other = 1 - rayon::current_thread_index().unwrap();
            let tid = tids.lock().unwrap()[other].clone();
            let Some((tid, before)) = tid.and_then(|t| thread_cpu_seconds(&t).map(|c| (t, c))) else {
                eprintln!("SKIPPED the CPU-time half of this test: no /proc/self/task/TID/stat on this system");
                return;
            };
            let wait = Duration::from_millis(400);
            std::thread::sleep(wait);
            let used = thread_cpu_seconds(&tid).unwrap() - before;
            // A spinning thread would use the whole 0.4 s; parked, a tick or two at most.
            assert!(used < 0.1, "the other worker used {used} s of CPU during a {wait:?} wait with its spinner parked");
            // Touched again, it comes back.
            awake.touch();
            assert_eq!(awake.live(), 1);
        }));
    }

    #[test]
    fn one_thread_or_no_pool_starts_no_spinner() {
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        one.install(|| on_own_pool(|| assert_eq!(KeepAwake::start().live(), 0)));
        // Outside any pool (a plain thread): nothing to keep awake.
        std::thread::spawn(|| on_own_pool(|| assert_eq!(KeepAwake::start().live(), 0))).join().unwrap();
        // A pool shared with other work (a sweep's): no spinner either.
        let shared = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        shared.install(|| assert_eq!(KeepAwake::start().live(), 0));
    }

    #[test]
    fn three_threads_get_two_spinners_and_drop_stops_them() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let left = pool.install(|| {
            on_own_pool(|| {
                let awake = KeepAwake::start();
                assert_eq!(awake.live(), 2);
                let shared = Arc::clone(awake.shared.as_ref().unwrap());
                drop(awake);
                shared.live.load(Ordering::Acquire)
            })
        });
        assert_eq!(left, 0, "the guard's drop waits for every spinner to leave");
    }
}
