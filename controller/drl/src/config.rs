//! The controller's configuration: scheme, agents, exploration, source, CRL learner.
//!
//! Every struct is serde with `deny_unknown_fields`, so a scenario TOML file can embed it and
//! a typo is an error rather than a silently ignored key.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::actions::{ActionSet, JointActions};
use crate::features::FeatureConfig;
use crate::sarsa::SarsaParams;
use crate::schedule::Decay;
use crate::source::LinearSource;

/// Largest weight table accepted, in f64 entries (2 GiB).
pub const MAX_WEIGHTS: usize = 1 << 28;

/// The learning and action-selection scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Scheme {
    /// DRL-Ind: independent learners, epsilon-greedy.
    #[default]
    #[serde(rename = "ind")]
    Ind,
    /// DRL+CoSh: the source's action with probability beta, else epsilon-greedy.
    #[serde(rename = "cosh")]
    CoSh,
    /// DRL+NeASh (Algorithm 2): a nearby source action with probability beta, else a
    /// nearby greedy action.
    #[serde(rename = "neash")]
    NeASh,
    /// Centralized RL: one learner over the joint action set, epsilon-greedy.
    #[serde(rename = "crl")]
    Crl,
    /// The source's actions only, never learning (to measure the sources).
    #[serde(rename = "source_only")]
    SourceOnly,
}

impl Scheme {
    /// True for the schemes that need a source.
    pub fn needs_source(self) -> bool {
        matches!(self, Scheme::CoSh | Scheme::NeASh | Scheme::SourceOnly)
    }
}

/// Exploration and transfer schedule, shared by all agents.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorationParams {
    /// Initial exploration probability epsilon0 in [0, 1] (paper: 1; mountain car 0.06).
    pub epsilon0: f64,
    /// Initial transfer probability beta0 in [0, 1] (paper: 1; dribbling NeASh 0.5).
    pub beta0: f64,
    /// Decay of both epsilon and beta with the episode index.
    pub decay: Decay,
    /// One uniform draw (and for NeASh one pair of normal draws) shared by all agents per
    /// step (Algorithm 1 line 16, Algorithm 2 lines 8-9); else one per agent.
    pub synchronized: bool,
}

impl Default for ExplorationParams {
    fn default() -> Self {
        Self {
            epsilon0: 1.0,
            beta0: 1.0,
            decay: Decay::default(),
            synchronized: true,
        }
    }
}

/// One decentralized agent: the observation components it sees, its features, actions and
/// learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    /// A name for reports (e.g. "vx").
    pub name: String,
    /// Indices into the observation vector, in the order of the feature axes.
    pub state: Vec<usize>,
    /// Feature map over those components.
    pub features: FeatureConfig,
    /// Discrete actions.
    pub actions: ActionSet,
    /// SARSA(lambda) parameters.
    #[serde(default)]
    pub sarsa: SarsaParams,
    /// NeASh scale factor (the paper's rho, the authors' aScale): the normal draws have
    /// sigma up to `range / rho` (kicking HQ: 25). Unused by other schemes.
    #[serde(default = "default_rho")]
    pub rho: f64,
}

fn default_rho() -> f64 {
    25.0
}

/// How the CRL learner's single reward is made from the per-agent rewards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CrlReward {
    /// Mean of the rewards (equal to the common reward when they agree).
    #[default]
    Mean,
    /// The reward of one agent.
    Agent(usize),
}

/// The centralized learner of [`Scheme::Crl`]; its actions are the product of the agents'.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrlConfig {
    /// Observation indices it sees.
    pub state: Vec<usize>,
    /// Its feature map.
    pub features: FeatureConfig,
    /// Its SARSA(lambda) parameters.
    #[serde(default)]
    pub sarsa: SarsaParams,
    /// Its reward.
    #[serde(default)]
    pub reward: CrlReward,
}

/// Everything a [`crate::Controller`] needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Scheme.
    pub scheme: Scheme,
    /// Length of the observation vector (soccer 4, mountain car 4).
    pub obs_len: usize,
    /// The agents, one per action dimension; rewards come one per agent, in this order.
    pub agents: Vec<AgentConfig>,
    /// Exploration and transfer schedule.
    #[serde(default)]
    pub exploration: ExplorationParams,
    /// Source of knowledge (needed by CoSh, NeASh, SourceOnly); output `m` goes to agent `m`.
    #[serde(default)]
    pub source: Option<LinearSource>,
    /// The centralized learner (needed by Crl).
    #[serde(default)]
    pub crl: Option<CrlConfig>,
}

