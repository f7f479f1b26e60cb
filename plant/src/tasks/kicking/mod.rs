//! Inwalk kicking (paper section 4.1): walk to the ball and push it into the goal.

use nalgebra::Point2;
use rand::Rng;
use serde::{Deserialize, Serialize};

mod model;
mod roll;

pub use model::{EndSignal, GoalTest, KickEnds, KickModel, KickReward, RollOut, RollSpeed};

use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::field::{heading_deg, wrap_deg, FieldParams};
use crate::metrics::EndCause;
use crate::observe::{pose_for, Observation};
use crate::params::SoccerParams;
use crate::soccer::{uniform, Contact, Models, SoccerWorld};

/// Parameters of the kicking task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KickingParams {
    /// Walk limits, ball and push (the notes' kicking values).
    pub soccer: SoccerParams,
    /// Ball start: this far (mm) in front of the opponent goal centre. Paper: 1500.
    pub ball_to_goal: f64,
    /// Robot start distance range in mm. Notes: 950..1050 ("1 m around the ball").
    pub start_rho: [f64; 2],
    /// Robot start |phi| bound in deg (the robot behind the ball). Notes: 90.
    pub start_phi: f64,
    /// Robot start |phi| lower bound in deg: |phi| is uniform in [this, `start_phi`]. 0 for
    /// `eq2`; 20 for the authors' start box, whose starts the notes measured at |phi| in
    /// 20..90 deg (median about 58; ours 55), aligned starts being rare.
    pub start_phi_min: f64,
    /// Robot start |gamma| bound in deg ("always facing it"). Notes: 30.
    pub start_gamma: f64,
    /// The episode ends when |gamma| exceeds this (deg), under [`KickEnds::Eq2`]. Notes: 120.
    pub end_gamma: f64,
    /// The episode ends when |phi| exceeds this (deg), under [`KickEnds::Eq2`]. Notes: 160.
    pub end_phi: f64,
    /// Which tests end an episode.
    pub ends: KickEnds,
    /// Which ends bootstrap.
    pub end_signal: EndSignal,
    /// The ball's roll after the push.
    pub roll_out: RollOut,
    /// How the rolling ball slows per period (the real-time and per-period roll-outs).
    pub roll_speed: RollSpeed,
    /// Where the goal test reads the rolling ball (the real-time and per-period roll-outs).
    pub goal_test: GoalTest,
    /// Eq. 2 or the authors' reward.
    pub reward: KickReward,
    /// K of Eq. 2: the push reward of a perfect kick. 200, as the authors' goal bonus: a
    /// goal straight in earns 200, against about -0.6 per step on the way (-25 over a typical
    /// 8 s approach), so a goal is worth many approaches.
    pub k: f64,
    /// psi0 of Eq. 2 in mm. 300: a ball stopping 300 mm short earns K/e, 1 m short 3.6 %.
    pub psi0: f64,
    /// alpha0 of Eq. 2 in deg. 20: a goal at the post from 1.5 m (alpha about 26 deg) earns
    /// 27 % of K, a ball 45 deg off 11 %.
    pub alpha0: f64,
    /// rho_max of Eq. 2 in mm. Paper: 2000.
    pub rho_max: f64,
    /// gamma_max of Eq. 2 in deg. Paper: 90.
    pub gamma_max: f64,
    /// phi_max of Eq. 2 in deg. Paper: 90.
    pub phi_max: f64,
    /// Authors' reward: per-step divisors and clips `[rho mm, gamma deg, phi deg]`. Notes:
    /// [800, 70, 90], the RBF grid's ranges.
    pub authors_scale: [f64; 3],
    /// Authors' reward: goal bonus. Notes: 200.
    pub goal_bonus: f64,
    /// Authors' reward: goal bonus length scale in mm. Notes: 500.
    pub goal_bonus_scale: f64,
    /// Authors' reward: the shoot bonus's zone, mm in front of the goal line. Their code:
    /// the ball's start distance less two thirds of it, 500.
    pub shoot_zone: f64,
    /// Authors' reward: the posts' half-width in mm of the shoot bonus's cone, which runs
    /// from the ball's start to the posts. Their code: 750, the real goal mouth.
    pub shoot_posts: f64,
    /// Authors' reward: the shoot bonus's depth gain, `gain ((1 + |d - zone| / zone)^2 - 1)`
    /// at a distance d from the line (30 at the line). Their code: 10.
    pub shoot_gain: f64,
    /// Authors' reward: the shoot bonus's centre term, `centre exp(-|y| / centre_scale)`.
    /// Their code: 4.
    pub shoot_centre: f64,
    /// Authors' reward: the centre term's length scale in mm. Their code: 250.
    pub shoot_centre_scale: f64,
    /// Reward units subtracted from the step reward when a true terminal state loses the ball
    /// (robot out, |gamma| or |phi| past its limit). Eq. 2 says nothing of these ends; with
    /// the plain step reward a learner gains by ending an episode early (its return stops
    /// falling), and learns to once a source stops guiding it. `eq2`: 100, about what 100
    /// more steps on the way would cost; the authors' code: 0 (its ends bootstrap).
    pub failure_penalty: f64,
}

