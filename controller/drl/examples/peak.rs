//! This machine's measured peaks, for the limits table of BENCHMARKS.md: unfused
//! multiply-adds per second on data in the L1 cache (the arithmetic of `q_all` and the
//! traces, as this build compiles it: SSE2, no FMA), and the read bandwidth of a table the
//! size of CRL's weights (70 MB).
//!
//! ```sh
//! cargo run --release -p naodrl-drl --example peak
//! ```

use std::hint::black_box;
use std::time::Instant;

/// Best of five timings of `f`, in seconds.
fn best(mut f: impl FnMut() -> f64) -> f64 {
    (0..5)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A sum over `v` with eight accumulators (so that it is not one chain of adds).
fn sum8(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    for c in v.chunks_exact(8) {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x;
        }
    }
    acc.iter().sum()
}

fn main() {
    // 16 independent accumulators over 2 kB: no dependency chain, everything in L1.
    let x: Vec<f64> = (0..256).map(|i| 1.0 + i as f64 * 1e-9).collect();
    let reps = 200_000;
    let s = best(|| {
        let mut acc = [0.0f64; 16];
        for _ in 0..reps {
            for c in x.chunks_exact(16) {
                for (a, &v) in acc.iter_mut().zip(c) {
                    *a += 0.999_999 * v;
                }
            }
        }
        acc.iter().sum()
    });
    let madds = (reps * x.len()) as f64;
    println!("multiply-adds (unfused, L1): {:.2} G/s", madds / s / 1e9);
    let big = vec![1.0f64; 70_000_000 / 8];
    let s = best(|| sum8(&big));
    println!("read bandwidth (70 MB): {:.1} GB/s", 70e6 / s / 1e9);
    let mid = vec![1.0f64; 1_500_000 / 8];
    let s = best(|| {
        let mut t = 0.0;
        for _ in 0..20 {
            t += sum8(&mid);
        }
        t
    });
    println!(
        "read bandwidth (1.5 MB, CRL's 48 rows): {:.1} GB/s",
        20.0 * 1.5e6 / s / 1e9
    );
}
