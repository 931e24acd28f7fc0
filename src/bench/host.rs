//! What the host gives a memory-bound loop, beside each two-thread ratio: a sweep
//! `a[k] = b[k] + 1.5 c[k]` over three arrays of f64 as large together as a race scene's
//! simulation (its state, lists and slots), on 1 and on 2 threads of a rayon pool, one chunk per
//! thread and a fork-join per sweep, as a step's passes have.
//!
//! Why: a step of a settled 10^4-particle packing reads and writes a few MB that live in the
//! shared L3, and on a VM that L3's bandwidth need not double with a second core. Compute-bound
//! work scaled ~2.0x on the 2-core VM while this sweep at 4 MB read 0.97-1.21x (2026-12-18);
//! at 40 MB, from memory, it scaled 1.9-2.0x, as bimix did on a 10^5-sphere packing. The sweep's
//! ratio says what the host gave such a loop in the minutes of a race; it does not follow the
//! engine round by round (the race of that evening: sweep 1.65-1.77 in 3D while bimix read
//! 1.11-1.99), since the host's state changes within seconds.

use crate::error::{BimixError, Result};
use rayon::prelude::*;
use std::time::Instant;

/// Bytes swept in one measurement (about 0.05-0.2 s on this host).
const BYTES_SWEPT: f64 = 4.0e9;

/// GB/s of the sweep over `bytes` (at least 24 entries per array) on `threads` threads.
pub fn sweep_rate(bytes: usize, threads: usize) -> Result<f64> {
    if threads == 0 {
        return Err(BimixError::Input { what: "memory sweep".into(), detail: "0 threads".into() });
    }
    let n = (bytes / 24).max(24);
    let (mut a, b, c) = (vec![0.0f64; n], vec![1.0f64; n], vec![2.0f64; n]);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BimixError::Input { what: "memory sweep".into(), detail: format!("no thread pool of {threads}: {e}") })?;
    let sweeps = (BYTES_SWEPT / (24 * n) as f64).ceil().max(4.0) as usize;
    let part = n.div_ceil(threads);
    let secs = pool.install(|| {
        let sweep = |a: &mut [f64]| {
            a.par_chunks_mut(part).zip(b.par_chunks(part)).zip(c.par_chunks(part)).for_each(|((a, b), c)| {
                for ((x, y), z) in a.iter_mut().zip(b).zip(c) {
                    *x = y + 1.5 * z;
                }
            })
        };
        sweep(&mut a); // pages touched, caches warm
        let t = Instant::now();
        for _ in 0..sweeps {
            sweep(&mut a);
        }
        t.elapsed().as_secs_f64()
    });
    // The result is read, so the sweeps cannot be optimised away.
    if a.iter().any(|&x| x != 4.0) {
        return Err(BimixError::Input { what: "memory sweep".into(), detail: "a wrong sum: the sweep is broken".into() });
    }
    Ok((24 * n * sweeps) as f64 / secs / 1e9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sweep_runs_on_one_and_two_threads_and_refuses_zero() {
        for t in [1, 2] {
            let g = sweep_rate(1 << 20, t).unwrap();
            // Any real machine moves between 0.1 and 10^4 GB/s through 1 MB.
            assert!(g > 0.1 && g < 1.0e4, "{t} thread(s): {g} GB/s");
        }
        let e = sweep_rate(1 << 20, 0).unwrap_err().to_string();
        assert!(e.contains("0 threads"), "{e}");
    }
}
