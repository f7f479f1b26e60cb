//! The tasks: inwalk kicking, ball dribbling and the 3D mountain car.

mod dribbling;
mod kicking;
mod mountain_car;
mod soccer3d;

pub use dribbling::{DribbleReward, DribblingModel, DribblingParams};
pub use kicking::{
    EndSignal, GoalTest, KickEnds, KickModel, KickReward, KickedBall, KickingParams, RollOut,
    RollSpeed,
};
pub use mountain_car::MountainCarParams;

pub(crate) use dribbling::Dribbling;
pub(crate) use kicking::Kicking;
pub(crate) use mountain_car::MountainCar;
pub(crate) use soccer3d::{Dribbling3d, Kicking3d, World3d};

use crate::metrics::EndCause;

/// What one task step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TaskStep {
    pub obs: [f64; 4],
    pub rewards: [f64; 3],
    pub end: Option<EndCause>,
    /// The end is a truncation: the learners' last update bootstraps.
    pub truncated: bool,
    /// Executed forward speed in mm/s (dribbling's %S_Fmax).
    pub forward_speed: f64,
    /// The step ended in the fault state (dribbling's %T_FS).
    pub fault: bool,
    /// The step was a period of the kicked ball's roll ([`RollOut::PerPeriod`]) that did
    /// not end the episode: nothing is learned from it.
    pub rolling: bool,
}

impl TaskStep {
    pub fn new(obs: [f64; 4], rewards: [f64; 3]) -> Self {
        Self {
            obs,
            rewards,
            end: None,
            truncated: false,
            forward_speed: 0.0,
            fault: false,
            rolling: false,
        }
    }
}
