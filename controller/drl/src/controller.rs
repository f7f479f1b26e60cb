//! The [`Controller`] facade: the step protocol of the contract, learning on/off, schedules,
//! policy files and full-state snapshots.
//!
//! `step(obs, rewards, end)`, with `obs` the state `s'` reached and `rewards` the rewards of
//! the transition into it, and `end` an [`EpisodeEnd`]:
//! - [`EpisodeEnd::None`]: an action `a'` is selected for `obs`; if an `(s, a)` is pending
//!   and learning is on, the SARSA(lambda) update with `r + gamma Q(s', a')`; `(obs, a')`
//!   becomes pending and `a'` is returned;
//! - [`EpisodeEnd::Terminal`] (a true terminal state): the update without bootstrap,
//!   `delta = r - Q(s, a)`;
//! - [`EpisodeEnd::Truncated`] (a time limit, or any end that is not a terminal state of
//!   the task): `a'` is selected at `obs` by the current behaviour (exploration, transfer,
//!   its draws) as SARSA does, and the update bootstraps on `gamma Q(s', a')`; `a'` is not
//!   taken;
//! - after either end: episode += 1, epsilon, tau and beta move to the new episode, traces
//!   and the pending pair are cleared, and the zero action is returned.
//!
//! With no pending pair or learning off, a truncation selects nothing (no draws).
//!
//! [`Controller::step_without_update`] is a step on which nothing is learned (the authors'
//! roll-out after a push): `a'` is selected as usual and becomes pending with `obs`, no
//! update happens, and the learners' step factors move on. The next update therefore lands
//! on the latest pair, and earlier pairs get its reward only through their traces.
//!
//! With [`crate::FirstAction::Fixed`], the action at a step with no pending pair is each
//! agent's first (no draw).
//!
//! Non-finite inputs: [`Controller::try_step`] checks the lengths and that every observation
//! and reward is finite before touching any state, and returns a [`StepError`] otherwise,
//! with the controller unchanged. [`Controller::step`] turns a rejection into the zero
//! action, drops the pending pair and the traces (no update ever bridges the bad step), and
//! counts it in [`Controller::rejected_steps`]. So a NaN can never reach the weights.
//!
//! With learning off, no update happens and the actions are greedy (no exploration and no
//! transfer); SourceOnly always returns the source's actions and never learns.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use shortest::Shortest;
use thiserror::Error;

use crate::config::{ConfigError, ControllerConfig, FirstAction, Scheme};
use crate::policy_file::{self, PolicyError, PolicyFile, RunState};
use crate::system::{StepCtx, System};

/// Whether a step ends the episode, and how (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EpisodeEnd {
    /// The episode goes on.
    #[default]
    None,
    /// A terminal state: the last update does not bootstrap.
    Terminal,
    /// A truncation (time limit, ...): the last update bootstraps on `gamma Q(s', a')`.
    Truncated,
}

impl EpisodeEnd {
    /// From a plant's `done` and `truncated` flags (`truncated` counts only when `done`).
    pub fn from_flags(done: bool, truncated: bool) -> EpisodeEnd {
        match (done, truncated) {
            (false, _) => EpisodeEnd::None,
            (true, false) => EpisodeEnd::Terminal,
            (true, true) => EpisodeEnd::Truncated,
        }
    }

    /// True for either end.
    pub fn is_end(self) -> bool {
        self != EpisodeEnd::None
    }
}

