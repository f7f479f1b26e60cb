//! Inwalk kicking (paper section 4.1): walk to the ball and push it into the goal.

use nalgebra::Point2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::field::{heading_deg, wrap_deg, FieldParams};
use crate::metrics::EndCause;
use crate::observe::{pose_for, Observation};
use crate::params::{PushReference, SoccerParams, SpeedNoise};
use crate::soccer::{uniform, Contact, Models, SoccerWorld};

/// Which reward the kicking task gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KickReward {
    /// The paper's Eq. 2.
    #[default]
    Eq2,
    /// The authors' code: per step -(rho/800 + |gamma|/70 + |phi|/90) on observations clipped
    /// to [0, 800] mm, +-70 deg and +-90 deg (so at most 3); a goal gives
    /// `goal_bonus exp(-|y|/goal_bonus_scale)`, y where the ball crosses the line; a ball
    /// that stops short earns the step reward plus a bonus only within `miss_zone` of the goal
    /// line and inside the cone from the kick point to the posts (notes, "Reward").
    #[serde(alias = "shaping")]
    Authors,
}

/// Which tests end a kicking episode (besides a goal, the pushed ball and the timeout).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KickEnds {
    /// |gamma| > `end_gamma`, |phi| > `end_phi`, the robot off the field on any side, and a
    /// ball leaving the field ends at once (wide).
    #[default]
    Eq2,
    /// The authors' code: their angle tests run on clipped values and never fire; the robot
    /// is out past either goal line or past one touch line (+y) only; a ball that leaves the
    /// field wide rolls on until it stops (notes, "Ends").
    Authors,
}

/// Which episode ends bootstrap the learners' last update (the plant's `truncated` output).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndSignal {
    /// The timeout is a truncation; every other end is a true terminal state.
    #[default]
    Semantic,
    /// Every end is a truncation: the authors' code never drops the bootstrap, not at a goal,
    /// not at the field's edge, not at the timeout (notes, "After a push").
    Bootstrap,
}

/// What happens between the push and the end of the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RollOut {
    /// The robot stops and the ball's path is solved in closed form within the push's step.
    #[default]
    Instant,
    /// The authors' code: the ball rolls for real, period by period, while the robot is
    /// commanded to zero and slows at its rate limit; the learners see only the end, in the
    /// same step (nothing is learned during the roll; the episode clock includes it). Their
    /// ball is explicit Euler per control period: the position advances with the old speed,
    /// then the speed drops by Fr Ts (notes, "Ball"), so a straight 1440 mm/s push rolls
    /// 1530 mm in 10 periods, not v^2 / 2 Fr = 1382 mm, and reaches the goal line from 1.5 m.
    RealTime,
}

/// The two readings of the kicking task, as presets of [`KickingParams`] and the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KickModel {
    /// The paper's Eq. 2 with a push measured against the current bearing: the physically
    /// sounder reading.
    #[default]
    Eq2,
    /// The authors' 2D simulator as it really behaves (the notes' last section): what the
    /// paper's Table 3 was measured on.
    #[serde(rename = "authors-2d")]
    Authors2d,
}

