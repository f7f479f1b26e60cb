//! One plant step per task (the budget is 1 us a step).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nao_plant::{DribblingParams, MountainCarParams, Plant, PlantConfig, TaskConfig};

fn bench(c: &mut Criterion) {
    let tasks = [
        ("kicking", TaskConfig::default()),
        (
            "dribbling",
            TaskConfig::Dribbling(DribblingParams::default()),
        ),
        (
            "mountain_car",
            TaskConfig::MountainCar3d(MountainCarParams::default()),
        ),
    ];
    for (name, task) in tasks {
        let mut plant =
            Plant::new(PlantConfig::with_task(task), 1).unwrap_or_else(|e| panic!("{e}"));
        c.bench_function(&format!("step/{name}"), |b| {
            b.iter(|| {
                // A chasing policy keeps episodes realistic (pushes, resets).
                let [rho, gamma, phi, _] = plant.output().obs;
                let a = [rho.min(120.0), -0.5 * phi, gamma];
                black_box(plant.step(black_box(&a)).done)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
