//! Inwalk kicking (paper section 4.1): walk to the ball and push it into the goal.

use nalgebra::Point2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::field::{heading_deg, wrap_deg, FieldParams};
use crate::metrics::EndCause;
use crate::observe::{pose_for, Observation};
use crate::params::SoccerParams;
use crate::soccer::{uniform, Contact, Models, SoccerWorld};

/// Which reward the kicking task gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KickReward {
    /// The paper's Eq. 2.
    #[default]
    Eq2,
    /// The authors' simulator: per step -(rho/800 + |gamma|/70 + |phi|/90); a goal gives
    /// `goal_bonus exp(-|y|/goal_bonus_scale)`, y where the ball crosses the line; a missed
    /// push gives `miss_bonus exp(-psi_error/psi0)` (our reading of their unstated "shaping
    /// bonus near the goal").
    Shaping,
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
    /// Robot start |gamma| bound in deg ("always facing it"). Notes: 30.
    pub start_gamma: f64,
    /// The episode ends when |gamma| exceeds this (deg). Notes: 120.
    pub end_gamma: f64,
    /// The episode ends when |phi| exceeds this (deg). Notes: 160.
    pub end_phi: f64,
    /// Eq. 2 or the authors' shaping.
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
    /// Shaping: per-step divisors `[rho mm, gamma deg, phi deg]`. Notes: [800, 70, 90].
    pub shaping_scale: [f64; 3],
    /// Shaping: goal bonus. Notes: 200.
    pub goal_bonus: f64,
    /// Shaping: goal bonus length scale in mm. Notes: 500.
    pub goal_bonus_scale: f64,
    /// Shaping: bonus of a missed push at psi_error = 0 (ours; the notes leave it open). 20.
    pub miss_bonus: f64,
    /// Losing the ball (robot out, |gamma| or |phi| past its limit) ends the episode with the
    /// step reward divided by `1 - failure_discount`: the return of staying in that state for
    /// ever. Ours: Eq. 2 says nothing of these ends, and with the plain step reward a learner
    /// gains by ending an episode early (its return stops falling), which it learns to do
    /// once a source stops guiding it. 0.99, the learners' discount; 0 gives the plain step
    /// reward.
    pub failure_discount: f64,
}

