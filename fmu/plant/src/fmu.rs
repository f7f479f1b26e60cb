//! `NaoPlant`: the [`Plant`] behind the FMI 2.0 glue of [`fmi2`]. A communication step may
//! have any size: the [`WalkClock`] keeps the walk period (0.2 s by default) inside the plant,
//! latching the command at each walk-step boundary. At one period per step it is the plain
//! per-period plant, bit for bit.

use fmi2::{
    BooleanRef, Capabilities, Environment, IntegerRef, Model, ModelInfo, RealRef, StepError,
    StringRef, Values, Variable,
};

use crate::clock::WalkClock;
use crate::fmu_state::PlantState;
use crate::preset::read_config;
use nao_plant::{Plant, TaskConfig, WorldView};

/// The handles of the variables the model reads and writes itself: the inputs, the outputs
/// and the parameters that choose the preset. Every other parameter is a row of the table in
/// `params.rs`, with its value reference there.
pub mod vr {
    use super::*;
    /// Input: forward speed command (mm/s); fx for the mountain car.
    pub const VX: RealRef = RealRef(0);
    /// Input: sideways speed command (mm/s); fy for the mountain car.
    pub const VY: RealRef = RealRef(1);
    /// Input: turn rate command (deg/s).
    pub const VTHETA: RealRef = RealRef(2);
    /// Outputs: the observation rho, gamma, phi, psi (x, xdot, y, ydot for the mountain car).
    pub const OBS: [RealRef; 4] = [RealRef(3), RealRef(4), RealRef(5), RealRef(6)];
    /// Outputs: rewards of the vx, vy and vtheta agents.
    pub const REWARDS: [RealRef; 3] = [RealRef(7), RealRef(8), RealRef(9)];
    /// Output: time within the episode (s).
    pub const EPISODE_TIME: RealRef = RealRef(10);
    /// Output: mean return of the last finished episode.
    pub const EPISODE_RETURN: RealRef = RealRef(11);
    /// Output: %S_Fmax of the last finished dribbling episode.
    pub const SPEED_PCT: RealRef = RealRef(12);
    /// Output: %T_FS of the last finished dribbling episode.
    pub const FAULT_PCT: RealRef = RealRef(13);
    /// Output: fitness F of the last finished dribbling episode.
    pub const FITNESS: RealRef = RealRef(14);
    /// Outputs: robot pose x, y (mm), theta (deg); x, y positions for the mountain car.
    pub const ROBOT: [RealRef; 3] = [RealRef(15), RealRef(16), RealRef(17)];
    /// Outputs: ball position x, y (mm).
    pub const BALL: [RealRef; 2] = [RealRef(18), RealRef(19)];
    /// Output: index of the current episode (moves up the step after `done`).
    pub const EPISODE: IntegerRef = IntegerRef(0);
    /// Output: steps of the last finished episode.
    pub const EPISODE_STEPS: IntegerRef = IntegerRef(1);
    /// Output: end cause code of the last finished episode (see `EndCause`).
    pub const END_CAUSE: IntegerRef = IntegerRef(2);
    /// Parameter: seed.
    pub const SEED: IntegerRef = IntegerRef(3);

    /// Output: the episode ended at this step.
    pub const DONE: BooleanRef = BooleanRef(0);
    /// Output: the last finished kicking episode scored.
    pub const GOAL: BooleanRef = BooleanRef(1);
    /// Output: with `done`, the end is a truncation (the learners bootstrap).
    pub const TRUNCATED: BooleanRef = BooleanRef(5);

    /// Parameter: the preset's task (Enumeration of [`nao_plant::Task`]).
    pub const TASK: IntegerRef = IntegerRef(20);
    /// Parameter: a whole plant configuration as TOML.
    pub const CONFIG: StringRef = StringRef(1);
    /// Parameter: the preset's reading of the task (Enumeration of the model names).
    pub const MODEL: IntegerRef = IntegerRef(21);
    /// Output: the step was a period of the kicked ball's roll (nothing to learn).
    pub const ROLLING: BooleanRef = BooleanRef(6);
    /// Output (`nao-3d`): the ball centre's height (mm).
    pub const BALL_Z: RealRef = RealRef(100);
    /// Outputs (`nao-3d`): the left and right soles' centres x, y, z (mm).
    pub const FEET: [[RealRef; 3]; 2] = [
        [RealRef(101), RealRef(102), RealRef(103)],
        [RealRef(104), RealRef(105), RealRef(106)],
    ];
    /// Outputs (`nao-3d`): HeadYaw and HeadPitch (deg).
    pub const HEAD: [RealRef; 2] = [RealRef(107), RealRef(108)];
    /// Outputs (`nao-3d`): the robot's ball estimate x, y (mm), what it observes.
    pub const ESTIMATE: [RealRef; 2] = [RealRef(109), RealRef(110)];
    /// Output (`nao-3d`): seconds since the camera last saw the ball.
    pub const BALL_AGE: RealRef = RealRef(111);
    /// Output (`nao-3d`): the last camera frame saw the ball.
    pub const BALL_SEEN: BooleanRef = BooleanRef(100);
}
use vr::*;

/// The `NaoPlant` FMU model.
pub struct PlantModel {
    plant: Plant,
    clock: WalkClock,
}

