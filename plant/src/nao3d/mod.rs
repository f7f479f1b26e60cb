//! `nao-3d`: a NAO with a walking engine, the SPL ball on a rigid-body engine, and a head
//! camera. The soccer tasks run on it when [`crate::PlantConfig::nao3d`] is set (the
//! `nao-3d` model), with the same commands, observations, rewards and ends as the 2D models.
//!
//! One control period is a pipeline over the [`Body3d`], at [`Nao3dParams::physics_rate`]:
//! the walking engine ([`gait::Gait`], a 3D-LIPM walk) moves the CoM and the feet; rapier3d
//! ([`physics`]) steps the ball against the carpet, the feet and the shins, with the carpet's
//! rolling resistance after each step; the head turns towards the robot's ball model and each
//! camera frame corrects it ([`camera`]). The learners observe the ball model, not the ball.

mod ball;
mod camera;
mod physics;

use gait::{Gait, GaitParams, Side};
use nalgebra::{Isometry2, Isometry3, Point2, Point3, Vector2};
use rand::Rng;
use serde::{Deserialize, Serialize};

pub use ball::{Ball3d, BallParams};
pub use camera::{pitch_range, BallModel, CameraParams, Head};
pub use physics::{Part, Touch};

use crate::config::{check_range, check_ranges, ConfigError};

/// The robot's parts that touch the ball, beyond what the gait knows of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyParams {
    /// The foot's collision box `[length, width, height]` in mm, on the sole: SimRobot's NAO
    /// V6 model, 150 x 75 x 30 (the sole is about 150 x 89, B-Human's foot polygon).
    pub foot_size: [f64; 3],
    /// The shin's collision radius in mm, a capsule from ankle to knee: SimRobot's tibia
    /// boxes are 70 x 70.
    pub shin_radius: f64,
    /// Foot-ball friction coefficient: 0.5 (plastic on foam; unmeasured, and it acts only on
    /// glancing touches).
    pub foot_friction: f64,
    /// Foot-ball restitution, the push's calibration: an effective coefficient, not the
    /// foam's. A rigid foot carried along the gait's swing path leaves out what makes a real
    /// walk push hard (the toe's speed from the ankle's pitch, the leg following through):
    /// perfectly elastic (1), walking straight into the ball at 120 mm/s gives it 0.55 m/s
    /// on average. 3.3 gives the authors' measured push law its 1.44 m/s at 120 mm/s
    /// (`plant/tests/nao3d.rs` holds it there), which is what their simulator's pushes did.
    pub foot_restitution: f64,
}

impl Default for BodyParams {
    fn default() -> Self {
        Self {
            foot_size: [150.0, 75.0, 30.0],
            shin_radius: 35.0,
            foot_friction: 0.5,
            foot_restitution: 3.3,
        }
    }
}

impl BodyParams {
    fn validate(&self) -> Result<(), ConfigError> {
        for s in self.foot_size {
            check_range("nao3d.body.foot_size", s, 1.0, 1000.0)?;
        }
        check_ranges(&[
            ("nao3d.body.shin_radius", self.shin_radius, 1.0, 200.0),
            ("nao3d.body.foot_friction", self.foot_friction, 0.0, 2.0),
            (
                "nao3d.body.foot_restitution",
                self.foot_restitution,
                0.0,
                4.0,
            ),
        ])
    }
}

/// Everything `nao-3d` adds to the plant's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nao3dParams {
    /// The walking engine.
    pub gait: GaitParams,
    /// Feet and shins.
    pub body: BodyParams,
    /// The ball and the carpet.
    pub ball: BallParams,
    /// Head, cameras and the ball model.
    pub camera: CameraParams,
    /// Physics steps per second. 240: the ball moves at most 6 mm a step at 1.4 m/s, and the
    /// 30 Hz camera falls on every eighth step. A control period must hold a whole number.
    pub physics_rate: f64,
}

impl Default for Nao3dParams {
    /// NAO's, the SPL's and SimRobot's constants.
    fn default() -> Self {
        Self {
            gait: GaitParams::default(),
            body: BodyParams::default(),
            ball: BallParams::default(),
            camera: CameraParams::default(),
            physics_rate: 240.0,
        }
    }
}

impl Nao3dParams {
    /// Checks every parameter, and that a control period of `period` s holds a whole number
    /// of physics steps.
    pub(crate) fn validate(&self, period: f64) -> Result<(), ConfigError> {
        self.gait
            .validate()
            .map_err(|e| ConfigError::Gait(e.to_string()))?;
        self.body.validate()?;
        self.ball.validate()?;
        self.camera.validate()?;
        check_range("nao3d.physics_rate", self.physics_rate, 10.0, 10_000.0)?;
        let n = period * self.physics_rate;
        if (n - n.round()).abs() > 1e-6 {
            return Err(ConfigError::Geometry(
                "nao3d.physics_rate times walk.period must be a whole number of steps",
            ));
        }
        Ok(())
    }

    /// Physics steps per control period of `period` s.
    pub(crate) fn steps(&self, period: f64) -> u32 {
        (period * self.physics_rate).round() as u32
    }
}

