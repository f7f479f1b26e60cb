//! The soccer tasks on `nao-3d`: the same parameters, rewards and ends as the 2D readings
//! (kicking's Eq. 2, dribbling's Eq. 6), over the walking engine, the ball's physics and the
//! camera. A push is a contact of a foot or a shin with the ball; the learners observe the
//! robot's ball model.

use nalgebra::{Isometry2, Point2};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::{DribblingParams, KickedBall, KickingParams, TaskStep};
use crate::field::{heading_deg, wrap_deg, FieldParams};
use crate::metrics::EndCause;
use crate::nao3d::{Body3d, Frame3d, Nao3dParams};
use crate::observe::Observation;
use crate::params::SoccerParams;

/// The robot, the ball and the target of a `nao-3d` episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct World3d {
    pub body: Body3d,
    pub target: Point2<f64>,
    /// Episode time in s.
    pub time: f64,
    /// The clamped command of the last period `[vx mm/s, vy mm/s, vtheta deg/s]`.
    pub command: [f64; 3],
}

impl World3d {
    pub fn new(
        pose: Isometry2<f64>,
        ball: Point2<f64>,
        target: Point2<f64>,
        p: &Nao3dParams,
    ) -> Self {
        Self {
            body: Body3d::new(pose, ball, p),
            target,
            time: 0.0,
            command: [0.0; 3],
        }
    }

    pub fn robot(&self) -> Point2<f64> {
        Point2::from(self.body.gait.pose().translation.vector)
    }

    /// The true observation (rewards and ends are judged on it).
    pub fn exact(&self) -> Observation {
        Observation::exact(&self.body.gait.pose(), &self.body.ball_xy(), &self.target)
    }

    /// What the learners observe: the ball model's estimate seen from the robot.
    pub fn perceived(&self) -> Observation {
        Observation::exact(&self.body.gait.pose(), &self.body.model.pos, &self.target)
    }

    /// One control period with `action` clamped into the task's range.
    pub fn advance<R: Rng>(
        &mut self,
        action: [f64; 3],
        soccer: &SoccerParams,
        period: f64,
        p: &Nao3dParams,
        rng: &mut R,
        frames: Option<&mut Vec<Frame3d>>,
    ) -> Option<crate::nao3d::Touch> {
        self.command =
            std::array::from_fn(|i| action[i].clamp(soccer.action_min[i], soccer.action_max[i]));
        let touch = self
            .body
            .period(self.command, period, p, rng, frames, self.time);
        self.time += period;
        touch
    }
}

/// A running `nao-3d` kicking episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Kicking3d {
    pub world: World3d,
}

impl Kicking3d {
    /// An episode with the robot at `pose` and the ball at its start.
    pub fn at(
        pose: Isometry2<f64>,
        p: &KickingParams,
        field: &FieldParams,
        n: &Nao3dParams,
    ) -> Self {
        let target = field.opponent_goal();
        let ball = Point2::new(target.x - p.ball_to_goal, 0.0);
        Self {
            world: World3d::new(pose, ball, target, n),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng>(
        &mut self,
        action: [f64; 3],
        p: &KickingParams,
        n: &Nao3dParams,
        period: f64,
        field: &FieldParams,
        rng: &mut R,
        mut frames: Option<&mut Vec<Frame3d>>,
    ) -> TaskStep {
        let w = &mut self.world;
        let kick_point = w.body.ball_xy();
        let Some(touch) = w.advance(action, &p.soccer, period, n, rng, frames.as_deref_mut())
        else {
            let exact = w.exact();
            let (r, end) = p.step_outcome(&exact, &w.body.ball_xy(), &w.robot(), w.time, field);
            let mut s = TaskStep::new(w.perceived().to_array(), [r; 3]);
            s.end = end;
            s.truncated = end.is_some_and(|e| p.truncates(e));
            return s;
        };
        // The ball was pushed: the robot is commanded to a stop and the ball rolls out.
        let v = touch.ball_velocity.xy();
        let alpha_error = if v.norm() > 0.0 {
            wrap_deg(heading_deg(&v) - heading_deg(&(w.target - kick_point))).abs()
        } else {
            180.0
        };
        let (end, pos) = loop {
            if let Some(out) = rolled_out(w, field, &n.ball) {
                break out;
            }
            if w.time >= p.soccer.max_time - 1e-9 {
                break (EndCause::Stopped, w.body.ball_xy());
            }
            let before = w.body.ball_xy();
            w.advance([0.0; 3], &p.soccer, period, n, rng, frames.as_deref_mut());
            if let Some(out) = crossed(before, w.body.ball_xy(), field) {
                break out;
            }
        };
        let ball = KickedBall {
            end,
            pos,
            alpha_error,
        };
        let r = p.push_reward(&ball, field, &w.exact());
        let mut s = TaskStep::new(w.perceived().to_array(), [r; 3]);
        s.end = Some(end);
        s.truncated = p.truncates(end);
        s
    }
}

/// The pushed ball's end if it has come to rest or left the field.
fn rolled_out(
    w: &World3d,
    field: &FieldParams,
    ball: &crate::nao3d::BallParams,
) -> Option<(EndCause, Point2<f64>)> {
    let pos = w.body.ball_xy();
    if !field.contains(&pos) {
        return Some((EndCause::Wide, pos));
    }
    w.body
        .ball
        .at_rest_on(ball)
        .then_some((EndCause::Stopped, pos))
}

/// Whether the ball's path from `a` to `b` crossed a goal line this period: a goal between
/// the posts of the opponent goal (interpolated on the straight path), else wide.
fn crossed(a: Point2<f64>, b: Point2<f64>, field: &FieldParams) -> Option<(EndCause, Point2<f64>)> {
    let line = field.length / 2.0;
    if b.x < line || a.x >= line {
        return None;
    }
    let t = (line - a.x) / (b.x - a.x);
    let at = a + (b - a) * t;
    let end = if at.y.abs() < field.goal_half_width {
        EndCause::Goal
    } else {
        EndCause::Wide
    };
    Some((end, at))
}

/// A running `nao-3d` dribbling episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Dribbling3d {
    pub world: World3d,
}

impl Dribbling3d {
    pub fn at(pose: Isometry2<f64>, p: &DribblingParams, n: &Nao3dParams) -> Self {
        let (ball, target) = (Point2::from(p.ball_start), Point2::from(p.target));
        Self {
            world: World3d::new(pose, ball, target, n),
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn step<R: Rng>(
        &mut self,
        action: [f64; 3],
        p: &DribblingParams,
        n: &Nao3dParams,
        period: f64,
        field: &FieldParams,
        rng: &mut R,
        frames: Option<&mut Vec<Frame3d>>,
    ) -> TaskStep {
        let w = &mut self.world;
        w.advance(action, &p.soccer, period, n, rng, frames);
        let exact = w.exact();
        let mut s = TaskStep::new(w.perceived().to_array(), p.rewards(&exact, w.command[0]));
        s.forward_speed = w.body.gait.velocity()[0];
        s.fault = p.fault(&exact);
        p.end_step(
            &mut s,
            &w.body.ball_xy(),
            &w.robot(),
            &w.target,
            w.time,
            field,
        );
        s
    }
}