impl Default for KickingParams {
    fn default() -> Self {
        Self {
            soccer: SoccerParams::default(),
            ball_to_goal: 1500.0,
            start_rho: [950.0, 1050.0],
            start_phi: 90.0,
            start_gamma: 30.0,
            end_gamma: 120.0,
            end_phi: 160.0,
            reward: KickReward::Eq2,
            k: 200.0,
            psi0: 300.0,
            alpha0: 20.0,
            rho_max: 2000.0,
            gamma_max: 90.0,
            phi_max: 90.0,
            shaping_scale: [800.0, 70.0, 90.0],
            goal_bonus: 200.0,
            goal_bonus_scale: 500.0,
            miss_bonus: 20.0,
            failure_discount: 0.99,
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
        check_range("kicking.start_gamma", self.start_gamma, 0.0, 180.0)?;
        check_range("kicking.end_gamma", self.end_gamma, 0.0, 180.0)?;
        check_range("kicking.end_phi", self.end_phi, 0.0, 180.0)?;
        check_range("kicking.k", self.k, -1e6, 1e6)?;
        check_range("kicking.psi0", self.psi0, 1e-6, 1e6)?;
        check_range("kicking.alpha0", self.alpha0, 1e-6, 1e6)?;
        check_range("kicking.rho_max", self.rho_max, 1e-6, 1e6)?;
        check_range("kicking.gamma_max", self.gamma_max, 1e-6, 1e6)?;
        check_range("kicking.phi_max", self.phi_max, 1e-6, 1e6)?;
        for s in self.shaping_scale {
            check_range("kicking.shaping_scale", s, 1e-6, 1e6)?;
        }
        check_range("kicking.goal_bonus", self.goal_bonus, -1e6, 1e6)?;
        check_range("kicking.goal_bonus_scale", self.goal_bonus_scale, 1e-6, 1e6)?;
        check_range("kicking.miss_bonus", self.miss_bonus, -1e6, 1e6)?;
        check_range(
            "kicking.failure_discount",
            self.failure_discount,
            0.0,
            0.9999,
        )?;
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

    /// The per-step reward of Eq. 2 (or of the shaping variant) for a true observation.
    pub fn step_reward(&self, o: &Observation) -> f64 {
        match self.reward {
            KickReward::Eq2 => {
                -(o.rho / self.rho_max
                    + o.phi.abs() / self.phi_max
                    + o.gamma.abs() / self.gamma_max)
            }
            KickReward::Shaping => {
                let [sr, sg, sp] = self.shaping_scale;
                -(o.rho / sr + o.gamma.abs() / sg + o.phi.abs() / sp)
            }
        }
    }

    /// The push reward. `psi_error`: 0 for a goal, else the distance (mm) from the ball's
    /// final point (rest point, or where it left the field) to the target; `alpha_error`:
    /// |heading of the kicked ball - heading ball->target| in deg, at the push; `goal_y`: y
    /// (mm) of the ball's final point.
    pub fn push_reward(&self, goal: bool, psi_error: f64, alpha_error: f64, goal_y: f64) -> f64 {
        match self.reward {
            KickReward::Eq2 => {
                self.k * (-psi_error / self.psi0).exp() * (-alpha_error / self.alpha0).exp()
            }
            KickReward::Shaping if goal => {
                self.goal_bonus * (-goal_y.abs() / self.goal_bonus_scale).exp()
            }
            KickReward::Shaping => self.miss_bonus * (-psi_error / self.psi0).exp(),
        }
    }
}

/// A running kicking episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Kicking {
    pub world: SoccerWorld,
}

impl Kicking {
    /// A fresh episode: the ball `ball_to_goal` in front of the goal, the robot at a distance
    /// uniform over the annulus `start_rho`, phi uniform in +-start_phi, gamma uniform in
    /// +-start_gamma (equivalent to the authors' drawing until the bounds hold).
    pub fn reset<R: Rng>(p: &KickingParams, field: &FieldParams, rng: &mut R) -> Self {
        let target = field.opponent_goal();
        let ball = Point2::new(target.x - p.ball_to_goal, 0.0);
        let [r0, r1] = p.start_rho;
        let rho = uniform(rng, r0 * r0, r1 * r1).sqrt();
        let phi = uniform(rng, -p.start_phi, p.start_phi);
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
            // Roll the ball out inside this step (closed form) and score it.
            let start = w.ball.pos;
            let path = field.ball_path(
                &start,
                &crate::field::unit_deg(pushed.heading),
                w.ball.stopping_distance(p.soccer.ball_decel),
            );
            w.ball.pos = path.end;
            w.ball.vel *= 0.0;
            let psi_error = if path.goal {
                0.0
            } else {
                (path.end - w.target).norm()
            };
            let alpha_error = wrap_deg(pushed.heading - heading_deg(&(w.target - start))).abs();
            let r = p.push_reward(path.goal, psi_error, alpha_error, path.end.y);
            let end = if path.goal {
                EndCause::Goal
            } else if path.leaves_field {
                EndCause::Wide
            } else {
                EndCause::Stopped
            };
            let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
            s.end = Some(end);
            return s;
        }
        let exact = w.exact();
        let r = p.step_reward(&exact);
        let mut s = TaskStep::new(w.perceive(m, rng).to_array(), [r; 3]);
        s.end = if !field.contains(&w.robot()) {
            Some(EndCause::RobotOut)
        } else if exact.gamma.abs() > p.end_gamma {
            Some(EndCause::GammaLimit)
        } else if exact.phi.abs() > p.end_phi {
            Some(EndCause::PhiLimit)
        } else if w.time >= p.soccer.max_time - 1e-9 {
            Some(EndCause::Timeout)
        } else {
            None
        };
        if matches!(
            s.end,
            Some(EndCause::RobotOut | EndCause::GammaLimit | EndCause::PhiLimit)
        ) {
            s.rewards = [r / (1.0 - p.failure_discount); 3];
        }
        s
    }
}
