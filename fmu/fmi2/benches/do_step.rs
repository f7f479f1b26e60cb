//! One co-simulation step of the fixture (set u, doStep, get x): through the importer (C ABI,
//! dlopen'ed .fmu) versus the native adapter (same glue, no C ABI).

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fmi2::{Fmu, NativeInstance, Slave};
use fmi2_fixture::{Counter, K, U, X};

fn init(s: &mut impl Slave) -> f64 {
    let mut t = 0.0;
    s.set_real(&[U.0], &[0.5]).unwrap();
    s.do_step(t, 1e-3).unwrap();
    t += 1e-3;
    t
}

fn step(s: &mut impl Slave, t: &mut f64) -> f64 {
    s.set_real(&[U.0], &[black_box(0.5)]).unwrap();
    s.do_step(*t, 1e-3).unwrap();
    *t += 1e-3;
    let mut x = [0.0];
    s.get_real(&[X.0], &mut x).unwrap();
    x[0]
}

fn bench(c: &mut Criterion) {
    let fmu = Fmu::load(common::fixture_fmu(true)).unwrap();
    let mut imported = fmu.instantiate("bench", false, false).unwrap();
    imported.enter_initialization_mode().unwrap();
    imported.set_real(&[K.0], &[1.0]).unwrap();
    imported.exit_initialization_mode().unwrap();
    let mut native = NativeInstance::<Counter>::new("bench", None).unwrap();
    native.enter_initialization_mode().unwrap();
    native.exit_initialization_mode().unwrap();
    let mut ti = init(&mut imported);
    let mut tn = init(&mut native);
    let mut g = c.benchmark_group("fixture_step");
    g.bench_function("importer", |b| b.iter(|| step(&mut imported, &mut ti)));
    g.bench_function("native", |b| b.iter(|| step(&mut native, &mut tn)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
