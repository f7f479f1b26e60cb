//! The [`Plant`]: a task stepped one control period at a time, with the episode protocol,
//! metrics and snapshots.

use frame::{Format, FrameError};
use nalgebra::{Isometry2, Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, PlantConfig, TaskConfig};
use crate::metrics::{Accumulator, EndCause, EpisodeMetrics, EpisodeOutcome};
use crate::nao3d::{Frame3d, Head};
use crate::soccer::{Models, SoccerWorld};
use crate::tasks::{
    Dribbling, Dribbling3d, Kicking, Kicking3d, MountainCar, MountainCarParams, TaskStep, World3d,
};

/// What the plant outputs after a step (`docs/notes.md`: obs_k, rewards_k, done_k).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepOutput {
    /// Soccer: `[rho mm, gamma deg, phi deg, psi mm]` as perceived; mountain car
    /// `[x, xdot, y, ydot]`.
    pub obs: [f64; 4],
    /// One reward per agent (`[r_x, r_y, r_theta]`; the mountain car uses the first two).
    pub rewards: [f64; 3],
    /// The episode ended at this step; the next step starts a fresh episode and ignores its
    /// action.
    pub done: bool,
    /// With `done`: the end is a truncation (a time limit, or every end under the authors'
    /// reading), so the learners' last update bootstraps on Q(s', a'); else a true terminal
    /// state.
    pub truncated: bool,
    /// Episode time in s (steps times the control period; 1 per step for the mountain car).
    pub time: f64,
    /// Why the episode ended ([`EndCause::Running`] while it runs).
    pub end: EndCause,
    /// The last action had a wrong length or non-finite entries; those entries were taken as 0.
    pub action_fault: bool,
    /// The step was a period of the kicked ball's roll that did not end the episode
    /// ([`crate::RollOut::PerPeriod`]): the walk ignored the action, and learners update
    /// nothing (they still choose, as the authors' code does).
    pub rolling: bool,
}

impl StepOutput {
    /// The output at an episode's start: its first observation, nothing else.
    fn start(obs: [f64; 4]) -> Self {
        Self {
            obs,
            rewards: [0.0; 3],
            done: false,
            truncated: false,
            time: 0.0,
            end: EndCause::Running,
            action_fault: false,
            rolling: false,
        }
    }
}

/// A start that [`Plant::restart_kicking_at`] refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StartError {
    /// The plant runs another task.
    #[error("a start pose applies to the kicking task only")]
    NotKicking,
    /// The episode has already taken steps.
    #[error("a start pose is set at an episode's first step only")]
    Running,
}

/// A snapshot that [`Plant::restore`] refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotError {
    /// Not a well-formed plant snapshot: foreign, truncated, corrupt, another version.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The snapshot holds an invalid configuration.
    #[error("snapshot configuration: {0}")]
    Config(#[from] ConfigError),
    /// The snapshot's task state does not belong to its configured task.
    #[error("snapshot task state does not match its configured task")]
    TaskMismatch,
}

/// Robot and ball, for telemetry and the robot emulator.
// The soccer view carries nao-3d's body; it is a value handed out once a step, and boxing it
// would allocate at every call for the mountain car's sake.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldView {
    /// Kicking or dribbling.
    Soccer {
        /// Robot pose in the field frame (mm, heading).
        robot: Isometry2<f64>,
        /// Executed body velocity `[vx mm/s, vy mm/s, vtheta deg/s]`.
        robot_velocity: [f64; 3],
        /// Clipped and rate-limited command, same units.
        command: [f64; 3],
        /// Ball centre in mm.
        ball: Point2<f64>,
        /// Ball velocity in mm/s.
        ball_velocity: Vector2<f64>,
        /// Target (goal centre or dribbling target) in mm.
        target: Point2<f64>,
        /// What `nao-3d` adds (None on the 2D models).
        body: Option<BodyView>,
    },
    /// The 3D mountain car.
    MountainCar {
        /// Positions `[x, y]`.
        position: [f64; 2],
        /// Velocities `[xdot, ydot]`.
        velocity: [f64; 2],
    },
}

/// The 3D state of a `nao-3d` plant beside its planar readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyView {
    /// Ball centre height above the carpet, mm.
    pub ball_z: f64,
    /// Left and right sole poses, field frame (mm).
    pub feet: [nalgebra::Isometry3<f64>; 2],
    /// Centre of mass, field frame (mm).
    pub com: nalgebra::Point3<f64>,
    /// Head joints (deg).
    pub head: Head,
    /// The robot's ball estimate (mm): what the learners observe.
    pub estimate: Point2<f64>,
    /// The last camera frame saw the ball.
    pub seen: bool,
    /// Seconds since the ball was last seen.
    pub ball_age: f64,
    /// Steps the walking engine has taken this episode.
    pub steps: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum TaskState {
    Kicking(Kicking),
    Dribbling(Dribbling),
    MountainCar(MountainCar),
    Kicking3d(Kicking3d),
    Dribbling3d(Dribbling3d),
}

