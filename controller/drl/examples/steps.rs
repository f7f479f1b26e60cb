//! Runs the bench workload of one scheme for a fixed number of steps and prints a checksum
//! of the actions and weights: the fixed workload to profile (`valgrind --tool=callgrind`,
//! `perf record`) and to compare two builds bit for bit.
//!
//! ```sh
//! cargo run --release -p naodrl-drl --example steps -- crl 20000
//! ```

use drl::bench::Workload;
use drl::Scheme;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scheme = match args.get(1).map(String::as_str).unwrap_or("ind") {
        "ind" => Scheme::Ind,
        "neash" => Scheme::NeASh,
        "cosh" => Scheme::CoSh,
        "crl" => Scheme::Crl,
        other => panic!("unknown scheme {other}: ind, neash, cosh or crl"),
    };
    let steps: u64 = args.get(2).map_or(100_000, |s| s.parse().expect("steps"));
    let mut w = Workload::kicking(scheme, 7).expect("preset is valid");
    let mut sum = 0.0;
    let t = std::time::Instant::now();
    for _ in 0..steps {
        sum += w.step();
    }
    let us = t.elapsed().as_secs_f64() * 1e6 / steps as f64;
    // FNV-1a over the bits of every weight: any change in the arithmetic shows.
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for table in w.controller().weights() {
        for v in table {
            h = (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!("{scheme:?} steps {steps} actions {sum} weights {h:016x} {us:.3} us/step");
}
