//! Parameters shared by the soccer tasks: the walk, the realism switches and the ball/push model.
//!
//! Every constant is a named field; its doc gives the unit, the typical value and its source
//! ("notes" is the repository's `docs/notes.md`: the authors' 2D simulator and the NAO facts, with their sources).

use serde::{Deserialize, Serialize};

use crate::config::{check_range, check_ranges, ConfigError};

/// The walk integrator: control period, substeps and the authors' speed noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkParams {
    /// Control period Ts in s (one plant step). Notes: 0.2 s in the authors' simulator.
    pub period: f64,
    /// Integration substeps per period. The authors used 1 (Euler); 4 gives 0.05 s substeps,
    /// which also divide the 0.25 s walk step of [`RealismParams::hold_walk_step`].
    pub substeps: u32,
    /// Standard deviation of the multiplicative speed noise draw `1 + sigma N(0, 1)`
    /// (dimensionless). Notes: 0.3. Set 0 for a noise-free walk.
    pub speed_noise_sigma: f64,
    /// Clip of the speed factor per axis `[x, y, theta]`: the factor stays in `1 +- bound`.
    /// Notes: `[0.15, 0.15, 0.03]`, written "1 +- NOISE [0.15, 0.15, 0.03]". We read the
    /// bound as absolute (not scaled by NOISE = 0.01): only then do the authors' kicking
    /// sources score (HQ about 20 %, as in the paper); see the README.
    pub speed_noise_bound: [f64; 3],
}

impl Default for WalkParams {
    fn default() -> Self {
        Self {
            period: 0.2,
            substeps: 4,
            speed_noise_sigma: 0.3,
            speed_noise_bound: [0.15, 0.15, 0.03],
        }
    }
}

impl WalkParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        check_range("walk.period", self.period, 1e-4, 10.0)?;
        check_range("walk.substeps", f64::from(self.substeps), 1.0, 1000.0)?;
        check_range("walk.speed_noise_sigma", self.speed_noise_sigma, 0.0, 10.0)?;
        for b in self.speed_noise_bound {
            check_range("walk.speed_noise_bound", b, 0.0, 1.0)?;
        }
        Ok(())
    }
}

/// Realism switches beyond the authors' 2D simulator; all off by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealismParams {
    /// Hold the walk velocity for a whole walk step, changing it only at step boundaries.
    /// Notes: a NAO walk step takes 0.25 s and the speed change is limited per step.
    pub hold_walk_step: bool,
    /// Walk step duration in s (used when `hold_walk_step`). Notes: 0.25 s (B-Human).
    pub walk_step: f64,
    /// Odometry scale per axis `[x, y, theta]`: the executed velocity is the commanded one times
    /// this factor (a systematic gait error). 1 = off; a real NAO is typically 0.9..1.1 off.
    pub odometry_scale: [f64; 3],
    /// B-Human's perception noise on the ball: Gaussian bearing and distance errors, added on
    /// top of the authors' multiplicative perception noise.
    pub bhuman_perception: bool,
    /// Ball bearing sigma in deg. Notes: about 3.4 deg while walking (B-Human).
    pub bearing_sigma: f64,
    /// Ball distance sigma in mm at [`Self::near_distance`]. Notes: about 10 mm at 0.3 m.
    pub distance_sigma_near: f64,
    /// Ball distance sigma in mm at [`Self::far_distance`]. Notes: about 50 mm at 1 m.
    pub distance_sigma_far: f64,
    /// Distance in mm where `distance_sigma_near` holds. Notes: 300 mm.
    pub near_distance: f64,
    /// Distance in mm where `distance_sigma_far` holds. Notes: 1000 mm; the sigma is linear in
    /// the distance between and beyond the two points, and never below `distance_sigma_near`.
    pub far_distance: f64,
    /// One control period of latency: the action of step k is executed at step k + 1.
    pub latency: bool,
}

impl Default for RealismParams {
    fn default() -> Self {
        Self {
            hold_walk_step: false,
            walk_step: 0.25,
            odometry_scale: [1.0; 3],
            bhuman_perception: false,
            bearing_sigma: 3.4,
            distance_sigma_near: 10.0,
            distance_sigma_far: 50.0,
            near_distance: 300.0,
            far_distance: 1000.0,
            latency: false,
        }
    }
}

