//! Plant tests: constructed trajectories for every end condition, the episode protocol,
//! seeding and snapshots.

use nalgebra::{Isometry2, Point2, Vector2};

use super::*;
use crate::observe::pose_for;
use crate::tasks::{DribblingParams, KickReward, KickingParams, MountainCarParams};

fn quiet_walk(task: TaskConfig) -> PlantConfig {
    let mut c = PlantConfig::with_task(task);
    c.walk.speed_noise_sigma = 0.0;
    c
}

fn kicking(p: KickingParams) -> Plant {
    Plant::new(quiet_walk(TaskConfig::Kicking(p)), 5).unwrap()
}

/// Puts the robot at `dist` from the ball, at bearing `gamma` and angle `phi`.
fn place(plant: &mut Plant, dist: f64, gamma: f64, phi: f64) {
    let w = plant.soccer_world_mut().unwrap();
    w.walk = crate::walk::Walk::standing(pose_for(&w.ball.pos, &w.target, dist, gamma, phi));
}

fn run_until_done(
    plant: &mut Plant,
    max: usize,
    policy: impl Fn([f64; 4]) -> [f64; 3],
) -> StepOutput {
    for _ in 0..max {
        let o = *plant.output();
        if o.done {
            return o;
        }
        plant.step(&policy(o.obs));
    }
    panic!("no end after {max} steps");
}

