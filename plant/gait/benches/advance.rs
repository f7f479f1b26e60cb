//! One `advance` of the walk at the plant's 200 Hz (the budget is well under 1 us a call).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use gait::{Gait, GaitParams, Side};
use nalgebra::Isometry2;

fn bench(c: &mut Criterion) {
    let p = GaitParams::default();
    let mut g = Gait::standing(Isometry2::identity(), &p);
    // A command that changes every half second keeps the planner busy (turns, side steps,
    // stops and starts).
    let commands = [
        [120.0, 0.0, 0.0],
        [60.0, 70.0, 0.3],
        [0.0, -70.0, -0.5],
        [0.0; 3],
    ];
    let mut tick = 0usize;
    // Every 100 calls (0.5 s), the next command.
    let mut next = move |g: &mut Gait| {
        tick = (tick + 1) % (100 * commands.len());
        if tick % 100 == 0 {
            g.set_target(commands[tick / 100]);
        }
    };
    c.bench_function("advance/5ms", |b| {
        b.iter(|| {
            next(&mut g);
            g.advance(black_box(0.005), &p);
            black_box(g.phase())
        })
    });
    c.bench_function("advance/5ms+frame", |b| {
        b.iter(|| {
            next(&mut g);
            g.advance(black_box(0.005), &p);
            // What a plant reads each physics step: the feet, shins and body, in one frame.
            black_box(g.frame())
        })
    });
    c.bench_function("frame", |b| b.iter(|| black_box(black_box(&g).frame())));
    c.bench_function("getters/feet+knees", |b| {
        b.iter(|| {
            let g = black_box(&g);
            let feet = [g.foot(Side::Left), g.foot(Side::Right)];
            let knees = [g.knee(Side::Left), g.knee(Side::Right)];
            black_box((feet, knees))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