impl PlantModel {
    fn write_outputs(&self, v: &mut Values) {
        let o = self.plant.output();
        for (h, x) in OBS.iter().zip(o.obs) {
            v.set_real(*h, x);
        }
        for (h, x) in REWARDS.iter().zip(o.rewards) {
            v.set_real(*h, x);
        }
        v.set_boolean(DONE, o.done);
        v.set_boolean(TRUNCATED, o.truncated);
        v.set_boolean(ROLLING, o.rolling);
        v.set_real(EPISODE_TIME, o.time);
        v.set_integer(EPISODE, self.plant.episode().min(i32::MAX as u64) as i32);
        match self.plant.world() {
            WorldView::Soccer {
                robot, ball, body, ..
            } => {
                v.set_real(ROBOT[0], robot.translation.x);
                v.set_real(ROBOT[1], robot.translation.y);
                v.set_real(ROBOT[2], robot.rotation.angle().to_degrees());
                v.set_real(BALL[0], ball.x);
                v.set_real(BALL[1], ball.y);
                if let Some(b) = body {
                    v.set_real(BALL_Z, b.ball_z);
                    for (refs, foot) in FEET.iter().zip(b.feet) {
                        for (h, x) in refs.iter().zip(foot.translation.vector.iter()) {
                            v.set_real(*h, *x);
                        }
                    }
                    v.set_real(HEAD[0], b.head.yaw);
                    v.set_real(HEAD[1], b.head.pitch);
                    v.set_real(ESTIMATE[0], b.estimate.x);
                    v.set_real(ESTIMATE[1], b.estimate.y);
                    v.set_real(BALL_AGE, b.ball_age);
                    v.set_boolean(BALL_SEEN, b.seen);
                }
            }
            WorldView::MountainCar { position, .. } => {
                v.set_real(ROBOT[0], position[0]);
                v.set_real(ROBOT[1], position[1]);
            }
        }
        if let Some(m) = self.plant.last_metrics().map(|m| m.outcome) {
            v.set_integer(EPISODE_STEPS, m.steps.min(i32::MAX as u64) as i32);
            v.set_integer(END_CAUSE, m.end.code());
            v.set_real(EPISODE_RETURN, m.mean_return);
            v.set_boolean(GOAL, m.goal());
            if let Some(d) = m.dribbling {
                v.set_real(SPEED_PCT, d.s_fmax_pct);
                v.set_real(FAULT_PCT, d.t_fs_pct);
                v.set_real(FITNESS, d.fitness);
            }
        }
    }
}

impl Model for PlantModel {
    fn info() -> ModelInfo {
        ModelInfo::naodrl(
            "NaoPlant",
            "{0f7d4b2e-6a35-4e8c-b1d9-3c58e2a7f604}",
            "NAO walk and ball: inwalk-kicking and ball-dribbling on the 2D kinematic \
                          models or on nao-3d (a 3D-LIPM walk, rapier3d ball physics, a head \
                          camera), and the 3D mountain car",
        )
    }

    fn variables() -> Vec<Variable> {
        crate::params::variables()
    }

    fn new(values: &mut Values, _env: &Environment) -> Result<Self, String> {
        let config = read_config(values)?;
        let seed = values.integer(SEED) as u32 as u64;
        let plant = Plant::new(config, seed).map_err(|e| format!("configuration: {e}"))?;
        let model = PlantModel {
            plant,
            clock: WalkClock::default(),
        };
        model.write_outputs(values);
        Ok(model)
    }

    fn do_step(&mut self, v: &mut Values, _time: f64, step: f64) -> Result<(), StepError> {
        let n = self.plant.n_actions();
        let command = [v.real(VX), v.real(VY), v.real(VTHETA)];
        if matches!(self.plant.config().task, TaskConfig::MountainCar3d(_)) {
            // The mountain car is a discrete-time map: one step per communication step.
            self.plant.step(&command[..n]);
            self.write_outputs(v);
            return Ok(());
        }
        let period = self.plant.control_period();
        let plant = &mut self.plant;
        let mut rewards = [0.0; 3];
        let advance = self.clock.advance(period, step, command, |latched| {
            let o = plant.step(&latched[..n]);
            for (sum, r) in rewards.iter_mut().zip(o.rewards) {
                *sum += r;
            }
            o.done
        });
        self.write_outputs(v);
        if advance.periods != 1 {
            // Several periods (or none) in one step: the step's reward is their sum, and `done`
            // says whether one of them ended the episode.
            for (h, r) in REWARDS.iter().zip(rewards) {
                v.set_real(*h, r);
            }
            v.set_boolean(DONE, advance.done);
            v.set_boolean(TRUNCATED, advance.done && self.plant.output().truncated);
        }
        Ok(())
    }

    const CAPABILITIES: Capabilities = Capabilities::FULL;

    fn save(&self) -> Result<Vec<u8>, String> {
        let plant = self.plant.snapshot();
        Ok(PlantState {
            clock: self.clock,
            plant,
        }
        .encode())
    }

    fn load(values: &Values, _env: &Environment, bytes: &[u8]) -> Result<Self, String> {
        let config = read_config(values)?;
        let seed = values.integer(SEED) as u32 as u64;
        let mut plant = Plant::new(config, seed).map_err(|e| format!("configuration: {e}"))?;
        let PlantState {
            clock,
            plant: snapshot,
        } = PlantState::decode(bytes)?;
        plant
            .restore(&snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        Ok(PlantModel { plant, clock })
    }
}

#[cfg(test)]
#[path = "fmu_tests.rs"]
mod tests;
