//! `naodrl robot --task-reward kicking`: the kicking task's reward and episode end judged on
//! the bridge, from the robot's state, by the plant's own code, for a robot that reports
//! neither (the NAOqi agent sends zero rewards and `done` only for falls, chest presses and
//! new placements).
//!
//! Per period before the kick: `KickingParams::step_outcome` (Eq. 2's step reward, the robot
//! leaving the field, the |gamma| and |phi| limits, the 200 s timeout), the very function
//! the plant's step calls. The kick: the plant's contact test (`rho < push_radius`), or the
//! ball moving by more than [`KICK_MOVE_MM`] between two states while the robot was within
//! [`NEAR_MM`] of it (the push happens between two states). Then the ball is watched, field
//! position from odometry and (rho, gamma), until it crosses the goal line between the posts,
//! leaves the field, or stays within [`STILL_MM`] for [`STILL_STATES`] states; the end's
//! reward is `KickingParams::push_reward` of that ball. While it rolls, and after the end
//! until the robot's episode number moves (the operator's new placement), the bridge
//! commands zero and the learner is not stepped.

use link::RobotState;
use nalgebra::{Point2, Vector2};
use nao_plant::{heading_deg, wrap_deg, EndCause, FieldParams, KickedBall, KickingParams};
use nao_plant::{Observation, PlantConfig, TaskConfig};

/// A ball that moves this far between two states while the robot is near was kicked, mm.
pub const KICK_MOVE_MM: f64 = 30.0;
/// The robot is near the ball within this distance, mm (the push radius and a period's walk).
pub const NEAR_MM: f64 = 200.0;
/// A ball that moves less than this between two states is still, mm.
pub const STILL_MM: f64 = 10.0;
/// States of stillness that end the roll.
pub const STILL_STATES: u32 = 3;
/// A ball this close to the goal line or a touch line is on it, mm: the plant's closed-form
/// roll stops a ball exactly on the line it crosses, and NAOqi reports odometry as float32
/// (4.5 m to about 1e-4 mm). Larger would call a ball that stopped 3 mm short a goal.
pub const LINE_MM: f64 = 0.01;
/// States after which a roll is ended wherever the ball is.
pub const MAX_ROLL_STATES: u32 = 100;

/// What the judge makes of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Judged {
    /// Step the learner with this reward (per agent) and end flag.
    Step {
        /// The period's reward.
        reward: f64,
        /// The episode ended at this state.
        done: bool,
        /// With `done`: the end is a truncation, so the last update bootstraps (the plant's
        /// `KickingParams::truncates` of the end's cause).
        truncated: bool,
    },
    /// Do not step the learner; command zero (the ball rolls, or the episode is over).
    Hold,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Approach,
    Rolling {
        kick: Point2<f64>,
        last: Point2<f64>,
        still: u32,
        states: u32,
    },
    Ended,
}

/// Counters of the judge.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct JudgeCounters {
    /// Kicks seen.
    pub kicks: u64,
    /// Ends by cause: goal, wide, stopped, other (robot out, angle limits, timeout, the
    /// robot's own end).
    pub goals: u64,
    /// Kicked balls that left the field.
    pub wide: u64,
    /// Kicked balls that stopped on the field.
    pub stopped: u64,
    /// Episodes ended otherwise.
    pub other_ends: u64,
    /// Sum of the rewards given.
    pub reward_sum: f64,
}

/// One end of a kick as judged: for the stats file, and for tests that hold it against the
/// plant's own account of the same episode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KickEnd {
    /// The robot's episode number.
    pub episode: i64,
    /// Goal, Wide or Stopped.
    pub goal: bool,
    /// The end's reward (push reward of the plant's Eq. 2).
    pub reward: f64,
    /// Where the ball ended, field frame, mm.
    pub ball: [f64; 2],
}

/// The kicking task's judge for one robot.
#[derive(Debug, Clone)]
pub struct KickJudge {
    params: KickingParams,
    field: FieldParams,
    period_s: f64,
    episode: Option<i64>,
    steps: u64,
    last_ball: Option<(Point2<f64>, f64)>,
    phase: Phase,
    counters: JudgeCounters,
    kicks: Vec<KickEnd>,
}

