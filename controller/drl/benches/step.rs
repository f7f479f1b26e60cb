//! Per-step cost of the kicking learners: state in, action out, learning update.
//!
//! Each benchmark first runs 3000 warm-up steps so that traces and caches are in their
//! steady state, then measures `Workload::step` (one controller step plus a trivial toy
//! plant step).

use criterion::{criterion_group, criterion_main, Criterion};
use drl::bench::Workload;
use drl::Scheme;
use std::hint::black_box;

fn steps(c: &mut Criterion) {
    for (name, scheme) in [
        ("drl_ind_step", Scheme::Ind),
        ("drl_neash_step", Scheme::NeASh),
        ("drl_cosh_step", Scheme::CoSh),
        ("crl_step", Scheme::Crl),
    ] {
        let mut w = Workload::kicking(scheme, 1).expect("preset is valid");
        for _ in 0..3000 {
            w.step();
        }
        c.bench_function(name, |b| b.iter(|| black_box(w.step())));
    }
}

criterion_group!(benches, steps);
criterion_main!(benches);
