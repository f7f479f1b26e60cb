//! The authors' 2D kicking model against constructed situations: each behaviour of the
//! notes' last section, told apart from the `eq2` reading.

use nalgebra::{Isometry2, Vector2};

use super::*;
use crate::observe::pose_for;
use crate::tasks::{KickModel, KickingParams};

fn quiet(model: KickModel) -> PlantConfig {
    let mut c = PlantConfig::kicking(model);
    c.walk.speed_noise_sigma = 0.0;
    c
}

fn place(plant: &mut Plant, dist: f64, gamma: f64, phi: f64) {
    let w = plant.soccer_world_mut().unwrap();
    w.walk = crate::walk::Walk::standing(pose_for(&w.ball.pos, &w.target, dist, gamma, phi));
    w.ball.direction = (w.ball.pos - w.robot()).normalize();
}

/// Steps with `action` until the episode ends; returns the output and the steps taken.
fn kick(plant: &mut Plant, action: [f64; 3]) -> (StepOutput, usize) {
    for k in 1..=500 {
        let o = *plant.step(&action);
        if o.done {
            return (o, k);
        }
    }
    panic!("no end");
}

#[test]
fn goal_counts_at_half_width_1500() {
    // Kicked straight from 300 mm, 35 deg off the goal centre: the line is crossed at
    // 1500 tan 35 = 1050 mm, wide of the real post (750) but inside the authors' 1500.
    for (model, end) in [
        (KickModel::Authors2d, EndCause::Goal),
        (KickModel::Eq2, EndCause::Wide),
    ] {
        let mut c = quiet(model);
        if let TaskConfig::Kicking(k) = &mut c.task {
            // Long enough to reach the line whichever roll: no friction to speak of.
            k.soccer.ball_decel = 1.0;
        }
        let mut plant = Plant::new(c, 1).unwrap();
        place(&mut plant, 300.0, 0.0, 35.0);
        let (o, _) = kick(&mut plant, [120.0, 0.0, 0.0]);
        assert_eq!(o.end, end, "{model:?}");
    }
}

