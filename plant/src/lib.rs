//! The plant of naodrl: models of a NAO walking and a ball, with the tasks the controller
//! learns against: two 2D kinematic readings after the authors' own 2D simulator (Leottau et
//! al.), and `nao-3d` ([`nao3d`]), a 3D-LIPM walking engine with the ball on rapier3d and a
//! head camera. Pure: no FMI, no network; the `NaoPlant` FMU (`fmu/plant`, crate `plant_fmu`)
//! and the robot emulator are built over it.
//!
//! The plant follows the authors' model where it is stated (`docs/notes.md`, with its sources) and
//! the paper's section 4 (Eq. 2, Eq. 6, Table 2): a walk command clipped to the task's limits
//! and rate limited per control period, a multiplicative speed noise, pose integration in
//! substeps, a ball rolling at constant deceleration, a point-contact push whose ball speed
//! grows with the square of the robot speed, and the observations rho, gamma, phi, psi with
//! perception noise. Every constant is a named parameter whose doc gives its unit and source.
//! Units (`docs/notes.md`): mm, deg, mm/s, deg/s, s.
//!
//! # Brief overview
//!
//! - [`Plant`]: built from a [`PlantConfig`] and a seed; [`Plant::step`] advances one control
//!   period and returns the [`StepOutput`] `(obs, rewards, done)`. After a terminal output the
//!   next step resets to a fresh episode drawn from the plant's own generator.
//! - [`TaskConfig`]: [`KickingParams`] (inwalk kicking, Eq. 2), [`DribblingParams`] (ball
//!   dribbling, Eq. 6) or [`MountainCarParams`] (3D mountain car, the learners' check).
//! - [`WalkParams`], [`RealismParams`], [`SoccerParams`], [`FieldParams`]: the models.
//! - [`EpisodeOutcome`] (in [`EpisodeMetrics`]) and [`EndCause`]: how an episode ended, the
//!   one record of it that the FMU, the runner and robot-sim pass on.
//! - [`Plant::snapshot`] / [`Plant::restore`]: the full state, for bit-identical continuation.
//! - The model pieces are public for the robot emulator: [`Walk`], [`Ball`], [`Observation`].
//!
//! # Example
//!
//! ```
//! use nao_plant::{EndCause, Plant, PlantConfig};
//!
//! // Inwalk kicking with the default parameters, walking straight at the ball.
//! let mut plant = Plant::new(PlantConfig::default(), 42).unwrap();
//! let [rho, gamma, _phi, _psi] = plant.output().obs;
//! assert!(rho > 900.0 && gamma.abs() < 31.0);
//! while !plant.output().done {
//!     let [_, gamma, ..] = plant.output().obs;
//!     plant.step(&[120.0, 0.0, gamma]);
//! }
//! let m = plant.last_metrics().unwrap();
//! assert_ne!(m.outcome.end, EndCause::Running);
//! // The next step starts episode 1.
//! plant.step(&[0.0; 3]);
//! assert_eq!((plant.episode(), plant.output().done), (1, false));
//! ```
#![deny(missing_docs)]

mod ball;
mod config;
mod field;
mod metrics;
pub mod nao3d;
mod observe;
mod params;
mod plant;
mod soccer;
mod tasks;
mod walk;

pub use ball::{push, Ball, Push};
pub use config::{ConfigError, PlantConfig, Task, TaskConfig};
pub use field::{heading_deg, unit_deg, wrap_deg, BallPath, FieldParams};
pub use metrics::{DribblingIndices, EndCause, EpisodeMetrics, EpisodeOutcome};
pub use nao3d::{Frame3d, Nao3dParams};
pub use observe::{pose_for, Observation};
pub use params::{
    PerceptionNoise, PushHeading, PushReference, RealismParams, SoccerParams, SpeedNoise,
    WalkParams, WalkRange,
};
pub use plant::{Plant, SnapshotError, StartError, StepOutput, WorldView};
pub use tasks::{
    DribbleReward, DribblingModel, DribblingParams, EndSignal, GoalTest, KickEnds, KickModel,
    KickReward, KickedBall, KickingParams, MountainCarParams, RollOut, RollSpeed,
};
pub use walk::Walk;
