//! The plant configuration ([`PlantConfig`], [`TaskConfig`]) and its validation.

use serde::{Deserialize, Serialize};
use shortest::Shortest;

use crate::field::FieldParams;
use crate::nao3d::Nao3dParams;
use crate::params::{RealismParams, WalkParams};
use crate::tasks::{DribblingModel, DribblingParams, KickModel, KickingParams, MountainCarParams};

/// A configuration that [`crate::Plant::new`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// A parameter is NaN or infinite.
    #[error("parameter {field} is not finite ({})", Shortest(*.value))]
    NonFinite {
        /// Dotted parameter name.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A parameter lies outside its admissible range.
    #[error(
        "parameter {field} = {} is outside [{}, {}]",
        Shortest(*.value), Shortest(*.min), Shortest(*.max)
    )]
    OutOfRange {
        /// Dotted parameter name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Smallest admissible value.
        min: f64,
        /// Largest admissible value.
        max: f64,
    },
    /// The task's start positions do not fit on the field.
    #[error("task geometry does not fit the field: {0}")]
    Geometry(&'static str),
    /// The walking engine of `nao-3d` refused its parameters.
    #[error("nao3d.gait: {0}")]
    Gait(String),
}

/// Checks that `value` is finite and inside `[min, max]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::NonFinite { field, value });
    }
    if value < min || value > max {
        return Err(ConfigError::OutOfRange {
            field,
            value,
            min,
            max,
        });
    }
    Ok(())
}

/// [`check_range`] for each `(field, value, min, max)`, in order; the first failure.
pub(crate) fn check_ranges(checks: &[(&'static str, f64, f64, f64)]) -> Result<(), ConfigError> {
    checks
        .iter()
        .try_for_each(|&(field, value, min, max)| check_range(field, value, min, max))
}

/// A task, by the one name the FMUs' `task`, the scenarios, the runner and robot-sim use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// Inwalk-kicking.
    Kicking,
    /// Ball-dribbling.
    Dribbling,
    /// The 3D mountain car; the four observations are x, xdot, y, ydot.
    #[serde(rename = "mountain-car-3d")]
    MountainCar3d,
}

impl Task {
    /// Every task, in the order of the FMUs' `task` Enumeration.
    pub const ALL: [Task; 3] = [Task::Kicking, Task::Dribbling, Task::MountainCar3d];
}

/// Which task the plant runs, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum TaskConfig {
    /// Inwalk kicking (paper section 4.1).
    Kicking(KickingParams),
    /// Ball dribbling (paper section 4.2).
    Dribbling(DribblingParams),
    /// The 3D mountain car of the paper's Fig. 1 (a learner sanity check).
    MountainCar3d(MountainCarParams),
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self::Kicking(KickingParams::default())
    }
}

impl TaskConfig {
    /// The task these parameters are for.
    pub fn task(&self) -> Task {
        match self {
            TaskConfig::Kicking(_) => Task::Kicking,
            TaskConfig::Dribbling(_) => Task::Dribbling,
            TaskConfig::MountainCar3d(_) => Task::MountainCar3d,
        }
    }

    /// Number of observation components (always 4).
    pub fn n_obs(&self) -> usize {
        4
    }

    /// Number of action components (3 for the soccer tasks, 2 for the mountain car).
    pub fn n_actions(&self) -> usize {
        match self {
            Self::MountainCar3d(_) => 2,
            _ => 3,
        }
    }

    /// Number of agents, i.e. of meaningful entries in [`crate::StepOutput::rewards`].
    pub fn n_agents(&self) -> usize {
        self.n_actions()
    }

    /// Lower action limits (only the first [`Self::n_actions`] entries are used).
    pub fn action_min(&self) -> [f64; 3] {
        match self {
            Self::Kicking(p) => p.soccer.action_min,
            Self::Dribbling(p) => p.soccer.action_min,
            Self::MountainCar3d(_) => [-1.0, -1.0, 0.0],
        }
    }

    /// Upper action limits (only the first [`Self::n_actions`] entries are used).
    pub fn action_max(&self) -> [f64; 3] {
        match self {
            Self::Kicking(p) => p.soccer.action_max,
            Self::Dribbling(p) => p.soccer.action_max,
            Self::MountainCar3d(_) => [1.0, 1.0, 0.0],
        }
    }
}

