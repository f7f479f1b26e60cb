//! Ball dribbling (paper section 4.2): walk the ball to a target while keeping it controlled.

use nalgebra::Point2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::EndSignal;
use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::field::FieldParams;
use crate::metrics::EndCause;
use crate::observe::{pose_for, Observation};
use crate::params::{PushReference, SoccerParams, SpeedNoise, WalkParams};
use crate::soccer::{uniform, Contact, Models, SoccerWorld};

/// Which reward the dribbling task gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DribbleReward {
    /// The paper's Eq. 6: +-1 per agent.
    #[default]
    Eq6,
    /// The authors' 2D code: graded continuous rewards in [-1, 1] with the same thresholds
    /// (notes: "graded continuous rewards with thresholds [250, 15, 15]"). Ours: r_x =
    /// clip(1 - rho/rho_th, -1, 1) times vx / vx,max when positive; r_y = clip(1 -
    /// |phi|/phi_th, -1, 1); r_theta = clip(1 - |gamma|/gamma_th, -1, 1).
    Graded,
}

impl DribbleReward {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [DribbleReward; 2] = [Self::Eq6, Self::Graded];
}

/// The two readings of the dribbling task, as presets of [`DribblingParams`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DribblingModel {
    /// The paper's Eq. 6 on a start arc (its numbers came from the 3D simulator).
    #[default]
    Eq6,
    /// The authors' 2D dribbling code (notes, last section): graded rewards with thresholds
    /// [250, 15, 15], a fixed start, success when the ball has travelled 5.75 m, a speed-noise
    /// clip of [1.5, 0.5, 0.3] %, every end bootstrapping.
    #[serde(rename = "authors-2d")]
    Authors2d,
    /// The paper's Eq. 6 and start arc (section 4.2.2) on `nao-3d`: a NAO with a walking
    /// engine, the ball on a rigid-body engine and a head camera.
    #[serde(rename = "nao-3d")]
    Nao3d,
}

impl DribblingModel {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [Self; 3] = [Self::Eq6, Self::Authors2d, Self::Nao3d];

    /// Whether the model runs on `nao-3d`'s body.
    pub fn is_3d(self) -> bool {
        self == Self::Nao3d
    }

    /// Its dribbling parameters.
    pub fn params(self) -> DribblingParams {
        let d = DribblingParams::default();
        match self {
            Self::Eq6 | Self::Nao3d => d,
            Self::Authors2d => DribblingParams {
                soccer: SoccerParams {
                    push_reference: PushReference::BallDirection,
                    speed_noise: SpeedNoise::Scaled,
                    ..d.soccer
                },
                speed_noise_bound: [0.15, 0.05, 0.03],
                start_phi: 0.0,
                target: [d.ball_start[0] + 5750.0, d.ball_start[1]],
                gamma_th: 15.0,
                phi_th: 15.0,
                reward: DribbleReward::Graded,
                end_signal: EndSignal::Bootstrap,
                failure_penalty: 0.0,
                ..d
            },
        }
    }
}

/// Parameters of the dribbling task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DribblingParams {
    /// Walk limits, ball and push (the notes' dribbling values: Fr 150, radius 30, NOISE 0.1).
    pub soccer: SoccerParams,
    /// Ball start in mm (field frame). Ours: (-4000, 0), near the own goal as in Fig. 4.
    pub ball_start: [f64; 2],
    /// Target in mm. Ours: (4000, 0), 8 m from the ball as the notes say, shifted to fit
    /// the 9 m field. The episode succeeds when the ball passes the line x = target x.
    pub target: [f64; 2],
    /// Robot start distance to the ball in mm. Notes: 247.5.
    pub start_rho: f64,
    /// Half-angle of the start arc around the ball in deg: phi uniform in +-this. Ours: 30
    /// (the paper's "red arc"; inside the 25 deg fault threshold takes the arc to about 25).
    pub start_phi: f64,
    /// Robot start |gamma| bound in deg (the robot faces the ball). Ours: 0.
    pub start_gamma: f64,
    /// rho_th of Eq. 6 in mm. Paper: 250.
    pub rho_th: f64,
    /// gamma_th of Eq. 6 in deg. Paper: 25 (the authors' code: 15).
    pub gamma_th: f64,
    /// phi_th of Eq. 6 in deg. Paper: 25 (the authors' code: 15).
    pub phi_th: f64,
    /// vx,max' / vx,max of Eq. 6. Paper: 0.9.
    pub vx_fraction: f64,
    /// Eq. 6 or the authors' graded rewards.
    pub reward: DribbleReward,
    /// The speed-noise clip `[x, y, theta]` of this task, replacing the walk's (with
    /// [`SpeedNoise::Scaled`] it is scaled by NOISE). Negative entries: the walk's.
    pub speed_noise_bound: [f64; 3],
    /// Which ends bootstrap: semantic (the timeout only) or every end (the authors' code).
    pub end_signal: EndSignal,
    /// Reward units subtracted from every agent's reward when the ball is lost for good
    /// (ball or robot off the field, a true terminal state). Ours: with the plain -1 a
    /// learner ends its run of -1s by walking off the field, and learns to. `eq6`: 99, so
    /// the end pays -100, the return of the fault state for ever at discount 0.99; the
    /// authors' code: 0 (its ends bootstrap).
    pub failure_penalty: f64,
}