impl Default for KickingParams {
    fn default() -> Self {
        Self {
            soccer: SoccerParams::default(),
            ball_to_goal: 1500.0,
            start_rho: [950.0, 1050.0],
            start_phi: 90.0,
            start_phi_min: 0.0,
            start_gamma: 30.0,
            end_gamma: 120.0,
            end_phi: 160.0,
            ends: KickEnds::Eq2,
            end_signal: EndSignal::Semantic,
            roll_out: RollOut::Instant,
            roll_speed: RollSpeed::Linear,
            goal_test: GoalTest::Crossing,
            reward: KickReward::Eq2,
            k: 200.0,
            psi0: 300.0,
            alpha0: 20.0,
            rho_max: 2000.0,
            gamma_max: 90.0,
            phi_max: 90.0,
            authors_scale: [800.0, 70.0, 90.0],
            goal_bonus: 200.0,
            goal_bonus_scale: 500.0,
            shoot_zone: 500.0,
            shoot_posts: 750.0,
            shoot_gain: 10.0,
            shoot_centre: 4.0,
            shoot_centre_scale: 250.0,
            failure_penalty: 100.0,
        }
    }
}

impl KickingParams {
    pub(crate) fn validate(&self, field: &FieldParams) -> Result<(), ConfigError> {
        self.soccer.validate()?;
        check_range("kicking.ball_to_goal", self.ball_to_goal, 0.0, field.length)?;
        check_range("kicking.start_rho", self.start_rho[0], 0.0, 1e5)?;
        check_range(
            "kicking.start_rho",
            self.start_rho[1],
            self.start_rho[0],
            1e5,
        )?;
        check_range("kicking.start_phi", self.start_phi, 0.0, 180.0)?;
        check_range(
            "kicking.start_phi_min",
            self.start_phi_min,
            0.0,
            self.start_phi,
        )?;
        check_range("kicking.start_gamma", self.start_gamma, 0.0, 180.0)?;
        check_range("kicking.end_gamma", self.end_gamma, 0.0, 180.0)?;
        check_range("kicking.end_phi", self.end_phi, 0.0, 180.0)?;
        check_range("kicking.k", self.k, -1e6, 1e6)?;
        check_range("kicking.psi0", self.psi0, 1e-6, 1e6)?;
        check_range("kicking.alpha0", self.alpha0, 1e-6, 1e6)?;
        check_range("kicking.rho_max", self.rho_max, 1e-6, 1e6)?;
        check_range("kicking.gamma_max", self.gamma_max, 1e-6, 1e6)?;
        check_range("kicking.phi_max", self.phi_max, 1e-6, 1e6)?;
        for s in self.authors_scale {
            check_range("kicking.authors_scale", s, 1e-6, 1e6)?;
        }
        check_range("kicking.goal_bonus", self.goal_bonus, -1e6, 1e6)?;
        check_range("kicking.goal_bonus_scale", self.goal_bonus_scale, 1e-6, 1e6)?;
        check_range("kicking.shoot_zone", self.shoot_zone, 1e-6, 1e6)?;
        check_range("kicking.shoot_posts", self.shoot_posts, 0.0, 1e6)?;
        check_range("kicking.shoot_gain", self.shoot_gain, -1e6, 1e6)?;
        check_range("kicking.shoot_centre", self.shoot_centre, -1e6, 1e6)?;
        check_range(
            "kicking.shoot_centre_scale",
            self.shoot_centre_scale,
            1e-6,
            1e6,
        )?;
        check_range("kicking.failure_penalty", self.failure_penalty, 0.0, 1e6)?;
        // The farthest start must be on the field.
        let ball_x = field.length / 2.0 - self.ball_to_goal;
        let reach = self.start_rho[1];
        if ball_x - reach < -field.length / 2.0 || reach > field.width / 2.0 {
            return Err(ConfigError::Geometry(
                "kicking robot start may lie off the field",
            ));
        }
        Ok(())
    }