/// The RNG's exact position (ChaCha8: seed, stream, word position).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct RngState {
    seed: [u8; 32],
    stream: u64,
    word_pos_hi: u64,
    word_pos_lo: u64,
}

impl RngState {
    fn of(rng: &ChaCha8Rng) -> Self {
        let pos = rng.get_word_pos();
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos_hi: (pos >> 64) as u64,
            word_pos_lo: pos as u64,
        }
    }

    fn rng(&self) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos((u128::from(self.word_pos_hi) << 64) | u128::from(self.word_pos_lo));
        rng
    }
}

/// The plant's snapshot: a serde value in the one frame of naodrl.
const SNAPSHOT: Format = Format {
    name: "plant snapshot",
    magic: *b"NAODRLPS",
    version: 6,
};

#[derive(Serialize, Deserialize)]
struct Snapshot {
    config: PlantConfig,
    rng: RngState,
    state: TaskState,
    output: StepOutput,
    episode: u64,
    acc: Accumulator,
    last: Option<EpisodeMetrics>,
}

/// The plant: a task, its models and its seeded generator. See the crate docs.
#[derive(Debug, Clone)]
pub struct Plant {
    config: PlantConfig,
    rng: ChaCha8Rng,
    state: TaskState,
    output: StepOutput,
    episode: u64,
    acc: Accumulator,
    last: Option<EpisodeMetrics>,
}

