//! Ball dribbling (paper section 4.2): walk the ball to a target while keeping it controlled.

use nalgebra::Point2;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::field::FieldParams;
use crate::metrics::EndCause;
use crate::observe::{pose_for, Observation};
use crate::params::SoccerParams;
use crate::soccer::{uniform, Contact, Models, SoccerWorld};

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
    /// Losing the ball for good (ball or robot off the field) gives every agent
    /// `-1 / (1 - failure_discount)`, the return of the fault state for ever. Ours: with the
    /// plain -1 a learner ends its run of -1s by walking off the field, and learns to. 0.99,
    /// the learners' discount; 0 gives the plain Eq. 6 rewards.
    pub failure_discount: f64,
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
            failure_discount: 0.99,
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
        check_range(
            "dribbling.failure_discount",
            self.failure_discount,
            0.0,
            0.9999,
        )?;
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

    /// The fault state of the paper: rho > rho_th or |gamma| > gamma_th or |phi| > phi_th.
    pub fn fault(&self, o: &Observation) -> bool {
        o.rho > self.rho_th || o.gamma.abs() > self.gamma_th || o.phi.abs() > self.phi_th
    }

    /// Eq. 6 for a true observation and the commanded forward speed `vx` (mm/s):
    /// `[r_x, r_y, r_theta]`. r_x is 1 when the ball is controlled and vx > vx,max'; the
    /// printed Eq. 6 has "vx < vx,max'", which contradicts the text ("reinforces walking
    /// forward at maximum speed"), so we follow the text.
    pub fn rewards(&self, o: &Observation, vx: f64) -> [f64; 3] {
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
        let phi = uniform(rng, -p.start_phi, p.start_phi);
        let gamma = uniform(rng, -p.start_gamma, p.start_gamma);
        Self {
            world: SoccerWorld::new(
                pose_for(&ball, &target, p.start_rho, gamma, phi),
                ball,
                target,
            ),
        }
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
        s.end = if w.ball.pos.x >= w.target.x {
            Some(EndCause::TargetReached)
        } else if !field.contains(&w.ball.pos) {
            Some(EndCause::BallOut)
        } else if !field.contains(&w.robot()) {
            Some(EndCause::RobotOut)
        } else if w.time >= p.soccer.max_time - 1e-9 {
            Some(EndCause::Timeout)
        } else {
            None
        };
        if matches!(s.end, Some(EndCause::BallOut | EndCause::RobotOut)) {
            s.rewards = [-1.0 / (1.0 - p.failure_discount); 3];
        }
        s
    }
}