/// A configuration that cannot be run.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// No agent.
    #[error("the configuration has no agent")]
    NoAgents,
    /// An agent is misconfigured.
    #[error("agent {agent} ({name}): {reason}")]
    Agent {
        /// Agent index.
        agent: usize,
        /// Agent name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The scheme needs a source and none is given, or it is not finite.
    #[error("scheme {scheme:?} needs a finite source")]
    Source {
        /// The scheme.
        scheme: Scheme,
    },
    /// The source has fewer outputs than agents.
    #[error("the linear source has 3 outputs, {agents} agents need one each")]
    SourceOutputs {
        /// Number of agents.
        agents: usize,
    },
    /// Crl without a CRL learner, or a bad one.
    #[error("CRL learner: {0}")]
    Crl(String),
    /// Exploration parameters out of range.
    #[error("exploration: {0}")]
    Exploration(String),
    /// The weight table would be too large.
    #[error("{features} features x {actions} actions exceeds {MAX_WEIGHTS} weights")]
    TooLarge {
        /// Features.
        features: usize,
        /// Actions.
        actions: usize,
    },
}

fn check_learner(
    state: &[usize],
    features: &FeatureConfig,
    sarsa: &SarsaParams,
    obs_len: usize,
    n_actions: usize,
) -> Result<(), String> {
    features.validate()?;
    sarsa.validate()?;
    if state.len() != features.axes().len() {
        return Err(format!(
            "{} state indices for {} axes",
            state.len(),
            features.axes().len()
        ));
    }
    if let Some(&i) = state.iter().find(|&&i| i >= obs_len) {
        return Err(format!("state index {i} >= obs_len {obs_len}"));
    }
    let n = features.n_features().unwrap_or(usize::MAX);
    if !matches!(n.checked_mul(n_actions), Some(w) if w <= MAX_WEIGHTS) {
        return Err(format!(
            "{n} features x {n_actions} actions exceeds {MAX_WEIGHTS} weights"
        ));
    }
    Ok(())
}

impl ControllerConfig {
    /// Checks everything [`crate::Controller::new`] relies on.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.agents.is_empty() {
            return Err(ConfigError::NoAgents);
        }
        for (m, a) in self.agents.iter().enumerate() {
            let fail = |reason: String| ConfigError::Agent {
                agent: m,
                name: a.name.clone(),
                reason,
            };
            if !a.actions.is_valid() {
                return Err(fail(format!("invalid action set {:?}", a.actions)));
            }
            if !(a.rho.is_finite() && a.rho > 0.0) {
                return Err(fail(format!("rho must be > 0, got {}", a.rho)));
            }
            if self.scheme != Scheme::Crl {
                check_learner(
                    &a.state,
                    &a.features,
                    &a.sarsa,
                    self.obs_len,
                    a.actions.count,
                )
                .map_err(fail)?;
            }
        }
        let e = &self.exploration;
        for (name, v) in [("epsilon0", e.epsilon0), ("beta0", e.beta0)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::Exploration(format!(
                    "{name} = {v} not in [0, 1]"
                )));
            }
        }
        if !e.decay.is_valid() {
            return Err(ConfigError::Exploration(format!(
                "invalid decay {:?}",
                e.decay
            )));
        }
        if self.scheme.needs_source() {
            match &self.source {
                Some(s) if s.is_finite() => {}
                _ => {
                    return Err(ConfigError::Source {
                        scheme: self.scheme,
                    })
                }
            }
            if self.agents.len() > 3 {
                return Err(ConfigError::SourceOutputs {
                    agents: self.agents.len(),
                });
            }
        }
        if self.scheme == Scheme::Crl {
            let c = self
                .crl
                .as_ref()
                .ok_or_else(|| ConfigError::Crl("missing".into()))?;
            let sets: Vec<ActionSet> = self.agents.iter().map(|a| a.actions).collect();
            let joint = JointActions::new(&sets)
                .ok_or_else(|| ConfigError::Crl("joint set overflows".into()))?;
            check_learner(&c.state, &c.features, &c.sarsa, self.obs_len, joint.len())
                .map_err(ConfigError::Crl)?;
            if let CrlReward::Agent(i) = c.reward {
                if i >= self.agents.len() {
                    return Err(ConfigError::Crl(format!(
                        "reward of agent {i} does not exist"
                    )));
                }
            }
        }
        Ok(())
    }
}