    /// The per-step reward of Eq. 2 (or the authors') for a true observation.
    pub fn step_reward(&self, o: &Observation) -> f64 {
        match self.reward {
            KickReward::Eq2 => {
                -(o.rho / self.rho_max
                    + o.phi.abs() / self.phi_max
                    + o.gamma.abs() / self.gamma_max)
            }
            KickReward::Authors => {
                let [sr, sg, sp] = self.authors_scale;
                -(o.rho.min(sr) / sr + o.gamma.abs().min(sg) / sg + o.phi.abs().min(sp) / sp)
            }
        }
    }

    /// The reward of a period that does not score: the step reward of `o`, plus under the
    /// authors' reward the shoot bonus of the ball at `ball`.
    pub fn period_reward(&self, o: &Observation, ball: &Point2<f64>, field: &FieldParams) -> f64 {
        match self.reward {
            KickReward::Eq2 => self.step_reward(o),
            KickReward::Authors => self.step_reward(o) + self.shoot_bonus(ball, field),
        }
    }

    /// The authors' shoot bonus of a ball at `ball`: inside the zone `0 < d < shoot_zone` in
    /// front of the goal line (d the distance to it) and strictly inside the cone from the
    /// ball's start to the posts, `shoot_gain ((1 + |d - zone| / zone)^2 - 1) + shoot_centre
    /// exp(-|y| / shoot_centre_scale)` (at most 34 at the goal's centre); else 0.
    pub fn shoot_bonus(&self, ball: &Point2<f64>, field: &FieldParams) -> f64 {
        let d = field.length / 2.0 - ball.x;
        let half = self.shoot_posts * (1.0 - d / self.ball_to_goal);
        if !(d > 0.0 && d < self.shoot_zone && ball.y.abs() < half) {
            return 0.0;
        }
        let depth = 1.0 + (d - self.shoot_zone).abs() / self.shoot_zone;
        self.shoot_gain * (depth * depth - 1.0)
            + self.shoot_centre * (-ball.y.abs() / self.shoot_centre_scale).exp()
    }

    /// The authors' goal bonus for a ball scoring at `y`.
    fn goal_bonus(&self, y: f64) -> f64 {
        self.goal_bonus * (-y.abs() / self.goal_bonus_scale).exp()
    }

    /// Whether an episode that ended by `end` bootstraps (the plant's `truncated`).
    pub fn truncates(&self, end: EndCause) -> bool {
        match self.end_signal {
            EndSignal::Semantic => end == EndCause::Timeout,
            EndSignal::Bootstrap => true,
        }
    }