/// A step whose inputs were rejected.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum StepError {
    /// The observation has the wrong length.
    #[error("observation has {found} components, expected {expected}")]
    ObsLength {
        /// Expected length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// The rewards have the wrong length.
    #[error("{found} rewards, expected {expected}")]
    RewardLength {
        /// Expected length (one per agent).
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// An observation component is NaN or infinite.
    #[error("observation {index} is not finite: {}", Shortest(*.value))]
    NonFiniteObs {
        /// Component index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A reward is NaN or infinite.
    #[error("reward {index} is not finite: {}", Shortest(*.value))]
    NonFiniteReward {
        /// Agent index.
        index: usize,
        /// Its value.
        value: f64,
    },
}

/// The learning controller: see the module doc for the step protocol.
#[derive(Clone, Debug)]
pub struct Controller {
    config: ControllerConfig,
    sys: System,
    rng: ChaCha8Rng,
    episode: u64,
    epsilon: f64,
    tau: f64,
    beta: f64,
    learning: bool,
    pending: bool,
    rejected: u64,
    updates: u64,
    out: Vec<f64>,
    zero: Vec<f64>,
    source: Vec<f64>,
}

impl Controller {
    /// A fresh controller (episode 0, learning on) whose random draws all come from `seed`.
    pub fn new(config: ControllerConfig, seed: u64) -> Result<Controller, ConfigError> {
        config.validate()?;
        let m = config.agents.len();
        let mut c = Controller {
            sys: System::new(&config),
            rng: ChaCha8Rng::seed_from_u64(seed),
            episode: 0,
            epsilon: 0.0,
            tau: 0.0,
            beta: 0.0,
            learning: config.scheme != Scheme::SourceOnly,
            pending: false,
            rejected: 0,
            updates: 0,
            out: vec![0.0; m],
            zero: vec![0.0; m],
            source: vec![0.0; m],
            config,
        };
        c.set_episode(0);
        Ok(c)
    }

    /// A controller built from a policy file's configuration, weights and episode.
    pub fn from_policy(bytes: &[u8], seed: u64) -> Result<Controller, PolicyError> {
        let file = PolicyFile::decode(bytes)?;
        let mut c = Controller::new(file.config.clone(), seed)
            .map_err(|e| PolicyError::Config(e.to_string()))?;
        c.apply_policy(file)?;
        Ok(c)
    }

    fn set_episode(&mut self, episode: u64) {
        let e = self.config.exploration;
        self.episode = episode;
        self.epsilon = e.decay.value(e.epsilon0, episode);
        self.tau = e.decay.value(e.tau0, episode);
        // Only CoSh and NeASh transfer: for the others beta would report a decay nothing uses.
        self.beta = match self.config.scheme {
            Scheme::CoSh | Scheme::NeASh => e.decay.value(e.beta0, episode),
            Scheme::Ind | Scheme::Crl | Scheme::SourceOnly => 0.0,
        };
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// One control step (see the module doc); rejected inputs give the zero action.
    pub fn step(&mut self, obs: &[f64], rewards: &[f64], end: EpisodeEnd) -> &[f64] {
        if let Err(_e) = self.check(obs, rewards) {
            self.rejected += 1;
            self.pending = false;
            self.sys.clear_traces();
            return &self.zero;
        }
        self.step_checked(obs, rewards, end)
    }

    /// A step that learns nothing (see the module doc); rejected inputs give the zero
    /// action, as in [`step`](Self::step).
    pub fn step_without_update(&mut self, obs: &[f64], rewards: &[f64]) -> &[f64] {
        if self.check(obs, rewards).is_err() {
            self.rejected += 1;
            self.pending = false;
            self.sys.clear_traces();
            return &self.zero;
        }
        self.select(obs);
        if self.pending && self.learning {
            self.sys.hold();
        }
        self.sys.commit();
        self.pending = true;
        &self.out
    }

    /// One control step, or the reason its inputs were rejected (nothing changed then).
    pub fn try_step(
        &mut self,
        obs: &[f64],
        rewards: &[f64],
        end: EpisodeEnd,
    ) -> Result<&[f64], StepError> {
        self.check(obs, rewards)?;
        Ok(self.step_checked(obs, rewards, end))
    }

    fn check(&self, obs: &[f64], rewards: &[f64]) -> Result<(), StepError> {
        let (no, nr) = (self.config.obs_len, self.config.agents.len());
        if obs.len() != no {
            return Err(StepError::ObsLength {
                expected: no,
                found: obs.len(),
            });
        }
        if rewards.len() != nr {
            return Err(StepError::RewardLength {
                expected: nr,
                found: rewards.len(),
            });
        }
        if let Some((index, &value)) = obs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StepError::NonFiniteObs { index, value });
        }
        if let Some((index, &value)) = rewards.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StepError::NonFiniteReward { index, value });
        }
        Ok(())
    }

    fn step_checked(&mut self, obs: &[f64], rewards: &[f64], end: EpisodeEnd) -> &[f64] {
        let learn = self.pending && self.learning;
        match end {
            EpisodeEnd::Terminal if learn => self.learn(rewards, true),
            EpisodeEnd::Truncated if learn => {
                self.select(obs);
                self.learn(rewards, false);
            }
            EpisodeEnd::None => {
                self.select(obs);
                if learn {
                    self.learn(rewards, false);
                }
                self.sys.commit();
                self.pending = true;
                return &self.out;
            }
            _ => {}
        }
        self.set_episode(self.episode + 1);
        self.sys.begin_episode();
        self.pending = false;
        &self.zero
    }

    /// Selects the actions for `obs` into `out` (the source's first, when the scheme has one;
    /// the fixed first action when no pair is pending and the configuration says so).
    fn select(&mut self, obs: &[f64]) {
        if !self.pending && self.config.exploration.first_action == FirstAction::Fixed {
            self.sys.select_first(obs, &mut self.out);
            return;
        }
        if let Some(src) = self
            .config
            .source
            .as_ref()
            .filter(|_| self.config.scheme.needs_source())
        {
            let a = src.action(obs);
            for (s, v) in self.source.iter_mut().zip(a.iter()) {
                *s = *v;
            }
        }
        let ctx = StepCtx {
            scheme: self.config.scheme,
            epsilon: self.epsilon,
            tau: self.tau,
            beta: self.beta,
            exploration: self.config.exploration,
            explore: self.learning || self.config.scheme == Scheme::SourceOnly,
        };
        self.sys
            .select(obs, &self.source, &ctx, &mut self.rng, &mut self.out);
    }

    /// The update of the pending pair (terminal: no bootstrap).
    fn learn(&mut self, rewards: &[f64], terminal: bool) {
        self.sys.learn(rewards, terminal);
        self.updates += 1;
    }

    /// Drops the pending `(s, a)` pair and the traces without an update, and without
    /// ending the episode: for a caller whose loop was interrupted (the robot lost sight of
    /// the ball, or the link was down), so that no update bridges the steps it did not act on.
    pub fn interrupt(&mut self) {
        self.pending = false;
        self.sys.clear_traces();
    }

    /// Switches learning (updates, exploration and transfer) on or off.
    pub fn set_learning(&mut self, on: bool) {
        self.learning = on && self.config.scheme != Scheme::SourceOnly;
    }

    /// True while learning.
    pub fn learning(&self) -> bool {
        self.learning
    }

    /// Episodes completed (the schedules' episode index).
    pub fn episode(&self) -> u64 {
        self.episode
    }

    /// Current exploration probability.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Current softmax temperature (used by [`crate::ExplorationRule::Softmax`] only).
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// Current transfer probability.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Learning updates made (one per step with a pending `(s, a)` while learning).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Steps rejected by [`step`](Self::step) for bad inputs.
    pub fn rejected_steps(&self) -> u64 {
        self.rejected
    }

    /// Q values of every action of learner `unit` (agent, or 0 for CRL) at `obs`; `None` if
    /// there is no such learner or `obs` has the wrong length.
    pub fn q_values(&self, unit: usize, obs: &[f64]) -> Option<Vec<f64>> {
        if obs.len() != self.config.obs_len {
            return None;
        }
        self.sys.q_values(unit, obs)
    }

    /// The weight tables, one per learner (feature-major).
    pub fn weights(&self) -> Vec<&[f64]> {
        self.sys.units.iter().map(|u| u.learner.weights()).collect()
    }

    /// Bytes held by the weights, and by the traces and step buffers.
    pub fn memory_bytes(&self) -> (usize, usize) {
        self.sys.units.iter().fold((0, 0), |(w, t), u| {
            let (a, b) = u.learner.memory_bytes();
            (w + a, t + b + u.buffer_bytes())
        })
    }

    /// The policy file: configuration, weights and episode (see [`crate::policy_file`]).
    pub fn policy_bytes(&self) -> Vec<u8> {
        policy_file::encode_policy(&self.config, self.episode, &self.weights())
    }

    /// Loads a policy's weights and episode into this controller (the configuration stays
    /// this controller's; the file's tables must have the same shapes). Traces and the
    /// pending pair are cleared.
    pub fn load_policy(&mut self, bytes: &[u8]) -> Result<(), PolicyError> {
        let file = PolicyFile::decode(bytes)?;
        self.apply_policy(file)
    }

    fn apply_policy(&mut self, file: PolicyFile) -> Result<(), PolicyError> {
        self.check_shapes(&file.tables)?;
        for (u, t) in self.sys.units.iter_mut().zip(&file.tables) {
            u.learner.set_weights(&t.weights);
        }
        self.set_episode(file.episode);
        self.sys.begin_episode();
        self.pending = false;
        Ok(())
    }

    fn check_shapes(&self, tables: &[policy_file::Table]) -> Result<(), PolicyError> {
        if tables.len() != self.sys.units.len() {
            return Err(PolicyError::Shape {
                what: format!("{} tables, expected {}", tables.len(), self.sys.units.len()),
            });
        }
        for (i, (u, t)) in self.sys.units.iter().zip(tables).enumerate() {
            let want = (u.learner.n_features(), u.learner.n_actions());
            if (t.n_features, t.n_actions) != want {
                return Err(PolicyError::Shape {
                    what: format!(
                        "table {i} is {} x {}, expected {} x {}",
                        t.n_features, t.n_actions, want.0, want.1
                    ),
                });
            }
        }
        Ok(())
    }

    /// Writes [`policy_bytes`](Self::policy_bytes) to `path`.
    pub fn save_policy_file(&self, path: &Path) -> Result<(), PolicyError> {
        std::fs::write(path, self.policy_bytes()).map_err(PolicyError::Io)
    }

    /// Reads `path` and [`load_policy`](Self::load_policy)s it.
    pub fn load_policy_file(&mut self, path: &Path) -> Result<(), PolicyError> {
        let bytes = std::fs::read(path).map_err(PolicyError::Io)?;
        self.load_policy(&bytes)
    }

    /// The full run state: configuration, weights, traces, pending `(s, a)`, schedule,
    /// learning flag, rejection count and the random generator's state.
    pub fn snapshot(&self) -> Vec<u8> {
        let state = RunState {
            learning: self.learning,
            pending: self.pending,
            rejected: self.rejected,
            updates: self.updates,
            rng_seed: self.rng.get_seed(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos(),
            units: self.sys.units.iter().map(|u| u.run_state()).collect(),
        };
        policy_file::encode_snapshot(&self.config, self.episode, &self.weights(), &state)
    }

    /// Replaces the whole controller by a [`snapshot`](Self::snapshot): continuing after a
    /// restore gives the same steps, bit for bit, as continuing the original.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), PolicyError> {
        let (file, state) = policy_file::decode_snapshot(bytes)?;
        let mut c = Controller::new(file.config.clone(), 0)
            .map_err(|e| PolicyError::Config(e.to_string()))?;
        c.check_shapes(&file.tables)?;
        if state.units.len() != c.sys.units.len() {
            return Err(PolicyError::Corrupt(
                "run state does not match the tables".into(),
            ));
        }
        for ((u, t), s) in c.sys.units.iter_mut().zip(&file.tables).zip(&state.units) {
            u.learner.set_weights(&t.weights);
            u.set_run_state(s).map_err(PolicyError::Corrupt)?;
        }
        c.sys.check_shared_pending().map_err(PolicyError::Corrupt)?;
        c.set_episode(file.episode);
        c.learning = state.learning;
        c.pending = state.pending;
        c.rejected = state.rejected;
        c.updates = state.updates;
        c.rng = ChaCha8Rng::from_seed(state.rng_seed);
        c.rng.set_stream(state.rng_stream);
        c.rng.set_word_pos(state.rng_word_pos);
        *self = c;
        Ok(())
    }
}

#[cfg(test)]
#[path = "controller_tests.rs"]
mod tests;