impl Plant {
    /// A plant for `config` at the start of episode 0, drawn from `seed`.
    pub fn new(config: PlantConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        let rng = ChaCha8Rng::seed_from_u64(seed);
        let blank = StepOutput::start([0.0; 4]);
        let state = TaskState::MountainCar(MountainCar::reset(&MountainCarParams::default()));
        let mut plant = Self {
            config,
            rng,
            state,
            output: blank,
            episode: 0,
            acc: Accumulator::default(),
            last: None,
        };
        plant.reset();
        Ok(plant)
    }

    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.config
    }

    /// The current output (obs, rewards, done) (`docs/notes.md`).
    pub fn output(&self) -> &StepOutput {
        &self.output
    }

    /// Index of the current episode (0 for the first).
    pub fn episode(&self) -> u64 {
        self.episode
    }

    /// Metrics of the last finished episode (available from its `done` output on).
    pub fn last_metrics(&self) -> Option<&EpisodeMetrics> {
        self.last.as_ref()
    }

    /// Observation components (4).
    pub fn n_obs(&self) -> usize {
        self.config.task.n_obs()
    }

    /// Action components (3 soccer, 2 mountain car).
    pub fn n_actions(&self) -> usize {
        self.config.task.n_actions()
    }

    /// Agents, i.e. meaningful reward entries.
    pub fn n_agents(&self) -> usize {
        self.config.task.n_agents()
    }

    /// Lower action limits (first `n_actions` entries).
    pub fn action_min(&self) -> [f64; 3] {
        self.config.task.action_min()
    }

    /// Upper action limits (first `n_actions` entries).
    pub fn action_max(&self) -> [f64; 3] {
        self.config.task.action_max()
    }

    /// Control period in s (the walk period; 1 for the mountain car).
    pub fn control_period(&self) -> f64 {
        match self.config.task {
            TaskConfig::MountainCar3d(_) => 1.0,
            _ => self.config.walk.period,
        }
    }

    /// Advances one control period with `action` (`n_actions` entries). After a `done`
    /// output the action is ignored and a fresh episode starts. Missing or non-finite entries
    /// count as 0 and set [`StepOutput::action_fault`]; this never panics.
    pub fn step(&mut self, action: &[f64]) -> &StepOutput {
        self.step_recording(action, None)
    }

    /// [`Self::step`], and on `nao-3d` every physics step of the period pushed to `frames`
    /// (for pictures of an episode; nothing is pushed on the 2D models or at a reset).
    pub fn step_recording(
        &mut self,
        action: &[f64],
        frames: Option<&mut Vec<Frame3d>>,
    ) -> &StepOutput {
        if self.output.done {
            self.episode += 1;
            self.reset();
            return &self.output;
        }
        let n = self.n_actions();
        let mut a = [0.0; 3];
        let mut fault = action.len() != n;
        for (slot, &x) in a.iter_mut().zip(action).take(n) {
            if x.is_finite() {
                *slot = x;
            } else {
                fault = true;
            }
        }
        let s = self.task_step(a, frames);
        self.acc.add(&s.rewards);
        self.acc.forward_speed_sum += s.forward_speed;
        self.acc.fault_steps += u64::from(s.fault);
        let end = s.end.unwrap_or(EndCause::Running);
        let time = self.acc.steps as f64 * self.control_period();
        self.output = StepOutput {
            obs: s.obs,
            rewards: s.rewards,
            done: s.end.is_some(),
            truncated: s.end.is_some() && s.truncated,
            time,
            end,
            action_fault: fault,
            rolling: s.rolling,
        };
        if s.end.is_some() {
            self.last = Some(self.metrics(end, time));
        }
        &self.output
    }

    fn task_step(&mut self, a: [f64; 3], frames: Option<&mut Vec<Frame3d>>) -> TaskStep {
        let c = &self.config;
        let rng = &mut self.rng;
        let period = c.walk.period;
        match (&mut self.state, &c.task, &c.nao3d) {
            (TaskState::Kicking3d(t), TaskConfig::Kicking(p), Some(n)) => {
                t.step(a, p, n, period, &c.field, rng, frames)
            }
            (TaskState::Dribbling3d(t), TaskConfig::Dribbling(p), Some(n)) => {
                t.step(a, p, n, period, &c.field, rng, frames)
            }
            _ => self.task_step_2d(a),
        }
    }

    fn task_step_2d(&mut self, a: [f64; 3]) -> TaskStep {
        let c = &self.config;
        let rng = &mut self.rng;
        match (&mut self.state, &c.task) {
            (TaskState::Kicking(t), TaskConfig::Kicking(p)) => {
                t.step(a, p, Models::of(c, &p.soccer), &c.field, rng)
            }
            (TaskState::Dribbling(t), TaskConfig::Dribbling(p)) => {
                let walk = p.walk(&c.walk);
                let m = Models {
                    walk: &walk,
                    ..Models::of(c, &p.soccer)
                };
                t.step(a, p, m, &c.field, rng)
            }
            (TaskState::MountainCar(t), TaskConfig::MountainCar3d(p)) => t.step(a, p),
            // The state is always built from the config's task (reset, restore).
            _ => TaskStep::new(self.output.obs, [0.0; 3]),
        }
    }

    fn metrics(&self, end: EndCause, duration: f64) -> EpisodeMetrics {
        let n = self.n_agents();
        let returns = self.acc.returns;
        let dribbling = match &self.config.task {
            TaskConfig::Dribbling(p) => Some(self.acc.dribbling(p.soccer.action_max[0])),
            _ => None,
        };
        let mean_return = returns[..n].iter().sum::<f64>() / n as f64;
        EpisodeMetrics {
            episode: self.episode,
            duration,
            returns,
            n_agents: n,
            outcome: EpisodeOutcome::new(self.acc.steps, mean_return, end, dribbling),
        }
    }

    /// Draws a fresh episode of the current index and outputs its initial observation.
    fn reset(&mut self) {
        let c = &self.config;
        let rng = &mut self.rng;
        let obs = match (&c.task, &c.nao3d) {
            (TaskConfig::Kicking(p), Some(n)) => {
                let pose = Kicking::start_pose(p, &c.field, rng);
                let t = Kicking3d::at(pose, p, &c.field, n);
                let obs = t.world.perceived();
                self.state = TaskState::Kicking3d(t);
                obs.to_array()
            }
            (TaskConfig::Dribbling(p), Some(n)) => {
                let t = Dribbling3d::at(Dribbling::start_pose(p, rng), p, n);
                let obs = t.world.perceived();
                self.state = TaskState::Dribbling3d(t);
                obs.to_array()
            }
            (TaskConfig::Kicking(p), None) => {
                let t = Kicking::reset(p, &c.field, rng);
                let obs = t.world.perceive(Models::of(c, &p.soccer), rng);
                self.state = TaskState::Kicking(t);
                obs.to_array()
            }
            (TaskConfig::Dribbling(p), None) => {
                let t = Dribbling::reset(p, rng);
                let obs = t.world.perceive(Models::of(c, &p.soccer), rng);
                self.state = TaskState::Dribbling(t);
                obs.to_array()
            }
            (TaskConfig::MountainCar3d(p), _) => {
                let t = MountainCar::reset(p);
                self.state = TaskState::MountainCar(t);
                t.obs()
            }
        };
        self.acc = Accumulator::default();
        self.output = StepOutput::start(obs);
    }

    /// Restarts the running kicking episode with the robot at `pose` (field frame, mm and
    /// rad) and the ball at its start, and outputs its initial observation: a run from
    /// given starts (`naodrl rollout`). Only at an episode's first step; the episode's
    /// random draws so far are kept.
    pub fn restart_kicking_at(
        &mut self,
        pose: nalgebra::Isometry2<f64>,
    ) -> Result<&StepOutput, StartError> {
        let c = &self.config;
        let TaskConfig::Kicking(p) = &c.task else {
            return Err(StartError::NotKicking);
        };
        if self.acc.steps != 0 || self.output.done {
            return Err(StartError::Running);
        }
        if let Some(n) = &c.nao3d {
            let t = Kicking3d::at(pose, p, &c.field, n);
            self.output.obs = t.world.perceived().to_array();
            self.state = TaskState::Kicking3d(t);
            return Ok(&self.output);
        }
        let t = Kicking::at(pose, p, &c.field);
        self.output.obs = t
            .world
            .perceive(Models::of(c, &p.soccer), &mut self.rng)
            .to_array();
        self.state = TaskState::Kicking(t);
        Ok(&self.output)
    }

    /// Robot and ball (or the two cars), true values.
    pub fn world(&self) -> WorldView {
        let soccer = |w: &SoccerWorld| WorldView::Soccer {
            robot: w.walk.pose,
            robot_velocity: w.walk.velocity,
            command: w.walk.command,
            ball: w.ball.pos,
            ball_velocity: w.ball.vel,
            target: w.target,
            body: None,
        };
        let soccer3d = |w: &World3d| {
            let b = &w.body;
            let v = b.gait.velocity();
            WorldView::Soccer {
                robot: b.gait.pose(),
                robot_velocity: [v[0], v[1], v[2].to_degrees()],
                command: w.command,
                ball: b.ball_xy(),
                ball_velocity: b.ball_velocity_xy(),
                target: w.target,
                body: Some(BodyView {
                    ball_z: b.ball.pos.z,
                    feet: [
                        b.gait.foot(gait::Side::Left),
                        b.gait.foot(gait::Side::Right),
                    ],
                    com: b.gait.com(),
                    head: b.head,
                    estimate: b.model.pos,
                    seen: b.model.seen,
                    ball_age: b.model.age,
                    steps: b.gait.steps(),
                }),
            }
        };
        match &self.state {
            TaskState::Kicking(t) => soccer(&t.world),
            TaskState::Dribbling(t) => soccer(&t.world),
            TaskState::Kicking3d(t) => soccer3d(&t.world),
            TaskState::Dribbling3d(t) => soccer3d(&t.world),
            TaskState::MountainCar(t) => WorldView::MountainCar {
                position: t.pos,
                velocity: t.vel,
            },
        }
    }

    /// The full state (config, RNG position, task state, episode sums) as bytes: restoring
    /// it continues bit for bit.
    pub fn snapshot(&self) -> Vec<u8> {
        let s = Snapshot {
            config: self.config,
            rng: RngState::of(&self.rng),
            state: self.state,
            output: self.output,
            episode: self.episode,
            acc: self.acc,
            last: self.last,
        };
        SNAPSHOT.encode(&s)
    }

    /// Replaces the whole state (configuration included) by a [`Self::snapshot`].
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), SnapshotError> {
        let s: Snapshot = SNAPSHOT.decode(bytes)?;
        s.config.validate()?;
        let matches = matches!(
            (&s.state, &s.config.task, s.config.nao3d.is_some()),
            (TaskState::Kicking(_), TaskConfig::Kicking(_), false)
                | (TaskState::Dribbling(_), TaskConfig::Dribbling(_), false)
                | (TaskState::Kicking3d(_), TaskConfig::Kicking(_), true)
                | (TaskState::Dribbling3d(_), TaskConfig::Dribbling(_), true)
                | (
                    TaskState::MountainCar(_),
                    TaskConfig::MountainCar3d(_),
                    false
                )
        );
        if !matches {
            return Err(SnapshotError::TaskMismatch);
        }
        *self = Self {
            config: s.config,
            rng: s.rng.rng(),
            state: s.state,
            output: s.output,
            episode: s.episode,
            acc: s.acc,
            last: s.last,
        };
        Ok(())
    }
}

#[cfg(test)]
impl Plant {
    /// Test hook: the soccer world of the running episode.
    pub(crate) fn soccer_world_mut(&mut self) -> Option<&mut SoccerWorld> {
        match &mut self.state {
            TaskState::Kicking(t) => Some(&mut t.world),
            TaskState::Dribbling(t) => Some(&mut t.world),
            _ => None,
        }
    }
}

#[cfg(test)]
#[path = "plant_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "authors_tests.rs"]
mod authors_tests;