    /// The reward of the step that ends with the pushed ball at `ball.pos` (goal line
    /// crossing, rest point, or where it left the field under [`KickEnds::Eq2`]); `last`:
    /// the true observation at the end. Public so that the bridge judges a real robot's
    /// kick by this same code (`naodrl robot --task-reward`).
    pub fn push_reward(&self, ball: &KickedBall, field: &FieldParams, last: &Observation) -> f64 {
        let goal = ball.end == EndCause::Goal;
        match self.reward {
            KickReward::Eq2 => {
                let psi_error = if goal {
                    0.0
                } else {
                    (ball.pos - field.opponent_goal()).norm()
                };
                self.k * (-psi_error / self.psi0).exp() * (-ball.alpha_error / self.alpha0).exp()
            }
            KickReward::Authors if goal => self.goal_bonus(ball.pos.y),
            KickReward::Authors => self.period_reward(last, &ball.pos, field),
        }
    }

    /// The reward and end of a period without a push, from the true observation `exact`,
    /// the ball's and the robot's places and the episode's time (s): the period reward of
    /// Eq. 2 (or the authors'), the ends of [`Self::ends`] and the timeout, less
    /// `failure_penalty` at a true terminal loss of the ball. The plant's step and the
    /// bridge's judge of a real robot both call it.
    pub fn step_outcome(
        &self,
        exact: &Observation,
        ball: &Point2<f64>,
        robot: &Point2<f64>,
        time: f64,
        field: &FieldParams,
    ) -> (f64, Option<EndCause>) {
        let r = self.period_reward(exact, ball, field);
        let angles = self.ends == KickEnds::Eq2;
        let end = if self.robot_out(robot, field) {
            Some(EndCause::RobotOut)
        } else if angles && exact.gamma.abs() > self.end_gamma {
            Some(EndCause::GammaLimit)
        } else if angles && exact.phi.abs() > self.end_phi {
            Some(EndCause::PhiLimit)
        } else if time >= self.soccer.max_time - 1e-9 {
            Some(EndCause::Timeout)
        } else {
            None
        };
        match end {
            Some(e) if !self.truncates(e) && e != EndCause::Timeout => {
                (r - self.failure_penalty, end)
            }
            _ => (r, end),
        }
    }

    /// Whether the robot at `robot` has left the field, as [`Self::ends`] tests it.
    fn robot_out(&self, robot: &Point2<f64>, field: &FieldParams) -> bool {
        match self.ends {
            KickEnds::Eq2 => !field.contains(robot),
            KickEnds::Authors => robot.x.abs() > field.length / 2.0 || robot.y > field.width / 2.0,
        }
    }
}

/// Where a pushed ball ended up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KickedBall {
    /// Goal, Wide or Stopped.
    pub end: EndCause,
    /// Where it scored, left the field, or stopped.
    pub pos: Point2<f64>,
    /// |push heading - heading kick point->target| in deg.
    pub alpha_error: f64,
}

/// A push whose ball is rolling under [`RollOut::PerPeriod`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Roll {
    /// |push heading - heading kick point->target| in deg (Eq. 2's alpha error).
    pub alpha_error: f64,
}

/// A running kicking episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Kicking {
    pub world: SoccerWorld,
    /// The ball rolling after a push, under [`RollOut::PerPeriod`].
    pub roll: Option<Roll>,
}

impl Kicking {
    /// A fresh episode: the ball `ball_to_goal` in front of the goal, the robot at a distance
    /// uniform over the annulus `start_rho`, |phi| uniform in [start_phi_min, start_phi]
    /// with either sign, gamma uniform in +-start_gamma (equivalent to the authors' drawing
    /// until the bounds hold).
    pub fn reset<R: Rng>(p: &KickingParams, field: &FieldParams, rng: &mut R) -> Self {
        Self::at(Self::start_pose(p, field, rng), p, field)
    }