/// Everything the plant needs: the task and the models it runs on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// The task and its parameters.
    pub task: TaskConfig,
    /// The walk integrator (soccer tasks).
    pub walk: WalkParams,
    /// Realism switches, all off by default (soccer tasks).
    pub realism: RealismParams,
    /// Field and goal geometry (soccer tasks).
    pub field: FieldParams,
    /// The `nao-3d` body (walking engine, ball physics, camera): when set, the soccer tasks
    /// run on it instead of the 2D kinematic walk, whose `walk.period` stays the control
    /// period. `[nao3d]` in TOML.
    pub nao3d: Option<Nao3dParams>,
}

impl PlantConfig {
    /// A default configuration for `task`.
    pub fn with_task(task: TaskConfig) -> Self {
        Self {
            task,
            ..Self::default()
        }
    }

    /// Inwalk kicking under `model`: its task parameters, goal width and walk substeps.
    pub fn kicking(model: KickModel) -> Self {
        let mut c = Self::with_task(TaskConfig::Kicking(model.params()));
        c.field.goal_half_width = model.goal_half_width();
        c.walk.substeps = model.substeps();
        c.nao3d = model.is_3d().then(Nao3dParams::default);
        c
    }

    /// Ball dribbling under `model`.
    pub fn dribbling(model: DribblingModel) -> Self {
        let mut c = Self::with_task(TaskConfig::Dribbling(model.params()));
        c.nao3d = model.is_3d().then(Nao3dParams::default);
        c
    }

    /// Checks every parameter (finite, in range) and the task geometry.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.walk.validate()?;
        self.realism.validate()?;
        self.field.validate()?;
        if let Some(n) = &self.nao3d {
            if matches!(self.task, TaskConfig::MountainCar3d(_)) {
                return Err(ConfigError::Geometry(
                    "nao3d applies to the soccer tasks only",
                ));
            }
            n.validate(self.walk.period)?;
        }
        match &self.task {
            TaskConfig::Kicking(p) => p.validate(&self.field),
            TaskConfig::Dribbling(p) => p.validate(&self.field),
            TaskConfig::MountainCar3d(p) => p.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trip_and_unknown_fields() {
        let cfg = PlantConfig::with_task(TaskConfig::Dribbling(DribblingParams::default()));
        let text = toml::to_string(&cfg).unwrap();
        let back: PlantConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, cfg);
        let partial: PlantConfig = toml::from_str("[task.kicking]\nk = 50.0\n").unwrap();
        match partial.task {
            TaskConfig::Kicking(p) => assert_eq!(p.k, 50.0),
            other => panic!("wrong task {other:?}"),
        }
        assert!(toml::from_str::<PlantConfig>("[task.kicking]\nkk = 1.0\n").is_err());
        assert!(toml::from_str::<PlantConfig>("[walk]\nperiodd = 1.0\n").is_err());
    }

    /// The message quotes the value and the bounds in their shortest form.
    #[test]
    fn a_range_error_prints_short_numbers() {
        let e = check_range("walk.period", 1e300, 5e-324, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter walk.period = 1e300 is outside [5e-324, 1]"
        );
        let e = check_range("walk.period", 0.0, 5e-324, f64::MAX).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter walk.period = 0 is outside [5e-324, 1.7976931348623157e308]"
        );
    }

    #[test]
    fn validation_rejects_bad_values() {
        let mut cfg = PlantConfig::default();
        cfg.walk.period = f64::NAN;
        assert!(matches!(
            cfg.validate(),
            Err(ConfigError::NonFinite {
                field: "walk.period",
                ..
            })
        ));
        let mut cfg = PlantConfig::default();
        cfg.walk.substeps = 0;
        assert!(matches!(
            cfg.validate(),
            Err(ConfigError::OutOfRange { .. })
        ));
        let p = KickingParams {
            ball_to_goal: 8000.0,
            ..KickingParams::default()
        };
        assert!(PlantConfig::with_task(TaskConfig::Kicking(p))
            .validate()
            .is_err());
        assert!(PlantConfig::default().validate().is_ok());
    }
}