impl RealismParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        check_range("realism.walk_step", self.walk_step, 1e-3, 10.0)?;
        for s in self.odometry_scale {
            check_range("realism.odometry_scale", s, 0.0, 2.0)?;
        }
        check_range("realism.bearing_sigma", self.bearing_sigma, 0.0, 90.0)?;
        check_range(
            "realism.distance_sigma_near",
            self.distance_sigma_near,
            0.0,
            1e4,
        )?;
        check_range(
            "realism.distance_sigma_far",
            self.distance_sigma_far,
            0.0,
            1e4,
        )?;
        check_range("realism.near_distance", self.near_distance, 0.0, 1e5)?;
        check_range(
            "realism.far_distance",
            self.far_distance,
            self.near_distance + 1.0,
            1e5,
        )?;
        Ok(())
    }

    /// Distance sigma in mm at a true distance `d` in mm (linear through the two points).
    pub fn distance_sigma(&self, d: f64) -> f64 {
        let slope = (self.distance_sigma_far - self.distance_sigma_near)
            / (self.far_distance - self.near_distance);
        (self.distance_sigma_near + slope * (d - self.near_distance)).max(self.distance_sigma_near)
    }
}

/// The range of the walk command `[vx mm/s, vy mm/s, vtheta deg/s]` of a soccer task: the one
/// definition of the walk's limits. The plant's walk clamps its command into it, the
/// learners' action sets span it (`drl::presets`), and the robot bridge clamps to the
/// range of the policy's action sets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkRange {
    /// Smallest command per component.
    pub min: [f64; 3],
    /// Largest command per component.
    pub max: [f64; 3],
}

impl WalkRange {
    /// In-walk kicking (the notes): vx 0..120 mm/s, vy -70..70 mm/s, vtheta -30..30 deg/s.
    pub const KICKING: WalkRange = WalkRange {
        min: [0.0, -70.0, -30.0],
        max: [120.0, 70.0, 30.0],
    };
    /// Ball dribbling (the notes): vx 0..100 mm/s, vy -40..40 mm/s, vtheta -40..40 deg/s.
    pub const DRIBBLING: WalkRange = WalkRange {
        min: [0.0, -40.0, -40.0],
        max: [100.0, 40.0, 40.0],
    };
}

/// The walk limits, the ball and the push of one soccer task (kicking or dribbling).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SoccerParams {
    /// Lower command limits `[vx mm/s, vy mm/s, vtheta deg/s]`. Kicking: `[0, -70, -30]`
    /// (Table 2); dribbling `[0, -40, -40]` (notes).
    pub action_min: [f64; 3],
    /// Upper command limits. Kicking: `[120, 70, 30]` (Table 2); dribbling `[100, 40, 40]`.
    pub action_max: [f64; 3],
    /// Largest command change per control period. Notes: Vmax/3, `[40, 23.3, 10]` (kicking),
    /// `[33.3, 13.3, 20]` (dribbling).
    pub rate_limit: [f64; 3],
    /// Rolling deceleration of the ball in mm/s^2. Notes: 750 (kicking), 150 (dribbling);
    /// B-Human measures 300-350 on SPL carpet.
    pub ball_decel: f64,
    /// Robot-ball distance in mm below which the robot (a point) pushes the ball. Notes: 50
    /// (kicking), 30 (dribbling).
    pub push_radius: f64,
    /// Push speed gain g of `speed = (g |v| + s n1) cos(delta) |v| / 100` (dimensionless,
    /// speeds in mm/s). Notes: 10, so 120 mm/s gives 1440 mm/s.
    pub push_speed_gain: f64,
    /// Push speed noise s in mm/s of the same law. Notes: 78.24.
    pub push_speed_noise: f64,
    /// Push heading noise in deg: heading = bearing robot->ball + this * n0. Notes: 20.
    pub push_heading_noise: f64,
    /// The authors' NOISE level of the push noises `n = clip(0.8 NOISE N(0, 1), +-noise_clip)`.
    /// Notes: 0.01 (kicking experiments), 0.1 (dribbling).
    pub noise: f64,
    /// Clip of the push noise draws n0, n1. Notes: 2.
    pub noise_clip: f64,
    /// Half width of the uniform multiplicative perception noise: each observation is
    /// multiplied by `1 + U(-1, 1) * this`. Notes: 0.0025.
    pub perception_noise: f64,
    /// Episode timeout in s. Notes and paper: 200 s.
    pub max_time: f64,
    /// What the push's cos(delta) measures the robot's velocity against. Kicking `eq2`:
    /// the current robot->ball bearing; the authors' code: the ball's stored direction of
    /// motion (notes, "Push speed").
    pub push_reference: PushReference,
    /// How the speed noise is clipped and what the next rate limit starts from. `eq2`: an
    /// absolute clip; the authors' code: a clip scaled by NOISE, fed back (notes, "Speed
    /// noise").
    pub speed_noise: SpeedNoise,
    /// Which heading turns the walking velocity into the field frame for the push's
    /// alignment term. `eq2`: the heading at contact; the authors': before the period.
    pub push_heading: PushHeading,
    /// How the perception noise is drawn. `eq2`: a factor per component; the authors': one
    /// factor for the whole observation, its half-width scaled by NOISE.
    pub perception: PerceptionNoise,
}