    /// The robot's start pose of a fresh episode (see [`Self::reset`]).
    pub fn start_pose<R: Rng>(
        p: &KickingParams,
        field: &FieldParams,
        rng: &mut R,
    ) -> nalgebra::Isometry2<f64> {
        let target = field.opponent_goal();
        let ball = Point2::new(target.x - p.ball_to_goal, 0.0);
        let [r0, r1] = p.start_rho;
        let rho = uniform(rng, r0 * r0, r1 * r1).sqrt();
        let mut phi = uniform(rng, -p.start_phi, p.start_phi);
        if p.start_phi_min > 0.0 {
            let lo = p.start_phi_min;
            phi = phi.signum() * (lo + phi.abs() / p.start_phi * (p.start_phi - lo));
        }
        let gamma = uniform(rng, -p.start_gamma, p.start_gamma);
        pose_for(&ball, &target, rho, gamma, phi)
    }

    /// An episode with the robot at `pose` (field frame) and the ball at its start.
    pub fn at(pose: nalgebra::Isometry2<f64>, p: &KickingParams, field: &FieldParams) -> Self {
        let target = field.opponent_goal();
        let ball = Point2::new(target.x - p.ball_to_goal, 0.0);
        Self {
            world: SoccerWorld::new(pose, ball, target),
            roll: None,
        }
    }

    pub fn step<R: Rng>(
        &mut self,
        action: [f64; 3],
        p: &KickingParams,
        m: Models<'_>,
        field: &FieldParams,
        rng: &mut R,
    ) -> TaskStep {
        if let Some(roll) = self.roll {
            // The push's own period learns; the periods of the roll after it do not.
            let mut s = roll::period(self, roll, p, m, field, rng);
            s.rolling = s.end.is_none();
            return s;
        }
        let w = &mut self.world;
        if let Some(pushed) = w.advance(action, m, Contact::Kick, rng) {
            let kick = w.ball.pos;
            let alpha_error = wrap_deg(pushed.heading - heading_deg(&(w.target - kick))).abs();
            let (end, pos) = match p.roll_out {
                RollOut::Instant => roll::instantly(w, p, field),
                RollOut::RealTime => roll::in_real_time(w, p, m, field, rng),
                RollOut::PerPeriod => {
                    // The push's period is an ordinary step; the roll follows, a step a period.
                    self.roll = Some(Roll { alpha_error });
                    return self.ordinary_end(p, m, field, rng);
                }
            };
            let ball = KickedBall {
                end,
                pos,
                alpha_error,
            };
            return kicked_end(w, &ball, p, m, field, rng);
        }
        self.ordinary_end(p, m, field, rng)
    }

    /// The output of a period in which the ball was not scored nor stopped: the period's
    /// reward and the ends that do not depend on the ball (robot out, angle limits, timeout).
    fn ordinary_end<R: Rng>(
        &mut self,
        p: &KickingParams,
        m: Models<'_>,
        field: &FieldParams,
        rng: &mut R,
    ) -> TaskStep {
        let w = &self.world;
        let exact = w.exact();
        let (r, end) = p.step_outcome(&exact, &w.ball.pos, &w.robot(), w.time, field);
        let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
        s.end = end;
        if let Some(end) = end {
            s.truncated = p.truncates(end);
        }
        s
    }
}

/// The step that ends an episode with the pushed ball at `ball`: the push's reward, the
/// perceived observation, and whether the end bootstraps. Every roll-out ends through it.
fn kicked_end<R: Rng>(
    w: &SoccerWorld,
    ball: &KickedBall,
    p: &KickingParams,
    m: Models<'_>,
    field: &FieldParams,
    rng: &mut R,
) -> TaskStep {
    let r = p.push_reward(ball, field, &w.exact());
    let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
    s.end = Some(ball.end);
    s.truncated = p.truncates(ball.end);
    s
}