impl Default for DribblingParams {
    fn default() -> Self {
        Self {
            soccer: SoccerParams::dribbling(),
            ball_start: [-4000.0, 0.0],
            target: [4000.0, 0.0],
            start_rho: 247.5,
            start_phi: 30.0,
            start_gamma: 0.0,
            rho_th: 250.0,
            gamma_th: 25.0,
            phi_th: 25.0,
            vx_fraction: 0.9,
            reward: DribbleReward::Eq6,
            speed_noise_bound: [-1.0; 3],
            end_signal: EndSignal::Semantic,
            failure_penalty: 99.0,
        }
    }
}

impl DribblingParams {
    pub(crate) fn validate(&self, field: &FieldParams) -> Result<(), ConfigError> {
        self.soccer.validate()?;
        for v in self.ball_start.iter().chain(&self.target) {
            check_range("dribbling.ball_start/target", *v, -1e6, 1e6)?;
        }
        check_range("dribbling.start_rho", self.start_rho, 0.0, 1e5)?;
        check_range("dribbling.start_phi", self.start_phi, 0.0, 180.0)?;
        check_range("dribbling.start_gamma", self.start_gamma, 0.0, 180.0)?;
        check_range("dribbling.rho_th", self.rho_th, 0.0, 1e5)?;
        check_range("dribbling.gamma_th", self.gamma_th, 0.0, 180.0)?;
        check_range("dribbling.phi_th", self.phi_th, 0.0, 180.0)?;
        check_range("dribbling.vx_fraction", self.vx_fraction, 0.0, 2.0)?;
        check_range("dribbling.failure_penalty", self.failure_penalty, 0.0, 1e6)?;
        for b in self.speed_noise_bound {
            check_range("dribbling.speed_noise_bound", b, -1.0, 1.0)?;
        }
        let (ball, target) = (Point2::from(self.ball_start), Point2::from(self.target));
        if !field.contains(&ball) || !field.contains(&target) || target.x <= ball.x {
            return Err(ConfigError::Geometry(
                "dribbling ball and target must be on the field, target ahead in x",
            ));
        }
        if ball.x - self.start_rho < -field.length / 2.0 {
            return Err(ConfigError::Geometry(
                "dribbling robot start lies off the field",
            ));
        }
        Ok(())
    }

    /// The walk this task runs on: `walk` with this task's speed-noise clip, if it has one.
    pub(crate) fn walk(&self, walk: &WalkParams) -> WalkParams {
        let mut w = *walk;
        for (b, own) in w.speed_noise_bound.iter_mut().zip(self.speed_noise_bound) {
            if own >= 0.0 {
                *b = own;
            }
        }
        w
    }

    /// Whether an episode that ended by `end` bootstraps (the plant's `truncated`).
    pub fn truncates(&self, end: EndCause) -> bool {
        match self.end_signal {
            EndSignal::Semantic => end == EndCause::Timeout,
            EndSignal::Bootstrap => true,
        }
    }

    /// The fault state of the paper: rho > rho_th or |gamma| > gamma_th or |phi| > phi_th.
    pub fn fault(&self, o: &Observation) -> bool {
        o.rho > self.rho_th || o.gamma.abs() > self.gamma_th || o.phi.abs() > self.phi_th
    }

