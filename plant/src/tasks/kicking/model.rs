//! The readings of the kicking task: one enum per behaviour in which the paper's text and the
//! authors' code differ, and [`KickModel`], the two presets.

use serde::{Deserialize, Serialize};

use super::KickingParams;
use crate::params::{PerceptionNoise, PushHeading, PushReference, SoccerParams, SpeedNoise};

/// Which reward the kicking task gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KickReward {
    /// The paper's Eq. 2.
    #[default]
    Eq2,
    /// The authors' code, every period: a goal period gives `goal_bonus exp(-|y| /
    /// goal_bonus_scale)` and nothing else; any other period `-(rho/800 + |gamma|/70 +
    /// |phi|/90)` on observations clipped to [0, 800] mm, +-70 deg and +-90 deg, plus the
    /// shoot bonus while the ball lies in the zone in front of the goal inside the cone from
    /// the ball's start to the posts ([`KickingParams::shoot_bonus`]). The reference data's
    /// returns are these sums to the last bit.
    #[serde(alias = "shaping")]
    Authors,
}

impl KickReward {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [KickReward; 2] = [Self::Eq2, Self::Authors];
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

impl KickEnds {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [KickEnds; 2] = [Self::Eq2, Self::Authors];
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

impl EndSignal {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [EndSignal; 2] = [Self::Semantic, Self::Bootstrap];
}

/// What happens between the push and the end of the episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RollOut {
    /// The robot stops and the ball's path is solved in closed form within the push's step.
    #[default]
    Instant,
    /// The ball rolls period by period inside the push's step, while the robot is commanded
    /// to zero and slows at its rate limit; the learners see only the end, in that step.
    RealTime,
    /// The authors' code: every period of the roll is a plant step of its own, flagged
    /// `rolling` (the walk ignores the command, the robot slows at its rate limit, the
    /// learners choose actions and update nothing); the push's own period is an ordinary
    /// step (with several walk substeps it ends at the contact substep, as the other
    /// roll-outs do). The goal test runs every period; a ball that has halted ends the episode one
    /// period later (reference data: `end` and `steps` of `hq-grid-episodes.csv`).
    PerPeriod,
}

impl RollOut {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [RollOut; 3] = [Self::Instant, Self::RealTime, Self::PerPeriod];
}

/// How the rolling ball's speed drops over one control period Ts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RollSpeed {
    /// By `ball_decel Ts`: a 1440 mm/s push rolls 1530 mm (explicit Euler, position first).
    #[default]
    Linear,
    /// The authors' code: `v <- sqrt(v^2 - 2 ball_decel Ts v)`, 0 once negative (the
    /// friction's work over the period's path `v Ts`): a 1440 mm/s push rolls 1388.7 mm in
    /// 8 periods (reference data).
    Energy,
}

impl RollSpeed {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [RollSpeed; 2] = [Self::Linear, Self::Energy];
}

/// Where the goal test reads the rolling ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalTest {
    /// At the crossing of the goal line, interpolated on the period's straight path.
    #[default]
    Crossing,
    /// The authors' code: at the end of the first period past the line (their
    /// `y_past_line`), which is also the y of the goal bonus.
    PastLine,
}

impl GoalTest {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [GoalTest; 2] = [Self::Crossing, Self::PastLine];
}

/// The two readings of the kicking task, as presets of [`KickingParams`] and the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum KickModel {
    /// The paper's Eq. 2 with a push measured against the current bearing: the physically
    /// sounder reading.
    #[default]
    Eq2,
    /// The authors' 2D simulator as their code behaves (the notes' last section and the
    /// reference data of `tests/reference/authors-2d`): what the paper's Table 3 was
    /// measured on. Nothing in it is tuned to a number of the paper's text.
    #[serde(rename = "authors-2d")]
    Authors2d,
    /// The paper's 3D setting (section 4.1.2) on a NAO with a walking engine, the ball on a
    /// rigid-body engine and a head camera ([`crate::Nao3dParams`]): Eq. 2, and the ends of
    /// the 3D experiments (200 s, the robot or the ball leaving the field, the pushed ball's
    /// roll ending in a goal or at rest; no angle limits).
    #[serde(rename = "nao-3d")]
    Nao3d,
}

impl KickModel {
    /// Every value, in the order of the FMU's Enumeration (named by serde).
    pub const ALL: [Self; 3] = [Self::Eq2, Self::Authors2d, Self::Nao3d];

    /// Whether the model runs on `nao-3d`'s body.
    pub fn is_3d(self) -> bool {
        self == Self::Nao3d
    }

    /// Its kicking parameters.
    pub fn params(self) -> KickingParams {
        match self {
            Self::Eq2 => KickingParams::default(),
            Self::Authors2d => KickingParams {
                soccer: SoccerParams {
                    push_reference: PushReference::BallDirection,
                    speed_noise: SpeedNoise::Scaled,
                    push_heading: PushHeading::PeriodStart,
                    perception: PerceptionNoise::Shared,
                    ..SoccerParams::default()
                },
                start_phi_min: 20.0,
                ends: KickEnds::Authors,
                end_signal: EndSignal::Bootstrap,
                roll_out: RollOut::PerPeriod,
                roll_speed: RollSpeed::Energy,
                goal_test: GoalTest::PastLine,
                reward: KickReward::Authors,
                failure_penalty: 0.0,
                ..KickingParams::default()
            },
            Self::Nao3d => KickingParams {
                end_gamma: 180.0,
                end_phi: 180.0,
                ..KickingParams::default()
            },
        }
    }

    /// Its walk substeps per control period: the authors' code takes one Euler step with
    /// the heading of the period's start and tests contact once, at the period's end
    /// (reference data: every robot path to 1e-6 mm); `eq2` keeps the walk's 4.
    pub fn substeps(self) -> u32 {
        match self {
            Self::Eq2 | Self::Nao3d => crate::WalkParams::default().substeps,
            Self::Authors2d => 1,
        }
    }

    /// Its goal half-width in mm: the goal mouth (750), or the authors' goal test at
    /// |y| < 1500, the goal's width used as a half-width (notes, "Goal").
    pub fn goal_half_width(self) -> f64 {
        match self {
            Self::Eq2 | Self::Nao3d => 750.0,
            Self::Authors2d => 1500.0,
        }
    }
}