#[test]
fn the_ball_rolls_a_step_a_period_and_nothing_is_learned_from_the_roll() {
    let mut plant = Plant::new(quiet(KickModel::Authors2d), 1).unwrap();
    place(&mut plant, 200.0, 0.0, 0.0);
    // 8, 16, then 24 mm a period: within 50 mm of the ball in the 8th, an ordinary step.
    let mut pushed_at = None;
    let mut rolling = 0;
    for k in 1..=100 {
        // The command during the roll is ignored: the robot slows at its rate limit.
        let o = *plant.step(&[120.0, 0.0, 0.0]);
        let ball = match plant.world() {
            WorldView::Soccer { ball_velocity, .. } => ball_velocity.norm(),
            _ => unreachable!(),
        };
        if pushed_at.is_none() && ball > 0.0 {
            pushed_at = Some(k);
            assert!(!o.rolling && !o.done, "the push's own period learns");
            continue;
        }
        if o.done {
            // A straight 1440 mm/s push rolls sqrt-law 1388.7 mm, short of the line 1500 mm
            // away: stopped, one period after the halt; every authors' end bootstraps.
            assert_eq!(o.end, EndCause::Stopped);
            assert!(o.truncated && !o.rolling);
            break;
        }
        if pushed_at.is_some() {
            assert!(o.rolling, "period {k} of the roll");
            rolling += 1;
        }
    }
    assert_eq!(pushed_at, Some(8));
    // 8 periods of motion, then the halted one ends it: 8 rolling steps, the 9th ends.
    assert_eq!(rolling, 8);
    let world = match plant.state {
        TaskState::Kicking(k) => k.world,
        _ => unreachable!(),
    };
    assert_eq!(world.walk.command, [0.0; 3]);
    let rolled = world.ball.pos.x - (plant.config().field.length / 2.0 - 1500.0);
    assert!((rolled - 1388.7).abs() < 2.0, "{rolled}");

    // The in-step roll (`roll_out = real-time`): the push, the roll and the end in one step.
    let mut c = quiet(KickModel::Authors2d);
    if let TaskConfig::Kicking(k) = &mut c.task {
        k.roll_out = crate::RollOut::RealTime;
    }
    let mut plant = Plant::new(c, 1).unwrap();
    place(&mut plant, 200.0, 0.0, 0.0);
    let (o, steps) = kick(&mut plant, [120.0, 0.0, 0.0]);
    assert_eq!((o.end, steps), (EndCause::Stopped, 8));

    // eq2: the same push ends in the same step, the robot stopped on the spot, and the
    // closed-form roll (v^2 / 2a = 1382 mm) stops 118 mm short.
    let mut plant = Plant::new(quiet(KickModel::Eq2), 1).unwrap();
    place(&mut plant, 200.0, 0.0, 0.0);
    let (o, _) = kick(&mut plant, [120.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::Stopped);
    assert!(
        o.done && !o.truncated,
        "eq2: a stopped ball is a true terminal state"
    );
}

#[test]
fn the_authors_ends_are_the_field_on_one_side_and_time() {
    // Turning on the spot past gamma 120 deg ends an eq2 episode, not an authors' one.
    let mut plant = Plant::new(quiet(KickModel::Authors2d), 1).unwrap();
    place(&mut plant, 1000.0, 0.0, 0.0);
    for _ in 0..60 {
        assert!(!plant.step(&[0.0, 0.0, 30.0]).done);
    }
    // Side-stepping over the -y touch line does not end it either; over +y it does.
    let mut plant = Plant::new(quiet(KickModel::Authors2d), 1).unwrap();
    let w = plant.soccer_world_mut().unwrap();
    w.walk.pose = Isometry2::new(Vector2::new(0.0, -2950.0), 0.0);
    for _ in 0..20 {
        assert!(!plant.step(&[0.0, -70.0, 0.0]).done);
    }
    let mut plant = Plant::new(quiet(KickModel::Authors2d), 1).unwrap();
    let w = plant.soccer_world_mut().unwrap();
    w.walk.pose = Isometry2::new(Vector2::new(0.0, 2950.0), 0.0);
    let (o, _) = kick(&mut plant, [0.0, 70.0, 0.0]);
    assert_eq!(o.end, EndCause::RobotOut);
    assert!(o.truncated, "the authors' field edge bootstraps");
    // No failure penalty: the plain authors' step reward, at most 3 in size.
    assert!(
        o.rewards[0] < 0.0 && o.rewards[0] >= -3.0,
        "{:?}",
        o.rewards
    );
}

#[test]
fn authors_reward_is_on_clipped_observations() {
    let p = KickModel::Authors2d.params();
    let far = crate::observe::Observation {
        rho: 5000.0,
        gamma: 170.0,
        phi: -175.0,
        psi: 100.0,
    };
    assert_eq!(p.step_reward(&far), -3.0);
    let eq2 = KickingParams::default();
    assert!(eq2.step_reward(&far) < -5.0);
}

#[test]
fn scaled_noise_keeps_vx_at_its_limit_and_feeds_the_rate_limit() {
    // Full sigma 0.3 noise: under the authors' reading the executed vx never exceeds 120 and
    // stays within 0.15 % of the command; the absolute reading reaches 138.
    for (model, top) in [(KickModel::Authors2d, 120.0), (KickModel::Eq2, 138.0)] {
        let mut plant = Plant::new(PlantConfig::kicking(model), 3).unwrap();
        place(&mut plant, 4000.0, 0.0, 0.0);
        let mut fastest: f64 = 0.0;
        for _ in 0..50 {
            plant.step(&[120.0, 0.0, 0.0]);
            if let WorldView::Soccer { robot_velocity, .. } = plant.world() {
                fastest = fastest.max(robot_velocity[0]);
            }
        }
        assert!(
            fastest <= top + 1e-9 && fastest > top - 1.0,
            "{model:?} {fastest}"
        );
    }
}

#[test]
fn a_strafe_into_the_ball_pushes_hard_against_the_start_bearing() {
    // The ball lies 60 mm from the robot, 40 deg off its +y side, and its stored direction
    // (the start bearing) is +y. A pure strafe along +y meets it at cos 0 against the stored
    // direction, at cos 40 against the current bearing: the authors' push is the harder one.
    let speed_of = |model: KickModel| {
        let mut plant = Plant::new(quiet(model), 1).unwrap();
        let w = plant.soccer_world_mut().unwrap();
        let ball = w.ball.pos;
        let robot = ball
            - Vector2::new(
                60.0 * 40f64.to_radians().sin(),
                60.0 * 40f64.to_radians().cos(),
            );
        w.walk.pose = Isometry2::new(robot.coords, 0.0);
        w.ball.direction = Vector2::y();
        w.walk.command = [0.0, 70.0, 0.0];
        let before = w.ball.pos;
        kick(&mut plant, [0.0, 70.0, 0.0]);
        match plant.world() {
            WorldView::Soccer { ball, .. } => (ball - before).norm(),
            _ => unreachable!(),
        }
    };
    let (authors, eq2) = (speed_of(KickModel::Authors2d), speed_of(KickModel::Eq2));
    assert!(authors > 1.15 * eq2, "authors {authors} mm, eq2 {eq2} mm");
}