    /// Eq. 6 for a true observation and the commanded forward speed `vx` (mm/s):
    /// `[r_x, r_y, r_theta]`. r_x is 1 when the ball is controlled and vx > vx,max'; the
    /// printed Eq. 6 has "vx < vx,max'", which contradicts the text ("reinforces walking
    /// forward at maximum speed"), so we follow the text.
    pub fn rewards(&self, o: &Observation, vx: f64) -> [f64; 3] {
        if self.reward == DribbleReward::Graded {
            let graded = |x: f64, th: f64| (1.0 - x / th).clamp(-1.0, 1.0);
            let near = graded(o.rho, self.rho_th);
            let rx = if near > 0.0 {
                near * (vx / self.soccer.action_max[0]).clamp(0.0, 1.0)
            } else {
                near
            };
            return [
                rx,
                graded(o.phi.abs(), self.phi_th),
                graded(o.gamma.abs(), self.gamma_th),
            ];
        }
        let pm = |b: bool| if b { 1.0 } else { -1.0 };
        let controlled =
            o.rho < self.rho_th && o.gamma.abs() < self.gamma_th && o.phi.abs() < self.phi_th;
        let rx = pm(controlled && vx > self.vx_fraction * self.soccer.action_max[0]);
        let aligned = pm(o.gamma.abs() < self.gamma_th / 3.0 && o.phi.abs() < self.phi_th / 3.0);
        [rx, aligned, aligned]
    }
}

/// A running dribbling episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Dribbling {
    pub world: SoccerWorld,
}

impl Dribbling {
    /// A fresh episode: the robot on the arc of radius start_rho behind the ball, facing it.
    pub fn reset<R: Rng>(p: &DribblingParams, rng: &mut R) -> Self {
        let (ball, target) = (Point2::from(p.ball_start), Point2::from(p.target));
        Self {
            world: SoccerWorld::new(Self::start_pose(p, rng), ball, target),
        }
    }

    /// The robot's start pose: on the arc of radius start_rho behind the ball, facing it.
    pub fn start_pose<R: Rng>(p: &DribblingParams, rng: &mut R) -> nalgebra::Isometry2<f64> {
        let (ball, target) = (Point2::from(p.ball_start), Point2::from(p.target));
        let phi = uniform(rng, -p.start_phi, p.start_phi);
        let gamma = uniform(rng, -p.start_gamma, p.start_gamma);
        pose_for(&ball, &target, p.start_rho, gamma, phi)
    }

    pub fn step<R: Rng>(
        &mut self,
        action: [f64; 3],
        p: &DribblingParams,
        m: Models<'_>,
        field: &FieldParams,
        rng: &mut R,
    ) -> TaskStep {
        let w = &mut self.world;
        w.advance(action, m, Contact::Dribble, rng);
        let exact = w.exact();
        let mut s = TaskStep::new(
            w.perceive(m, rng).to_array(),
            p.rewards(&exact, w.walk.command[0]),
        );
        s.forward_speed = w.walk.velocity[0];
        s.fault = p.fault(&exact);
        p.end_step(&mut s, &w.ball.pos, &w.robot(), &w.target, w.time, field);
        s
    }
}

impl DribblingParams {
    /// Ends the step `s` as the task's ends say (the ball past the target line, the ball or
    /// the robot off the field, the timeout), with its truncation and the failure penalty:
    /// the 2D walk and `nao-3d` end a dribble by this one rule.
    pub(crate) fn end_step(
        &self,
        s: &mut TaskStep,
        ball: &Point2<f64>,
        robot: &Point2<f64>,
        target: &Point2<f64>,
        time: f64,
        field: &FieldParams,
    ) {
        s.end = if ball.x >= target.x {
            Some(EndCause::TargetReached)
        } else if !field.contains(ball) {
            Some(EndCause::BallOut)
        } else if !field.contains(robot) {
            Some(EndCause::RobotOut)
        } else if time >= self.soccer.max_time - 1e-9 {
            Some(EndCause::Timeout)
        } else {
            None
        };
        if let Some(end) = s.end {
            s.truncated = self.truncates(end);
            if !s.truncated && matches!(end, EndCause::BallOut | EndCause::RobotOut) {
                s.rewards = s.rewards.map(|r| r - self.failure_penalty);
            }
        }
    }
}