/// One physics step of the world, for pictures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame3d {
    /// Time in the period's episode, s.
    pub time: f64,
    /// Body pose on the carpet.
    pub pose: Isometry2<f64>,
    /// Left and right sole poses.
    pub feet: [Isometry3<f64>; 2],
    /// Ball centre.
    pub ball: Point3<f64>,
    /// Head joints.
    pub head: Head,
    /// The robot's ball estimate, and whether the last frame saw the ball.
    pub estimate: Point2<f64>,
    /// The last camera frame saw the ball.
    pub seen: bool,
}

/// The robot and the ball of `nao-3d`: the whole world, `Copy` and serializable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Body3d {
    /// The walking engine's state.
    pub gait: Gait,
    /// The ball.
    pub ball: Ball3d,
    /// The head's joints.
    pub head: Head,
    /// The robot's ball model.
    pub model: BallModel,
}

/// A part of the robot whose bounding sphere comes closer than this (mm) to the ball makes
/// the step run the physics engine. Checked every step, in which a foot moves at most a few
/// mm and the ball 6 mm at 1.4 m/s.
const NEAR: f64 = 20.0;

impl Body3d {
    /// The robot standing at `pose`, the ball at rest at `ball`, the ball model on it.
    pub fn new(pose: Isometry2<f64>, ball: Point2<f64>, p: &Nao3dParams) -> Self {
        Self {
            gait: Gait::standing(pose, &p.gait),
            ball: Ball3d::at_rest(ball.x, ball.y, &p.ball),
            head: Head::default(),
            model: BallModel::knowing(ball),
        }
    }

    /// The torso frame, where the head and the ball model hang from.
    pub fn torso(&self) -> Isometry3<f64> {
        self.gait.torso()
    }

    /// Whether the physics engine must run this step: the ball is off the carpet, or a part
    /// of the robot comes within [`NEAR`] of touching it. Otherwise the ball rolls freely,
    /// which the closed form gives exactly as the engine would.
    fn needs_contact(&self, parts: &[physics::PartPose; 4], p: &Nao3dParams) -> bool {
        !self.ball.on_carpet(&p.ball)
            || parts.iter().any(|part| {
                let gap = (part.pose.translation.vector - self.ball.pos.coords).norm()
                    - part.bound
                    - p.ball.radius;
                gap < NEAR
            })
    }

    /// One control period of `period` s tracking the walk `target` `[vx mm/s, vy mm/s,
    /// vtheta deg/s]` (finite, already clamped to the task's range). Returns the first touch
    /// of the ball in the period. `frames` collects every physics step, for pictures; `time`
    /// is the episode time at the period's start.
    ///
    /// The rapier world is built when a part comes near the ball and dropped when none is, so
    /// it never outlives a period: the serialized state is the whole world.
    pub fn period<R: Rng>(
        &mut self,
        target: [f64; 3],
        period: f64,
        p: &Nao3dParams,
        rng: &mut R,
        mut frames: Option<&mut Vec<Frame3d>>,
        time: f64,
    ) -> Option<Touch> {
        self.gait
            .set_target([target[0], target[1], target[2].to_radians()]);
        let n = p.steps(period);
        let dt = 1.0 / p.physics_rate;
        let mut scene: Option<physics::Scene> = None;
        let mut parts = physics::parts_of(&self.gait.frame(), &p.body);
        let mut first = None;
        for k in 0..n {
            let before = parts;
            self.gait.advance(dt, &p.gait);
            let body = self.gait.frame();
            parts = physics::parts_of(&body, &p.body);
            if self.needs_contact(&parts, p) {
                let s = scene.get_or_insert_with(|| {
                    physics::Scene::new(&self.ball, &before, &p.ball, &p.body, dt)
                });
                first = first.or(s.step(&parts));
                self.ball = s.ball();
                if self.ball.on_carpet(&p.ball) {
                    self.ball.resist(dt, &p.ball);
                    s.set_ball_velocity(&self.ball);
                }
            } else {
                scene = None;
                self.ball.roll_freely(dt, &p.ball);
            }
            self.model.advance(
                &mut self.head,
                &body.torso,
                &self.ball.pos,
                p.ball.radius,
                p.ball.roll_decel,
                dt,
                &p.camera,
                rng,
            );
            if let Some(f) = frames.as_deref_mut() {
                f.push(self.frame(time + f64::from(k + 1) * dt));
            }
        }
        first
    }

    /// The world now, as a picture's frame.
    pub fn frame(&self, time: f64) -> Frame3d {
        Frame3d {
            time,
            pose: self.gait.pose(),
            feet: [self.gait.foot(Side::Left), self.gait.foot(Side::Right)],
            ball: self.ball.pos,
            head: self.head,
            estimate: self.model.pos,
            seen: self.model.seen,
        }
    }

    /// The ball on the carpet, mm.
    pub fn ball_xy(&self) -> Point2<f64> {
        self.ball.pos.xy()
    }

    /// The ball's velocity on the carpet, mm/s.
    pub fn ball_velocity_xy(&self) -> Vector2<f64> {
        self.ball.vel.xy()
    }
}
