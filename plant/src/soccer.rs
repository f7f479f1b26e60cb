//! The world shared by the soccer tasks: one robot, one ball, a target, and one control
//! period of the walk with the ball's reaction.

use nalgebra::{Isometry2, Point2};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::ball::{push, Ball, Push};
use crate::observe::Observation;
use crate::params::{PushHeading, RealismParams, SoccerParams, SpeedNoise, WalkParams};
use crate::walk::Walk;

/// The models a soccer step runs on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Models<'a> {
    pub soccer: &'a SoccerParams,
    pub walk: &'a WalkParams,
    pub realism: &'a RealismParams,
}

impl<'a> Models<'a> {
    /// The models of a soccer task of `config` whose walk limits and ball are `soccer`.
    pub fn of(config: &'a crate::PlantConfig, soccer: &'a SoccerParams) -> Models<'a> {
        Models {
            soccer,
            walk: &config.walk,
            realism: &config.realism,
        }
    }
}

/// What the ball does when the robot reaches it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Contact {
    /// Kicking: the first push ends the period (the task rolls the ball out).
    Kick,
    /// Dribbling: every push sets the ball's velocity and the ball rolls on.
    Dribble,
}

/// Robot, ball and target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct SoccerWorld {
    pub walk: Walk,
    pub ball: Ball,
    pub target: Point2<f64>,
    /// Episode time in s.
    pub time: f64,
}

impl SoccerWorld {
    /// Robot at `pose`, the ball at rest at `ball`; the ball's stored direction is the
    /// robot->ball bearing (what the authors' code holds before the first push).
    pub fn new(pose: Isometry2<f64>, ball: Point2<f64>, target: Point2<f64>) -> Self {
        let bearing = ball - Point2::from(pose.translation.vector);
        Self {
            walk: Walk::standing(pose),
            ball: Ball::at_rest(ball, bearing),
            target,
            time: 0.0,
        }
    }

    pub fn robot(&self) -> Point2<f64> {
        Point2::from(self.walk.pose.translation.vector)
    }

    pub fn exact(&self) -> Observation {
        Observation::exact(&self.walk.pose, &self.ball.pos, &self.target)
    }

    pub fn perceive<R: Rng>(&self, m: Models<'_>, rng: &mut R) -> Observation {
        Observation::perceived(
            &self.walk.pose,
            &self.ball.pos,
            &self.target,
            m.soccer,
            m.realism,
            rng,
        )
    }

    /// Starts a control period: latches `action` (clip and rate limit), draws the speed
    /// noise and advances the clock; returns the body velocity to execute.
    pub fn command_period<R: Rng>(
        &mut self,
        action: [f64; 3],
        m: Models<'_>,
        rng: &mut R,
    ) -> [f64; 3] {
        let p = m.soccer;
        self.walk.set_command(action, p, m.realism);
        let v = match p.speed_noise {
            SpeedNoise::Absolute => self.walk.noisy_command(m.walk, m.realism, 1.0, rng),
            SpeedNoise::Scaled => {
                let v = self.walk.noisy_command(m.walk, m.realism, p.noise, rng);
                let v = std::array::from_fn(|i| v[i].clamp(p.action_min[i], p.action_max[i]));
                self.walk.command = v;
                v
            }
        };
        self.time += m.walk.period;
        v
    }

    /// One control period with `action`. With [`Contact::Kick`] it returns at the first push,
    /// the ball moving and the robot as it was, for the caller to roll out.
    pub fn advance<R: Rng>(
        &mut self,
        action: [f64; 3],
        m: Models<'_>,
        contact: Contact,
        rng: &mut R,
    ) -> Option<Push> {
        let p = m.soccer;
        let v = self.command_period(action, m, rng);
        let dt = m.walk.period / f64::from(m.walk.substeps);
        let start_heading = self.walk.pose.rotation;
        for _ in 0..m.walk.substeps {
            self.walk.substep(v, dt, m.realism);
            let robot = self.robot();
            if (self.ball.pos - robot).norm() < p.push_radius {
                let clip = p.noise_clip;
                let mut draw =
                    || (0.8 * p.noise * rng.sample::<f64, _>(StandardNormal)).clamp(-clip, clip);
                let (n0, n1) = (draw(), draw());
                let walking = match p.push_heading {
                    PushHeading::Contact => self.walk.world_velocity(),
                    PushHeading::PeriodStart => {
                        let [vx, vy, _] = self.walk.velocity;
                        start_heading * nalgebra::Vector2::new(vx, vy)
                    }
                };
                let pushed = push(&robot, &walking, &self.ball, p, n0, n1);
                self.ball.vel = pushed.velocity();
                self.ball.direction = crate::field::unit_deg(pushed.heading);
                if contact == Contact::Kick {
                    return Some(pushed);
                }
            }
            self.ball.advance(dt, p.ball_decel);
        }
        None
    }
}

/// A uniform draw in `[lo, hi]` that accepts `lo == hi`.
pub(crate) fn uniform<R: Rng>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.gen::<f64>()
}