/// Which heading the push's alignment term rotates the robot's walking velocity by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PushHeading {
    /// The heading at the substep of contact (after the period's turn, with one substep).
    #[default]
    Contact,
    /// The heading at the start of the period: the authors' code rotates the period's
    /// velocity by the heading before the Euler step (reference data: the push speeds of
    /// `hq-grid-episodes.csv`).
    PeriodStart,
}

impl PushHeading {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [PushHeading; 2] = [Self::Contact, Self::PeriodStart];
}

/// How the perception noise factor is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PerceptionNoise {
    /// Each of rho, gamma, phi, psi times its own `1 + U(-1, 1) perception_noise`.
    #[default]
    PerComponent,
    /// The authors' code: one draw for the whole observation, `1 + U(-1, 1)
    /// perception_noise NOISE` (+-0.0025 % at NOISE = 0.01; exactly 1 at NOISE = 0).
    Shared,
}

impl PerceptionNoise {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [PerceptionNoise; 2] = [Self::PerComponent, Self::Shared];
}

/// What the push speed law's cos(delta) compares the robot's world velocity with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PushReference {
    /// The current robot->ball bearing: a sideways strafe into the ball hardly pushes it.
    #[default]
    Bearing,
    /// The ball's stored direction of motion, which before the first push is the
    /// robot->ball bearing at the start of the episode (the authors' code): a robot that
    /// strafes into the ball from the side pushes it at almost full speed.
    BallDirection,
}

impl PushReference {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [PushReference; 2] = [Self::Bearing, Self::BallDirection];
}

/// The speed-noise reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedNoise {
    /// The factor `1 + sigma N` is clipped to `1 +- speed_noise_bound` (absolute, +-15 % on
    /// vx), and the rate limit starts from the last command.
    #[default]
    Absolute,
    /// The authors' code: the clip is `1 +- noise * speed_noise_bound` (+-0.15 % at
    /// NOISE = 0.01, almost noiseless); the noisy velocity is clipped to the command limits
    /// and is what the next period's rate limit starts from.
    Scaled,
}

impl SpeedNoise {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [SpeedNoise; 2] = [Self::Absolute, Self::Scaled];
}

impl Default for SoccerParams {
    fn default() -> Self {
        Self {
            action_min: WalkRange::KICKING.min,
            action_max: WalkRange::KICKING.max,
            rate_limit: [40.0, 70.0 / 3.0, 10.0],
            ball_decel: 750.0,
            push_radius: 50.0,
            push_speed_gain: 10.0,
            push_speed_noise: 78.24,
            push_heading_noise: 20.0,
            noise: 0.01,
            noise_clip: 2.0,
            perception_noise: 0.0025,
            max_time: 200.0,
            push_reference: PushReference::Bearing,
            speed_noise: SpeedNoise::Absolute,
            push_heading: PushHeading::Contact,
            perception: PerceptionNoise::PerComponent,
        }
    }
}

impl SoccerParams {
    /// The ball-dribbling defaults of the notes (walk limits, Fr 150, radius 30, NOISE 0.1).
    pub fn dribbling() -> Self {
        Self {
            action_min: WalkRange::DRIBBLING.min,
            action_max: WalkRange::DRIBBLING.max,
            rate_limit: [100.0 / 3.0, 40.0 / 3.0, 20.0],
            ball_decel: 150.0,
            push_radius: 30.0,
            noise: 0.1,
            ..Self::default()
        }
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        for i in 0..3 {
            check_range("soccer.action_min", self.action_min[i], -1e4, 1e4)?;
            check_range(
                "soccer.action_max",
                self.action_max[i],
                self.action_min[i],
                1e4,
            )?;
            check_range("soccer.rate_limit", self.rate_limit[i], 0.0, 1e5)?;
        }
        check_ranges(&[
            ("soccer.ball_decel", self.ball_decel, 1e-3, 1e6),
            ("soccer.push_radius", self.push_radius, 0.0, 1e4),
            ("soccer.push_speed_gain", self.push_speed_gain, 0.0, 1e4),
            ("soccer.push_speed_noise", self.push_speed_noise, 0.0, 1e5),
            (
                "soccer.push_heading_noise",
                self.push_heading_noise,
                0.0,
                180.0,
            ),
            ("soccer.noise", self.noise, 0.0, 10.0),
            ("soccer.noise_clip", self.noise_clip, 0.0, 100.0),
            ("soccer.perception_noise", self.perception_noise, 0.0, 1.0),
            ("soccer.max_time", self.max_time, 0.0, 1e7),
        ])
    }
}