impl KickModel {
    /// Its name in scenario files and the FMU's `model` parameter.
    pub fn name(self) -> &'static str {
        match self {
            Self::Eq2 => "eq2",
            Self::Authors2d => "authors-2d",
        }
    }

    /// The model of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::Eq2, Self::Authors2d]
            .into_iter()
            .find(|m| m.name() == name)
    }

    /// Its kicking parameters.
    pub fn params(self) -> KickingParams {
        match self {
            Self::Eq2 => KickingParams::default(),
            Self::Authors2d => KickingParams {
                soccer: SoccerParams {
                    push_reference: PushReference::BallDirection,
                    speed_noise: SpeedNoise::Scaled,
                    ..SoccerParams::default()
                },
                start_phi_min: 20.0,
                ends: KickEnds::Authors,
                end_signal: EndSignal::Bootstrap,
                roll_out: RollOut::RealTime,
                reward: KickReward::Authors,
                failure_penalty: 0.0,
                ..KickingParams::default()
            },
        }
    }

    /// Its walk substeps per control period. The authors' contact is a point test per
    /// integration step; the HQ source's goal rate on this model falls as the test gets finer
    /// and settles at the paper's "around 20 %" (seed 1, 1000 episodes: 4 substeps 30 %,
    /// 8: 23 %, 16: 21 %, 40: 19 %), so the authors' reading resolves contact to 1.5 mm at
    /// 120 mm/s. `eq2` keeps the walk's 4.
    pub fn substeps(self) -> u32 {
        match self {
            Self::Eq2 => crate::WalkParams::default().substeps,
            Self::Authors2d => 16,
        }
    }

    /// Its goal half-width in mm: the goal mouth (750), or the authors' goal test at
    /// |y| < 1500, the goal's width used as a half-width (notes, "Goal").
    pub fn goal_half_width(self) -> f64 {
        match self {
            Self::Eq2 => 750.0,
            Self::Authors2d => 1500.0,
        }
    }
}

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
    /// Authors' reward: the largest bonus of a ball that stops short. Notes: about 34; ours
    /// falls linearly to 0 over `miss_zone`.
    pub miss_bonus: f64,
    /// Authors' reward: the near-miss zone's depth in front of the goal line, mm. Notes: 500.
    pub miss_zone: f64,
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
            miss_bonus: 34.0,
            miss_zone: 500.0,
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
        check_range("kicking.miss_bonus", self.miss_bonus, -1e6, 1e6)?;
        check_range("kicking.miss_zone", self.miss_zone, 1e-6, 1e6)?;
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

    /// Whether an episode that ended by `end` bootstraps (the plant's `truncated`).
    pub fn truncates(&self, end: EndCause) -> bool {
        match self.end_signal {
            EndSignal::Semantic => end == EndCause::Timeout,
            EndSignal::Bootstrap => true,
        }
    }

    /// The reward of the step that ends with the pushed ball at `end` (goal line crossing,
    /// rest point, or where it left the field under [`KickEnds::Eq2`]). `alpha_error`:
    /// |heading of the kicked ball - heading kick point->target| in deg; `kick`: where the
    /// ball was pushed from; `last`: the true observation at the end. Public so that the
    /// bridge judges a real robot's kick by this same code (`naodrl robot --task-reward`).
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
            KickReward::Authors if goal => {
                self.goal_bonus * (-ball.pos.y.abs() / self.goal_bonus_scale).exp()
            }
            KickReward::Authors => self.step_reward(last) + self.miss_bonus(ball, field),
        }
    }

    /// The authors' near-miss bonus: `miss_bonus` at the goal line, falling linearly to 0
    /// `miss_zone` mm in front of it, for a ball at rest inside the cone from the kick point
    /// to the posts.
    fn miss_bonus(&self, ball: &KickedBall, field: &FieldParams) -> f64 {
        let line = field.length / 2.0;
        let depth = line - ball.pos.x;
        if !(0.0..=self.miss_zone).contains(&depth) || ball.kick.x >= line {
            return 0.0;
        }
        // Half-width of the cone at the ball's x, growing linearly from 0 at the kick point.
        let half = field.goal_half_width * (ball.pos.x - ball.kick.x) / (line - ball.kick.x);
        let centre = ball.kick.y * depth / (line - ball.kick.x);
        if (ball.pos.y - centre).abs() <= half {
            self.miss_bonus * (1.0 - depth / self.miss_zone)
        } else {
            0.0
        }
    }

    /// The reward and end of a period without a push, from the true observation `exact`,
    /// the robot's place and the episode's time (s): the step reward of Eq. 2 (or the
    /// authors'), the ends of [`Self::ends`] and the timeout, less `failure_penalty` at a
    /// true terminal loss of the ball. The plant's step and the bridge's judge of a real
    /// robot both call it.
    pub fn step_outcome(
        &self,
        exact: &Observation,
        robot: &Point2<f64>,
        time: f64,
        field: &FieldParams,
    ) -> (f64, Option<EndCause>) {
        let r = self.step_reward(exact);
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
    /// Where it crossed the goal line, left the field, or stopped.
    pub pos: Point2<f64>,
    /// Where it was pushed from.
    pub kick: Point2<f64>,
    /// |push heading - heading kick point->target| in deg.
    pub alpha_error: f64,
}

