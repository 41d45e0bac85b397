//! B0: a STREAM-like measure of this machine's memory bandwidth, taken in the same run as the
//! relaxation figures so that "effective / STREAM" compares like with like on a shared,
//! drifting machine.
//!
//! The kernels are McCalpin's: `copy` (`c = a`, 16 bytes per element) and `triad`
//! (`a = b + s c`, 24 bytes per element), over `f64` arrays far larger than the last-level
//! cache, on all cores (rayon, the same pool the CPU reference uses). Bytes are counted the
//! STREAM way: what the kernel reads and writes, without the write-allocate read of the
//! destination. The best of several repetitions is kept, as STREAM does.

use std::time::Instant;

use rayon::prelude::*;

/// Elements per array: 3 x 128 MiB, far past any cache here.
pub const STREAM_ELEMENTS: usize = 1 << 24;
/// Elements per parallel task: large enough that scheduling costs nothing.
const CHUNK: usize = 1 << 16;

/// Copy and triad bandwidth, decimal GB/s (1e9 bytes per second).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Stream {
    /// Best-of-repetitions copy bandwidth (`c = a`, 16 bytes per element), GB/s.
    pub copy_gbs: f64,
    /// Best-of-repetitions triad bandwidth (`a = b + s c`, 24 bytes per element), GB/s.
    pub triad_gbs: f64,
    /// `f64` elements per array actually used (the request, raised to at least one chunk).
    pub elements: usize,
    /// Times each kernel ran (at least 1); the fastest run is the one reported.
    pub repetitions: u32,
}

/// Runs copy and triad `repetitions` times each over `elements`-long arrays; best of each.
pub fn measure(elements: usize, repetitions: u32) -> Stream {
    let elements = elements.max(CHUNK);
    // First touch in parallel, so that pages land near the threads that use them.
    let mut a = vec![0.0f64; elements];
    let mut b = vec![0.0f64; elements];
    let mut c = vec![0.0f64; elements];
    a.par_chunks_mut(CHUNK).for_each(|x| x.fill(1.0));
    b.par_chunks_mut(CHUNK).for_each(|x| x.fill(2.0));
    c.par_chunks_mut(CHUNK).for_each(|x| x.fill(0.0));
    let scalar = 3.0f64;
    let mut best_copy = f64::INFINITY;
    let mut best_triad = f64::INFINITY;
    for _ in 0..repetitions.max(1) {
        let t = Instant::now();
        copy(&a, &mut c);
        best_copy = best_copy.min(t.elapsed().as_secs_f64());

        let t = Instant::now();
        triad(&mut a, &b, &c, scalar);
        best_triad = best_triad.min(t.elapsed().as_secs_f64());
    }
    // Keep the arrays observable so that nothing above is optimized away.
    std::hint::black_box((&a, &b, &c));
    let n = elements as f64;
    Stream {
        copy_gbs: 16.0 * n / best_copy / 1e9,
        triad_gbs: 24.0 * n / best_triad / 1e9,
        elements,
        repetitions: repetitions.max(1),
    }
}

/// STREAM copy, `c = a`, on all cores (16 bytes per element).
pub fn copy(a: &[f64], c: &mut [f64]) {
    c.par_chunks_mut(CHUNK)
        .zip(a.par_chunks(CHUNK))
        .for_each(|(c, a)| c.copy_from_slice(a));
}

/// STREAM triad, `a = b + s c`, on all cores (24 bytes per element).
pub fn triad(a: &mut [f64], b: &[f64], c: &[f64], scalar: f64) {
    a.par_chunks_mut(CHUNK)
        .zip(b.par_chunks(CHUNK).zip(c.par_chunks(CHUNK)))
        .for_each(|(a, (b, c))| {
            for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                *a = b + scalar * c;
            }
        });
}