impl KickJudge {
    /// The judge of `naodrl robot-sim`'s default kicking plant (the `eq2` reading), for a
    /// control period of `period_s`.
    pub fn kicking(period_s: f64) -> Self {
        let config = PlantConfig::with_task(TaskConfig::Kicking(KickingParams::default()));
        let TaskConfig::Kicking(params) = config.task else {
            unreachable!("built as kicking")
        };
        Self {
            params,
            field: config.field,
            period_s,
            episode: None,
            steps: 0,
            last_ball: None,
            phase: Phase::Approach,
            counters: JudgeCounters::default(),
            kicks: Vec::new(),
        }
    }

    /// The kicks judged so far, in order.
    pub fn kicks(&self) -> &[KickEnd] {
        &self.kicks
    }

    /// The counters.
    pub fn counters(&self) -> JudgeCounters {
        self.counters
    }

    /// The ball's field position seen in `s`.
    fn ball(s: &RobotState) -> Point2<f64> {
        let th = (s.odometry[2] + s.gamma).to_radians();
        Point2::new(
            s.odometry[0] + s.rho * th.cos(),
            s.odometry[1] + s.rho * th.sin(),
        )
    }

    /// Forgets the episode under way: after an interruption (the ball out of sight, the link
    /// down, a robot restarted) the next state starts the judging afresh, and a roll that was
    /// being watched is dropped rather than scored on a ball seen across the gap.
    pub fn interrupt(&mut self) {
        self.episode = None;
        self.steps = 0;
        self.last_ball = None;
        self.phase = Phase::Approach;
    }

    /// Judges a state with the ball in sight.
    pub fn judge(&mut self, s: &RobotState) -> Judged {
        if self.episode != Some(s.episode) {
            self.episode = Some(s.episode);
            self.steps = 0;
            self.last_ball = None;
            self.phase = Phase::Approach;
        }
        let ball = Self::ball(s);
        let obs = Observation {
            rho: s.rho,
            gamma: s.gamma,
            phi: s.phi,
            psi: s.psi,
        };
        let out = match self.phase {
            Phase::Ended => Judged::Hold,
            Phase::Approach => self.approach(s, ball, &obs),
            Phase::Rolling {
                kick,
                last,
                still,
                states,
            } => self.roll(s, ball, &obs, kick, last, still, states),
        };
        self.last_ball = Some((ball, s.rho));
        if let Judged::Step { reward, .. } = out {
            self.counters.reward_sum += reward;
        }
        out
    }