/// A running kicking episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Kicking {
    pub world: SoccerWorld,
}

impl Kicking {
    /// A fresh episode: the ball `ball_to_goal` in front of the goal, the robot at a distance
    /// uniform over the annulus `start_rho`, |phi| uniform in [start_phi_min, start_phi]
    /// with either sign, gamma uniform in +-start_gamma (equivalent to the authors' drawing
    /// until the bounds hold).
    pub fn reset<R: Rng>(p: &KickingParams, field: &FieldParams, rng: &mut R) -> Self {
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
        Self {
            world: SoccerWorld::new(pose_for(&ball, &target, rho, gamma, phi), ball, target),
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
        let w = &mut self.world;
        if let Some(pushed) = w.advance(action, m, Contact::Kick, rng) {
            let kick = w.ball.pos;
            let alpha_error = wrap_deg(pushed.heading - heading_deg(&(w.target - kick))).abs();
            let (end, pos) = match p.roll_out {
                RollOut::Instant => roll_instantly(w, p, field),
                RollOut::RealTime => roll_in_real_time(w, p, m, field, rng),
            };
            let ball = KickedBall {
                end,
                pos,
                kick,
                alpha_error,
            };
            let r = p.push_reward(&ball, field, &w.exact());
            let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
            s.end = Some(end);
            s.truncated = p.truncates(end);
            return s;
        }
        let exact = w.exact();
        let (r, end) = p.step_outcome(&exact, &w.robot(), w.time, field);
        let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
        s.end = end;
        if let Some(end) = end {
            s.truncated = p.truncates(end);
        }
        s
    }
}

/// [`RollOut::Instant`]: the robot stops, the ball's straight path is solved in closed form.
fn roll_instantly(
    w: &mut SoccerWorld,
    p: &KickingParams,
    field: &FieldParams,
) -> (EndCause, Point2<f64>) {
    w.walk.stop();
    let path = field.ball_path(
        &w.ball.pos,
        &w.ball.direction,
        w.ball.stopping_distance(p.soccer.ball_decel),
    );
    w.ball.pos = path.end;
    w.ball.vel *= 0.0;
    let end = if path.goal {
        EndCause::Goal
    } else if path.leaves_field {
        EndCause::Wide
    } else {
        EndCause::Stopped
    };
    (end, path.end)
}

/// [`RollOut::RealTime`]: control periods with a zero command until the ball stops, crosses
/// the goal line between the posts, or (under [`KickEnds::Eq2`]) leaves the field. The ball
/// moves by explicit Euler per period (the authors'); the robot does not touch it again: it
/// slows from below 140 mm/s while the ball leaves at several times that.
fn roll_in_real_time<R: Rng>(
    w: &mut SoccerWorld,
    p: &KickingParams,
    m: Models<'_>,
    field: &FieldParams,
    rng: &mut R,
) -> (EndCause, Point2<f64>) {
    let line = field.length / 2.0;
    let period = m.walk.period;
    let dt = period / f64::from(m.walk.substeps);
    loop {
        let v = w.command_period([0.0; 3], m, rng);
        for _ in 0..m.walk.substeps {
            w.walk.substep(v, dt, m.realism);
        }
        let before = w.ball.pos;
        let speed = w.ball.speed();
        w.ball.pos += w.ball.vel * period;
        w.ball.vel = w.ball.direction * (speed - p.soccer.ball_decel * period).max(0.0);
        let after = w.ball.pos;
        if before.x < line && after.x >= line {
            // The path is straight: interpolate the crossing point exactly.
            let f = (line - before.x) / (after.x - before.x);
            let y = before.y + f * (after.y - before.y);
            if y.abs() < field.goal_half_width {
                let at = Point2::new(line, y);
                w.ball.pos = at;
                w.ball.vel *= 0.0;
                return (EndCause::Goal, at);
            }
        }
        let on_field = field.contains(&after);
        if p.ends == KickEnds::Eq2 && !on_field {
            w.ball.vel *= 0.0;
            return (EndCause::Wide, after);
        }
        if w.ball.speed() == 0.0 {
            let end = if on_field {
                EndCause::Stopped
            } else {
                EndCause::Wide
            };
            return (end, after);
        }
    }
}
