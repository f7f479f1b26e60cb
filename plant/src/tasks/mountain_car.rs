//! The 3D mountain car of the paper's Fig. 1: two independent valleys, one agent per axis.

use serde::{Deserialize, Serialize};

use super::TaskStep;
use crate::config::{check_range, ConfigError};
use crate::metrics::EndCause;

/// Parameters of the 3D mountain car (notes, after Leottau et al. 2018).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountainCarParams {
    /// Force gain: v += force * F, F in [-1, 1]. Notes: 0.001.
    pub force: f64,
    /// Gravity term: v -= gravity cos(3 x). Notes: 0.0025.
    pub gravity: f64,
    /// Velocity damping factor per step. Notes: 0.999.
    pub damping: f64,
    /// Position range. Notes: [-1.2, 0.6]; the car stops (v = 0) against either end.
    pub x_range: [f64; 2],
    /// Speed bound: |v| <= this. Notes: 0.07.
    pub v_max: f64,
    /// A coordinate has reached its goal when x >= this. Notes: 0.5.
    pub goal: f64,
    /// Start position of both coordinates (at rest). Notes: -pi/6, the valley bottom.
    pub start: f64,
    /// Step limit of an episode. Notes: 5000.
    pub max_steps: u64,
}

impl Default for MountainCarParams {
    fn default() -> Self {
        Self {
            force: 0.001,
            gravity: 0.0025,
            damping: 0.999,
            x_range: [-1.2, 0.6],
            v_max: 0.07,
            goal: 0.5,
            start: -std::f64::consts::FRAC_PI_6,
            max_steps: 5000,
        }
    }
}

impl MountainCarParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        check_range("mountain_car.force", self.force, 0.0, 1.0)?;
        check_range("mountain_car.gravity", self.gravity, 0.0, 1.0)?;
        check_range("mountain_car.damping", self.damping, 0.0, 1.0)?;
        check_range("mountain_car.x_range", self.x_range[0], -1e3, 1e3)?;
        check_range(
            "mountain_car.x_range",
            self.x_range[1],
            self.x_range[0],
            1e3,
        )?;
        check_range("mountain_car.v_max", self.v_max, 0.0, 1e3)?;
        check_range(
            "mountain_car.goal",
            self.goal,
            self.x_range[0],
            self.x_range[1],
        )?;
        check_range(
            "mountain_car.start",
            self.start,
            self.x_range[0],
            self.x_range[1],
        )?;
        check_range("mountain_car.max_steps", self.max_steps as f64, 1.0, 1e12)?;
        Ok(())
    }
}

/// A running episode: `[x, xdot]` per axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct MountainCar {
    pub pos: [f64; 2],
    pub vel: [f64; 2],
    pub steps: u64,
}

impl MountainCar {
    pub fn reset(p: &MountainCarParams) -> Self {
        Self {
            pos: [p.start; 2],
            vel: [0.0; 2],
            steps: 0,
        }
    }

    pub fn obs(&self) -> [f64; 4] {
        [self.pos[0], self.vel[0], self.pos[1], self.vel[1]]
    }

    /// One step with forces `[fx, fy]` (clipped to [-1, 1]): per axis
    /// v' = damping (v + force F - gravity cos 3x), clipped to +-v_max, x' = x + v'.
    /// Each agent gets -1 while its coordinate is short of the goal and 0 while it is at or
    /// past it, read from the new position (the authors' code: no flag stays set once
    /// reached; their CRL gets -1 until both are there, the minimum of the two). The episode
    /// ends when both are at the goal together; the step limit truncates it.
    pub fn step(&mut self, action: [f64; 3], p: &MountainCarParams) -> TaskStep {
        for ((x, v), f) in self.pos.iter_mut().zip(&mut self.vel).zip(action) {
            let f = f.clamp(-1.0, 1.0);
            *v = (p.damping * (*v + p.force * f - p.gravity * (3.0 * *x).cos()))
                .clamp(-p.v_max, p.v_max);
            *x += *v;
            if *x <= p.x_range[0] || *x >= p.x_range[1] {
                *x = x.clamp(p.x_range[0], p.x_range[1]);
                *v = 0.0;
            }
        }
        self.steps += 1;
        let at_goal = self.pos.map(|x| x >= p.goal);
        let reward = |there: bool| if there { 0.0 } else { -1.0 };
        let rewards = [reward(at_goal[0]), reward(at_goal[1]), 0.0];
        let mut s = TaskStep::new(self.obs(), rewards);
        s.end = if at_goal[0] && at_goal[1] {
            Some(EndCause::BothAtGoal)
        } else if self.steps >= p.max_steps {
            s.truncated = true;
            Some(EndCause::StepLimit)
        } else {
            None
        };
        s
    }
}