    fn approach(&mut self, s: &RobotState, ball: Point2<f64>, obs: &Observation) -> Judged {
        let moved = self
            .last_ball
            .filter(|&(_, rho)| rho < NEAR_MM)
            .is_some_and(|(b, _)| (ball - b).norm() > KICK_MOVE_MM);
        if moved || s.rho < self.params.soccer.push_radius {
            self.counters.kicks += 1;
            let kick = self.last_ball.map_or(ball, |(b, _)| b);
            self.phase = Phase::Rolling {
                kick,
                last: ball,
                still: 0,
                states: 0,
            };
            return Judged::Hold;
        }
        self.steps += 1;
        let robot = Point2::new(s.odometry[0], s.odometry[1]);
        let time = self.steps as f64 * self.period_s;
        let (reward, end) = self
            .params
            .step_outcome(obs, &ball, &robot, time, &self.field);
        let done = end.is_some() || s.done;
        if done {
            self.counters.other_ends += 1;
            self.phase = Phase::Ended;
        }
        // The robot's own end (a fall, a chest press) is terminal; a task end as the plant.
        let truncated = end.is_some_and(|e| self.params.truncates(e));
        Judged::Step {
            reward,
            done,
            truncated,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn roll(
        &mut self,
        s: &RobotState,
        ball: Point2<f64>,
        obs: &Observation,
        kick: Point2<f64>,
        last: Point2<f64>,
        still: u32,
        states: u32,
    ) -> Judged {
        let line = self.field.length / 2.0;
        let still = if (ball - last).norm() < STILL_MM {
            still + 1
        } else {
            0
        };
        let end = if ball.x >= line - LINE_MM && ball.y.abs() < self.field.goal_half_width {
            Some(EndCause::Goal)
        } else if ball.x.abs() >= line - LINE_MM
            || ball.y.abs() >= self.field.width / 2.0 - LINE_MM
            || !self.field.contains(&ball)
        {
            // Out, or on the boundary where the plant's closed-form roll leaves it.
            Some(EndCause::Wide)
        } else if still >= STILL_STATES || states + 1 >= MAX_ROLL_STATES {
            Some(EndCause::Stopped)
        } else {
            None
        };
        if s.done && end.is_none() {
            // The robot ended the episode while the ball rolled (a fall, a chest press): not
            // a kick's outcome, an ordinary terminal end with the period's reward.
            self.counters.other_ends += 1;
            self.phase = Phase::Ended;
            let reward = self.params.period_reward(obs, &ball, &self.field);
            return Judged::Step {
                reward,
                done: true,
                truncated: false,
            };
        }
        let Some(end) = end else {
            self.phase = Phase::Rolling {
                kick,
                last: ball,
                still,
                states: states + 1,
            };
            return Judged::Hold;
        };
        let target = self.field.opponent_goal();
        let way: Vector2<f64> = ball - kick;
        let alpha_error = if way.norm() > 0.0 {
            wrap_deg(heading_deg(&way) - heading_deg(&(target - kick))).abs()
        } else {
            180.0
        };
        let kicked = KickedBall {
            end,
            pos: ball,
            alpha_error,
        };
        match end {
            EndCause::Goal => self.counters.goals += 1,
            EndCause::Wide => self.counters.wide += 1,
            _ => self.counters.stopped += 1,
        }
        self.phase = Phase::Ended;
        let reward = self.params.push_reward(&kicked, &self.field, obs);
        self.kicks.push(KickEnd {
            episode: s.episode,
            goal: end == EndCause::Goal,
            reward,
            ball: [ball.x, ball.y],
        });
        Judged::Step {
            reward,
            done: true,
            truncated: self.params.truncates(end),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(episode: i64, robot: [f64; 3], ball: [f64; 2]) -> RobotState {
        let pose =
            nalgebra::Isometry2::new(Vector2::new(robot[0], robot[1]), robot[2].to_radians());
        let o = Observation::exact(
            &pose,
            &Point2::new(ball[0], ball[1]),
            &Point2::new(4500.0, 0.0),
        );
        RobotState {
            rho: o.rho,
            gamma: o.gamma,
            phi: o.phi,
            psi: o.psi,
            ball_seen: true,
            odometry: robot,
            episode,
            ..RobotState::default()
        }
    }

    #[test]
    fn the_timeout_bootstraps_and_an_interruption_starts_afresh() {
        let mut j = KickJudge::kicking(0.2);
        let s = state(0, [2000.0, 0.0, 0.0], [3000.0, 0.0]);
        // 200 s at 0.2 s a period: the 1000th state is the timeout, a truncation (eq2).
        for k in 1..1000 {
            assert!(
                matches!(j.judge(&s), Judged::Step { done: false, .. }),
                "state {k}"
            );
        }
        assert!(matches!(
            j.judge(&s),
            Judged::Step {
                done: true,
                truncated: true,
                ..
            }
        ));
        assert_eq!(j.judge(&s), Judged::Hold, "over until the episode moves");
        // A restarted robot counts from episode 0 again: after an interruption the judge
        // takes it as a fresh episode rather than holding it.
        j.interrupt();
        assert!(matches!(j.judge(&s), Judged::Step { done: false, .. }));
    }

    #[test]
    fn steps_are_the_plants_reward_and_a_goal_is_k() {
        let mut j = KickJudge::kicking(0.2);
        let p = KickingParams::default();
        let s = state(0, [2000.0, 0.0, 0.0], [3000.0, 0.0]);
        let Judged::Step { reward, done, .. } = j.judge(&s) else {
            panic!("a step")
        };
        let o = Observation {
            rho: s.rho,
            gamma: s.gamma,
            phi: s.phi,
            psi: s.psi,
        };
        assert_eq!((reward, done), (p.step_reward(&o), false));
        // Near the ball, then the ball is kicked straight into the goal and lies behind the line.
        assert!(matches!(
            j.judge(&state(0, [2900.0, 0.0, 0.0], [3000.0, 0.0])),
            Judged::Step { .. }
        ));
        assert_eq!(
            j.judge(&state(0, [2960.0, 0.0, 0.0], [3400.0, 0.0])),
            Judged::Hold
        );
        let Judged::Step { reward, done, .. } =
            j.judge(&state(0, [2960.0, 0.0, 0.0], [4500.0, 0.0]))
        else {
            panic!("the end")
        };
        assert!(done && (reward - p.k).abs() < 1e-9, "{reward}");
        // Over until the robot's episode moves.
        assert_eq!(
            j.judge(&state(0, [2960.0, 0.0, 0.0], [4500.0, 0.0])),
            Judged::Hold
        );
        assert!(matches!(
            j.judge(&state(1, [2000.0, 0.0, 0.0], [3000.0, 0.0])),
            Judged::Step { done: false, .. }
        ));
        let c = j.counters();
        assert_eq!((c.kicks, c.goals), (1, 1));
    }

    #[test]
    fn a_ball_stopping_short_earns_the_plants_push_reward() {
        let mut j = KickJudge::kicking(0.2);
        j.judge(&state(0, [2900.0, 0.0, 0.0], [3000.0, 0.0]));
        assert_eq!(
            j.judge(&state(0, [2900.0, 0.0, 0.0], [3800.0, 300.0])),
            Judged::Hold
        );
        // It lands at (4000, 300) and lies still: three still states end the roll.
        let mut holds = 0;
        let last = loop {
            match j.judge(&state(0, [2900.0, 0.0, 0.0], [4000.0, 300.0])) {
                Judged::Hold => holds += 1,
                other => break other,
            }
            assert!(holds < 10, "never ended");
        };
        assert_eq!(holds, STILL_STATES);
        let Judged::Step { reward, done, .. } = last else {
            panic!("stopped")
        };
        let p = KickingParams::default();
        let psi: f64 = (Point2::new(4000.0, 300.0) - Point2::new(4500.0, 0.0)).norm();
        let alpha = (300.0f64.atan2(1000.0).to_degrees() - 0.0).abs();
        let want = p.k * (-psi / p.psi0).exp() * (-alpha / p.alpha0).exp();
        assert!(done && (reward - want).abs() < 1e-9, "{reward} {want}");
        assert_eq!(j.counters().stopped, 1);
    }

    #[test]
    fn a_ball_reported_a_hair_short_of_the_line_between_the_posts_is_a_goal() {
        // As the agent reports it: float32 odometry puts the ball 0.004 mm short.
        let mut j = KickJudge::kicking(0.2);
        j.judge(&state(0, [2900.0, 0.0, 0.0], [3000.0, 0.0]));
        let end = loop {
            match j.judge(&state(0, [2900.0, 0.0, 0.0], [4499.996, -370.0])) {
                Judged::Hold => {}
                other => break other,
            }
        };
        let p = KickingParams::default();
        let alpha = (-370.0f64).atan2(1499.996).to_degrees().abs();
        let Judged::Step { reward, done, .. } = end else {
            panic!("the end")
        };
        assert!(done && (reward - p.k * (-alpha / p.alpha0).exp()).abs() < 1e-9);
        assert_eq!(j.counters().goals, 1);
    }

    #[test]
    fn the_robots_own_end_and_the_angle_limit_end_the_episode() {
        let mut j = KickJudge::kicking(0.2);
        let mut s = state(0, [2000.0, 0.0, 0.0], [3000.0, 0.0]);
        s.done = true;
        assert!(matches!(j.judge(&s), Judged::Step { done: true, .. }));
        // Facing away: |gamma| > 120 is a terminal loss with the failure penalty.
        let s = state(1, [2000.0, 0.0, 180.0], [3000.0, 0.0]);
        let Judged::Step { reward, done, .. } = j.judge(&s) else {
            panic!("a step")
        };
        let p = KickingParams::default();
        let o = Observation {
            rho: s.rho,
            gamma: s.gamma,
            phi: s.phi,
            psi: s.psi,
        };
        assert!(done && (reward - (p.step_reward(&o) - p.failure_penalty)).abs() < 1e-9);
        assert_eq!(j.counters().other_ends, 2);
    }
}
