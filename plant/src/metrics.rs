//! How an episode ended ([`EpisodeOutcome`], within the plant's [`EpisodeMetrics`]) and the
//! end causes ([`EndCause`]).

use serde::{Deserialize, Serialize};

use crate::Task;

/// Why an episode ended. The names and integer codes are stable (FMU outputs, logs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndCause {
    /// Not ended (the current episode still runs). Code 0.
    Running,
    /// Kicking: the pushed ball crossed the goal line between the posts. Code 1.
    Goal,
    /// Kicking: the pushed ball left the field elsewhere. Code 2.
    Wide,
    /// Kicking: the pushed ball stopped on the field. Code 3.
    Stopped,
    /// The robot left the field. Code 4.
    RobotOut,
    /// Dribbling: the ball left the field. Code 5.
    BallOut,
    /// Kicking: |gamma| exceeded its limit (120 deg). Code 6.
    GammaLimit,
    /// Kicking: |phi| exceeded its limit (160 deg). Code 7.
    PhiLimit,
    /// The episode timed out (200 s). Code 8.
    Timeout,
    /// Dribbling: the ball passed the target line. Code 9.
    TargetReached,
    /// Mountain car: both coordinates reached the goal. Code 10.
    BothAtGoal,
    /// Mountain car: the step limit was reached. Code 11.
    StepLimit,
}

impl EndCause {
    /// Every cause, in code order.
    pub const ALL: [EndCause; 12] = [
        Self::Running,
        Self::Goal,
        Self::Wide,
        Self::Stopped,
        Self::RobotOut,
        Self::BallOut,
        Self::GammaLimit,
        Self::PhiLimit,
        Self::Timeout,
        Self::TargetReached,
        Self::BothAtGoal,
        Self::StepLimit,
    ];

    /// The stable integer code.
    pub fn code(self) -> i32 {
        self as i32
    }

    /// The cause of a stable integer code.
    pub fn from_code(code: i32) -> Option<Self> {
        usize::try_from(code)
            .ok()
            .and_then(|i| Self::ALL.get(i).copied())
    }

    /// The stable snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Goal => "goal",
            Self::Wide => "wide",
            Self::Stopped => "stopped",
            Self::RobotOut => "robot_out",
            Self::BallOut => "ball_out",
            Self::GammaLimit => "gamma_limit",
            Self::PhiLimit => "phi_limit",
            Self::Timeout => "timeout",
            Self::TargetReached => "target_reached",
            Self::BothAtGoal => "both_at_goal",
            Self::StepLimit => "step_limit",
        }
    }
}

/// The dribbling performance indices of the paper (section 4.2.2), in percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DribblingIndices {
    /// %S_Fmax = 100 S_Favg / S_Fmax: the mean executed forward speed over vx_max.
    pub s_fmax_pct: f64,
    /// %T_FS = 100 t_FS / t_DP: the share of steps in the fault state.
    pub t_fs_pct: f64,
    /// F = ((100 - %S_Fmax) + %T_FS) / 2; lower is better, 0 unreachable.
    pub fitness: f64,
}

/// How an episode ended: the one record of an episode's end. The plant makes it, the plant
/// FMU's outputs carry it (`episode_steps`, `episode_return`, `end_cause` and so `goal`, the
/// dribbling indices), the master reads it back from them and the runner writes it as a row
/// of `episodes.csv`; robot-sim reports it per episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// Plant steps taken in the episode (actions executed; the terminal step included).
    pub steps: u64,
    /// Mean of the agents' undiscounted returns.
    pub mean_return: f64,
    /// Why the episode ended.
    pub end: EndCause,
    /// Dribbling indices (None for the other tasks).
    pub dribbling: Option<DribblingIndices>,
}

impl EpisodeOutcome {
    /// The outcome of an episode that ended by `end`.
    pub fn new(
        steps: u64,
        mean_return: f64,
        end: EndCause,
        dribbling: Option<DribblingIndices>,
    ) -> Self {
        Self {
            steps,
            mean_return,
            end,
            dribbling,
        }
    }

    /// Kicking: a goal was scored.
    pub fn goal(&self) -> bool {
        self.end == EndCause::Goal
    }

    /// The episode's value of its task's metric: 100 for a goal and 0 otherwise (kicking: its
    /// windowed mean is Eq. 4's scored goal rate), the fitness F (dribbling), the steps (the
    /// mountain car).
    pub fn metric(&self, task: Task) -> f64 {
        match task {
            Task::Kicking => 100.0 * f64::from(u8::from(self.goal())),
            Task::Dribbling => self.dribbling.map_or(f64::NAN, |d| d.fitness),
            Task::MountainCar3d => self.steps as f64,
        }
    }
}

/// What the plant logs for one finished episode: its outcome, and the per-agent returns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Episode index (0 for the first episode of a plant).
    pub episode: u64,
    /// Episode time in s (steps times the control period).
    pub duration: f64,
    /// Undiscounted return per agent (entries past `n_agents` are 0).
    pub returns: [f64; 3],
    /// Number of agents.
    pub n_agents: usize,
    /// How it ended.
    pub outcome: EpisodeOutcome,
}

/// Running sums of the episode being played.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub(crate) struct Accumulator {
    pub steps: u64,
    pub returns: [f64; 3],
    pub forward_speed_sum: f64,
    pub fault_steps: u64,
}

impl Accumulator {
    pub fn add(&mut self, rewards: &[f64; 3]) {
        self.steps += 1;
        for (r, x) in self.returns.iter_mut().zip(rewards) {
            *r += x;
        }
    }

    pub fn dribbling(&self, vx_max: f64) -> DribblingIndices {
        let n = self.steps.max(1) as f64;
        let s_fmax_pct = 100.0 * self.forward_speed_sum / n / vx_max;
        let t_fs_pct = 100.0 * self.fault_steps as f64 / n;
        DribblingIndices {
            s_fmax_pct,
            t_fs_pct,
            fitness: ((100.0 - s_fmax_pct) + t_fs_pct) / 2.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names_are_stable() {
        for (i, c) in EndCause::ALL.iter().enumerate() {
            assert_eq!(c.code(), i as i32);
            assert_eq!(EndCause::from_code(i as i32), Some(*c));
            let json = serde_json::to_string(c).unwrap();
            assert_eq!(json, format!("\"{}\"", c.name()));
        }
        assert_eq!(EndCause::Goal.code(), 1);
        assert_eq!(EndCause::StepLimit.code(), 11);
        assert_eq!(EndCause::from_code(12), None);
        assert_eq!(EndCause::from_code(-1), None);
    }

    #[test]
    fn fitness_formula() {
        let acc = Accumulator {
            steps: 10,
            returns: [0.0; 3],
            forward_speed_sum: 10.0 * 60.0,
            fault_steps: 3,
        };
        let d = acc.dribbling(100.0);
        assert!((d.s_fmax_pct - 60.0).abs() < 1e-12);
        assert!((d.t_fs_pct - 30.0).abs() < 1e-12);
        assert!((d.fitness - 35.0).abs() < 1e-12);
    }
}
