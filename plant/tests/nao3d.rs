//! `nao-3d` as a whole: the push's calibration, determinism and snapshots, clamping, and bad
//! parameters and commands.

use nalgebra::{Isometry2, Point2, Vector2};
use nao_plant::nao3d::Body3d;
use nao_plant::{
    ConfigError, DribblingModel, EndCause, KickModel, Nao3dParams, Plant, PlantConfig, WorldView,
};
use rand::SeedableRng;

/// The ball's top speed when the robot walks straight into it at `speed` mm/s from `d` mm.
fn straight_push(p: &Nao3dParams, d: f64, speed: f64, seed: u64) -> f64 {
    let pose = Isometry2::new(Vector2::new(-d, 0.0), 0.0);
    let mut b = Body3d::new(pose, Point2::origin(), p);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut best: f64 = 0.0;
    for _ in 0..100 {
        let touched = b
            .period([speed, 0.0, 0.0], 0.2, p, &mut rng, None, 0.0)
            .is_some();
        best = best.max(b.ball.vel.xy().norm());
        if touched {
            break;
        }
    }
    for _ in 0..3 {
        b.period([0.0; 3], 0.2, p, &mut rng, None, 0.0);
        best = best.max(b.ball.vel.xy().norm());
    }
    best
}

#[test]
fn walking_into_the_ball_at_full_speed_gives_the_authors_push_speed() {
    // The authors' push law: (10 |v|) |v| / 100 = 1440 mm/s at 120 mm/s, straight on.
    let p = Nao3dParams::default();
    let speeds: Vec<f64> = (0u32..12)
        .map(|k| straight_push(&p, 950.0 + 100.0 * f64::from(k) / 12.0, 120.0, k.into()))
        .collect();
    let mean = speeds.iter().sum::<f64>() / speeds.len() as f64;
    assert!((mean - 1440.0).abs() < 0.1 * 1440.0, "{mean} {speeds:?}");
    // Slower walking pushes softer, as the law's square says.
    let slow = (0u32..12)
        .map(|k| straight_push(&p, 950.0 + 100.0 * f64::from(k) / 12.0, 60.0, k.into()))
        .sum::<f64>()
        / 12.0;
    assert!(slow < 0.75 * mean, "{slow} against {mean}");
}

fn run(plant: &mut Plant, steps: usize) -> Vec<u8> {
    for _ in 0..steps {
        let [_, gamma, phi, _] = plant.output().obs;
        plant.step(&[120.0, -phi * 0.5, gamma]);
    }
    plant.snapshot()
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_a_snapshot_continues_bit_for_bit() {
    for config in [
        PlantConfig::kicking(KickModel::Nao3d),
        PlantConfig::dribbling(DribblingModel::Nao3d),
    ] {
        let mut a = Plant::new(config, 7).unwrap();
        let mut b = Plant::new(config, 7).unwrap();
        assert_eq!(run(&mut a, 150), run(&mut b, 150));
        let mid = a.snapshot();
        let later = run(&mut a, 150);
        let mut c = Plant::new(PlantConfig::default(), 1).unwrap();
        c.restore(&mid).unwrap();
        assert_eq!(run(&mut c, 150), later);
        let mut d = Plant::new(config, 8).unwrap();
        assert_ne!(
            run(&mut d, 150),
            run(&mut Plant::new(config, 7).unwrap(), 150)
        );
    }
}

#[test]
fn a_kick_is_a_contact_and_its_roll_ends_the_episode() {
    let mut plant = Plant::new(PlantConfig::kicking(KickModel::Nao3d), 3).unwrap();
    let mut ends = Vec::new();
    for _ in 0..10 {
        let start = match plant.world() {
            WorldView::Soccer { ball, body, .. } => {
                assert!(body.is_some());
                ball
            }
            WorldView::MountainCar { .. } => unreachable!(),
        };
        while !plant.output().done {
            let [_, gamma, phi, _] = plant.output().obs;
            plant.step(&[120.0, -phi * 0.5, gamma]);
        }
        let m = *plant.last_metrics().unwrap();
        if let WorldView::Soccer {
            ball,
            ball_velocity,
            ..
        } = plant.world()
        {
            match m.outcome.end {
                EndCause::Stopped => {
                    assert!(ball_velocity.norm() < 1.0);
                    assert!((ball - start).norm() > 10.0, "a stop without a push");
                }
                EndCause::Goal | EndCause::Wide => {}
                other => panic!("{other:?}"),
            }
        }
        ends.push(m.outcome.end);
        plant.step(&[0.0; 3]);
    }
    assert!(ends.contains(&EndCause::Goal) || ends.contains(&EndCause::Stopped));
}

#[test]
fn commands_are_clamped_and_a_nan_command_is_a_fault_not_a_panic() {
    let mut plant = Plant::new(PlantConfig::kicking(KickModel::Nao3d), 1).unwrap();
    plant.step(&[1e9, -1e9, 1e9]);
    let WorldView::Soccer { command, .. } = plant.world() else {
        unreachable!()
    };
    assert_eq!(command, [120.0, -70.0, 30.0]);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let o = *plant.step(&[bad, 0.0, bad]);
        assert!(o.action_fault && o.obs.iter().all(|x| x.is_finite()));
        let WorldView::Soccer { command, robot, .. } = plant.world() else {
            unreachable!()
        };
        assert_eq!((command[0], command[2]), (0.0, 0.0));
        assert!(robot.translation.vector.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let refused = |edit: fn(&mut Nao3dParams)| {
        let mut c = PlantConfig::kicking(KickModel::Nao3d);
        edit(c.nao3d.as_mut().unwrap());
        Plant::new(c, 1).unwrap_err()
    };
    let named = |e: ConfigError, name: &str| {
        let text = e.to_string();
        assert!(text.contains(name), "{text}");
    };
    named(refused(|p| p.ball.mass = -0.044), "nao3d.ball.mass");
    named(
        refused(|p| p.ball.carpet_friction = 7.0),
        "nao3d.ball.carpet_friction",
    );
    named(
        refused(|p| p.body.foot_restitution = f64::NAN),
        "nao3d.body.foot_restitution",
    );
    named(refused(|p| p.gait.step_duration = 0.0), "step_duration");
    named(refused(|p| p.physics_rate = 237.0), "physics_rate");
    // A mountain car has no NAO.
    let mut c = PlantConfig::with_task(nao_plant::TaskConfig::MountainCar3d(Default::default()));
    c.nao3d = Some(Nao3dParams::default());
    assert!(Plant::new(c, 1).is_err());
}