#[test]
fn goal_wide_and_short_pushes() {
    let p = KickingParams {
        ball_to_goal: 1000.0,
        ..KickingParams::default()
    };
    // Straight at the goal from 1 m: the ball rolls 1.38 m, a goal; reward K exp(-alpha/alpha0).
    let mut plant = kicking(p);
    place(&mut plant, 300.0, 0.0, 0.0);
    let o = run_until_done(&mut plant, 100, |_| [120.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::Goal);
    assert!(
        o.rewards[0] > 0.95 * p.k && o.rewards[0] <= p.k,
        "{:?}",
        o.rewards
    );
    assert_eq!(o.rewards[0], o.rewards[2]);
    let m = *plant.last_metrics().unwrap();
    assert!(
        m.outcome.goal()
            && m.outcome.end == EndCause::Goal
            && m.outcome.steps == (o.time / 0.2).round() as u64
    );
    match plant.world() {
        WorldView::Soccer {
            ball,
            ball_velocity,
            ..
        } => {
            assert!((ball.x - 4500.0).abs() < 1e-6 && ball.y.abs() < 5.0);
            assert_eq!(ball_velocity.norm(), 0.0);
        }
        other => panic!("{other:?}"),
    }
    // 40 deg off: crosses the line at 1000 tan 40 = 839 mm > 750: wide of the post.
    let mut plant = kicking(p);
    place(&mut plant, 300.0, 0.0, 40.0);
    let o = run_until_done(&mut plant, 100, |_| [120.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::Wide);
    // 35 deg off: 700 mm, inside the post.
    let mut plant = kicking(p);
    place(&mut plant, 300.0, 0.0, 35.0);
    assert_eq!(
        run_until_done(&mut plant, 100, |_| [120.0, 0.0, 0.0]).end,
        EndCause::Goal
    );
    // From the paper's 1.5 m the same kick stops 1500 - 1382 = 118 mm short.
    let mut plant = kicking(KickingParams::default());
    place(&mut plant, 300.0, 0.0, 0.0);
    let o = run_until_done(&mut plant, 100, |_| [120.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::Stopped);
    let expect = 200.0 * (-(1500.0 - 1382.4) / 300.0f64).exp();
    assert!(
        (o.rewards[0] - expect).abs() < 0.02 * expect,
        "{} vs {expect}",
        o.rewards[0]
    );
    assert!((o.obs[3] - 117.6).abs() < 2.0, "psi {}", o.obs[3]);
}

#[test]
fn authors_reward_option() {
    let p = KickingParams {
        ball_to_goal: 1000.0,
        reward: KickReward::Authors,
        ..KickingParams::default()
    };
    let mut plant = kicking(p);
    place(&mut plant, 300.0, 0.0, 0.0);
    plant.step(&[0.0; 3]);
    let o = *plant.output();
    let expect = -(o.obs[0] / 800.0 + o.obs[1].abs() / 70.0 + o.obs[2].abs() / 90.0);
    assert!(
        (o.rewards[0] - expect).abs() < 0.01,
        "{} {expect}",
        o.rewards[0]
    );
    let o = run_until_done(&mut plant, 100, |_| [120.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::Goal);
    assert!(o.rewards[0] > 195.0 && o.rewards[0] <= 200.0);
}

#[test]
fn kicking_end_conditions() {
    // Timeout: standing still for 200 s.
    let mut plant = kicking(KickingParams::default());
    place(&mut plant, 1000.0, 0.0, 0.0);
    let o = run_until_done(&mut plant, 2000, |_| [0.0; 3]);
    assert_eq!(o.end, EndCause::Timeout);
    assert!(o.truncated, "a time limit bootstraps");
    assert_eq!(plant.last_metrics().unwrap().outcome.steps, 1000);
    assert!((o.time - 200.0).abs() < 1e-9);
    let r = -(1000.0 / 2000.0);
    assert!((plant.last_metrics().unwrap().outcome.mean_return - 1000.0 * r).abs() < 1000.0 * 0.01);
    // Gamma limit: turning on the spot at 30 deg/s until the ball is behind 120 deg.
    let mut plant = kicking(KickingParams::default());
    place(&mut plant, 1000.0, 0.0, 0.0);
    let o = run_until_done(&mut plant, 100, |_| [0.0, 0.0, 30.0]);
    assert_eq!(o.end, EndCause::GammaLimit);
    assert!(o.obs[1].abs() > 119.0 && o.obs[1].abs() < 130.0);
    // Losing the ball is a true terminal state that costs the failure penalty on top of the
    // step reward -(rho/2000 + |gamma|/90 + |phi|/90), so ending early never pays.
    let step = -(o.obs[0] / 2000.0 + o.obs[1].abs() / 90.0 + o.obs[2].abs() / 90.0);
    assert!(
        (o.rewards[0] - (step - 100.0)).abs() < 0.05,
        "{} vs {}",
        o.rewards[0],
        step - 100.0
    );
    assert!(o.done && !o.truncated);
    // Phi limit: standing beyond the ball.
    let mut plant = kicking(KickingParams::default());
    place(&mut plant, 1000.0, 0.0, 170.0);
    assert_eq!(
        run_until_done(&mut plant, 3, |_| [0.0; 3]).end,
        EndCause::PhiLimit
    );
    // Robot out: facing the ball from near the touch line, side-stepping over it.
    let mut plant = kicking(KickingParams::default());
    let heading = (-2950.0f64).atan2(-1000.0);
    plant.soccer_world_mut().unwrap().walk.pose =
        Isometry2::new(Vector2::new(4000.0, 2950.0), heading);
    let o = run_until_done(&mut plant, 100, |_| [0.0, -70.0, 0.0]);
    assert_eq!(o.end, EndCause::RobotOut);
}

#[test]
fn dribbling_end_conditions_and_indices() {
    let dp = DribblingParams::default();
    let dribbling = || Plant::new(quiet_walk(TaskConfig::Dribbling(dp)), 9).unwrap();
    // Timeout, standing still behind the ball: in control (rho 247.5 < 250) but slow, so
    // r_x = -1, r_y = r_theta = +1; %S_Fmax 0, %T_FS 0, F = 50.
    let mut plant = dribbling();
    place(&mut plant, 247.5, 0.0, 0.0);
    let o = run_until_done(&mut plant, 2000, |_| [0.0; 3]);
    assert_eq!(o.end, EndCause::Timeout);
    assert_eq!(o.rewards, [-1.0, 1.0, 1.0]);
    let d = plant.last_metrics().unwrap().outcome.dribbling.unwrap();
    assert_eq!((d.s_fmax_pct, d.t_fs_pct, d.fitness), (0.0, 0.0, 50.0));
    // Target reached: walking straight, the ball is pushed again and again up the field.
    let mut plant = dribbling();
    place(&mut plant, 247.5, 0.0, 0.0);
    let o = run_until_done(&mut plant, 1000, |[_, g, ..]| [100.0, 0.0, g]);
    assert_eq!(o.end, EndCause::TargetReached);
    let m = plant.last_metrics().unwrap();
    let d = m.outcome.dribbling.unwrap();
    assert!(d.s_fmax_pct > 90.0 && d.s_fmax_pct <= 100.0, "{d:?}");
    assert!((d.fitness - ((100.0 - d.s_fmax_pct) + d.t_fs_pct) / 2.0).abs() < 1e-12);
    // Ball out: pushing the ball over the touch line.
    let mut plant = dribbling();
    {
        let w = plant.soccer_world_mut().unwrap();
        w.ball = crate::ball::Ball::at_rest(Point2::new(0.0, 2800.0), Vector2::y());
        w.walk.pose = Isometry2::new(Vector2::new(0.0, 2500.0), 90f64.to_radians());
    }
    assert_eq!(
        run_until_done(&mut plant, 500, |_| [100.0, 0.0, 0.0]).end,
        EndCause::BallOut
    );
    // Robot out: walking away from the ball over the own goal line.
    let mut plant = dribbling();
    plant.soccer_world_mut().unwrap().walk.pose =
        Isometry2::new(Vector2::new(-4300.0, 0.0), std::f64::consts::PI);
    let o = run_until_done(&mut plant, 100, |_| [100.0, 0.0, 0.0]);
    assert_eq!(o.end, EndCause::RobotOut);
    // Losing the ball for good is terminal and costs every agent the failure penalty: -1 -
    // 99, the fault state for ever at discount 0.99.
    for r in o.rewards {
        assert!((r + 100.0).abs() < 1e-9, "{:?}", o.rewards);
    }
    assert!(!o.truncated);
}

#[test]
fn mountain_car_pumping_reaches_the_goal_and_zero_does_not() {
    let cfg = PlantConfig::with_task(TaskConfig::MountainCar3d(MountainCarParams::default()));
    let mut plant = Plant::new(cfg, 0).unwrap();
    assert_eq!(
        (plant.n_obs(), plant.n_actions(), plant.n_agents()),
        (4, 2, 2)
    );
    let o = run_until_done(&mut plant, 5000, |[_, vx, _, vy]| {
        let pump = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
        [pump(vx), pump(vy), 0.0]
    });
    assert_eq!(o.end, EndCause::BothAtGoal);
    let m = plant.last_metrics().unwrap();
    assert!(m.outcome.steps < 400, "{}", m.outcome.steps);
    // Each agent pays -1 per step short of its goal; the last step finds both there.
    for r in &m.returns[..2] {
        assert!(
            *r >= -(m.outcome.steps as f64 - 1.0) && *r < 0.0,
            "{:?}",
            m.returns
        );
    }
    // Only x pumps: x reaches its goal and earns 0 from then on; y stays in the valley.
    let mut plant = Plant::new(cfg, 0).unwrap();
    let o = run_until_done(&mut plant, 6000, |[_, vx, ..]| {
        [if vx >= 0.0 { 1.0 } else { -1.0 }, 0.0, 0.0]
    });
    assert_eq!(o.end, EndCause::StepLimit);
    let m = plant.last_metrics().unwrap();
    assert_eq!(m.outcome.steps, 5000);
    assert!(m.returns[0] > -400.0);
    // The limit truncates the task (the learners bootstrap): y, still short of its goal,
    // gets the plain -1 to the end; x, at its goal, 0.
    assert!(o.truncated);
    assert_eq!(&o.rewards[..2], &[0.0, -1.0]);
    assert_eq!(m.returns[1], -5000.0);
    assert!(
        (o.obs[2] + std::f64::consts::FRAC_PI_6).abs() < 1e-9,
        "zero force stays at the bottom"
    );
}

#[test]
fn mountain_car_reward_follows_the_current_position() {
    // x starts at its goal and is pushed back out of it; y stays in its valley. x earns 0
    // while at or past 0.5 and -1 again once it falls short: no flag stays set.
    let cfg = PlantConfig::with_task(TaskConfig::MountainCar3d(MountainCarParams::default()));
    let mut plant = Plant::new(cfg, 0).unwrap();
    if let TaskState::MountainCar(car) = &mut plant.state {
        car.pos[0] = 0.58;
        car.vel[0] = -0.02;
    }
    let mut seen = Vec::new();
    for _ in 0..10 {
        let o = *plant.step(&[-1.0, 0.0]);
        seen.push((o.obs[0] >= 0.5, o.rewards[0]));
        assert_eq!(o.rewards[1], -1.0);
    }
    assert!(seen.iter().all(|&(at, r)| r == if at { 0.0 } else { -1.0 }));
    assert!(
        seen.first().unwrap().0 && !seen.last().unwrap().0,
        "{seen:?}"
    );
}

#[test]
fn done_is_output_once_then_a_fresh_episode() {
    let mut plant = Plant::new(PlantConfig::default(), 3).unwrap();
    let first = *plant.output();
    assert_eq!(
        (first.done, first.rewards, first.time, plant.episode()),
        (false, [0.0; 3], 0.0, 0)
    );
    let done = run_until_done(&mut plant, 2000, |[_, g, p, _]| [120.0, -0.1 * p, g]);
    assert!(done.done && done.end != EndCause::Running);
    assert_eq!(plant.last_metrics().unwrap().episode, 0);
    let next = *plant.step(&[f64::NAN; 3]);
    assert!(
        !next.done && next.rewards == [0.0; 3] && next.time == 0.0 && next.end == EndCause::Running
    );
    assert_eq!(plant.episode(), 1);
    assert_ne!(next.obs, first.obs);
    assert_eq!(plant.last_metrics().unwrap().episode, 0);
}

#[test]
fn bad_actions_are_flagged_not_fatal() {
    let mut plant = Plant::new(PlantConfig::default(), 3).unwrap();
    assert!(plant.step(&[f64::NAN, f64::INFINITY, 1.0]).action_fault);
    assert!(plant.step(&[1.0]).action_fault);
    assert!(plant.step(&[]).action_fault);
    assert!(!plant.step(&[1.0, 2.0, 3.0]).action_fault);
    match plant.world() {
        WorldView::Soccer { command, .. } => assert_eq!(command, [1.0, 2.0, 3.0]),
        other => panic!("{other:?}"),
    }
}

fn trace(plant: &mut Plant, n: usize) -> Vec<StepOutput> {
    (0..n)
        .map(|k| {
            let [rho, g, p, _] = plant.output().obs;
            let a = [(rho + k as f64) % 130.0, -0.3 * p, g];
            *plant.step(&a)
        })
        .collect()
}

#[test]
fn same_seed_same_episodes_and_snapshots_continue_bit_for_bit() {
    for task in [
        TaskConfig::default(),
        TaskConfig::Dribbling(DribblingParams::default()),
        TaskConfig::MountainCar3d(MountainCarParams::default()),
    ] {
        let mut cfg = PlantConfig::with_task(task);
        cfg.realism = crate::params::RealismParams {
            bhuman_perception: true,
            latency: true,
            hold_walk_step: true,
            ..cfg.realism
        };
        let (mut a, mut b) = (Plant::new(cfg, 11).unwrap(), Plant::new(cfg, 11).unwrap());
        assert_eq!(trace(&mut a, 700), trace(&mut b, 700));
        let mut c = Plant::new(cfg, 12).unwrap();
        if !matches!(task, TaskConfig::MountainCar3d(_)) {
            assert_ne!(
                trace(&mut c, 50),
                trace(&mut Plant::new(cfg, 11).unwrap(), 50)
            );
        }
        let snap = a.snapshot();
        let ahead = trace(&mut a, 1500);
        let mut other = Plant::new(PlantConfig::default(), 99).unwrap();
        other.restore(&snap).unwrap();
        let again = trace(&mut other, 1500);
        let bits = |v: &[StepOutput]| {
            v.iter()
                .flat_map(|o| {
                    o.obs
                        .iter()
                        .chain(&o.rewards)
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&ahead), bits(&again));
        assert_eq!(ahead, again);
        assert_eq!(a.episode(), other.episode());
        assert_eq!(a.last_metrics(), other.last_metrics());
    }
    let mut p = Plant::new(PlantConfig::default(), 1).unwrap();
    let e = p.restore(b"junk").unwrap_err();
    assert!(e.to_string().contains("plant snapshot expected"), "{e}");
    let mut s = p.snapshot();
    s[8] = 7;
    let e = p.restore(&s).unwrap_err();
    assert!(
        matches!(
            e,
            SnapshotError::Frame(FrameError::Version { found: 7, .. })
        ),
        "{e}"
    );
    let mut s = p.snapshot();
    let n = s.len();
    s[n / 2] ^= 1;
    let e = p.restore(&s).unwrap_err();
    assert!(e.to_string().contains("plant snapshot is corrupt"), "{e}");
    let e = p.restore(&s[..n - 1]).unwrap_err();
    assert!(e.to_string().contains("plant snapshot truncated"), "{e}");
}

#[test]
fn kicking_start_distribution() {
    let p = KickingParams::default();
    let mut plant = Plant::new(PlantConfig::default(), 21).unwrap();
    let mut left = 0;
    for _ in 0..500 {
        let o = Observation::exact_of(&plant);
        assert!(o.rho >= 950.0 && o.rho <= 1050.0 && o.gamma.abs() <= 30.0 && o.phi.abs() <= 90.0);
        assert!((o.psi - p.ball_to_goal).abs() < 1e-9);
        left += usize::from(o.phi > 0.0);
        plant.output.done = true;
        plant.step(&[0.0; 3]);
    }
    assert!((200..300).contains(&left), "{left}");
}

use crate::observe::Observation;

impl Observation {
    fn exact_of(plant: &Plant) -> Self {
        match plant.world() {
            WorldView::Soccer {
                robot,
                ball,
                target,
                ..
            } => Observation::exact(&robot, &ball, &target),
            other => panic!("{other:?}"),
        }
    }
}
