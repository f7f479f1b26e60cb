//! The controller's configuration: scheme, agents, exploration, source, CRL learner.
//!
//! Every struct is serde with `deny_unknown_fields`, so a scenario TOML file can embed it and
//! a typo is an error rather than a silently ignored key.

use serde::{Deserialize, Serialize};
use shortest::Shortest;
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
    #[serde(rename = "Ind", alias = "ind")]
    Ind,
    /// DRL+CoSh: the source's action with probability beta, else epsilon-greedy.
    #[serde(rename = "CoSh", alias = "cosh")]
    CoSh,
    /// DRL+NeASh (Algorithm 2): a nearby source action with probability beta, else a
    /// nearby greedy action.
    #[serde(rename = "NeASh", alias = "neash")]
    NeASh,
    /// Centralized RL: one learner over the joint action set, epsilon-greedy.
    #[serde(rename = "CRL", alias = "crl")]
    Crl,
    /// The source's actions only, never learning (to measure the sources).
    #[serde(rename = "Src", alias = "source_only")]
    SourceOnly,
}

impl Scheme {
    /// Every scheme, in the order of the FMU's `scheme` Enumeration.
    pub const ALL: [Scheme; 5] = [
        Scheme::Ind,
        Scheme::CoSh,
        Scheme::NeASh,
        Scheme::Crl,
        Scheme::SourceOnly,
    ];

    /// True for the schemes that need a source.
    pub fn needs_source(self) -> bool {
        matches!(self, Scheme::CoSh | Scheme::NeASh | Scheme::SourceOnly)
    }
}

/// Which random draws of a step the agents share (Algorithm 1 lines 15-19, Algorithm 2
/// lines 7-14).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DrawSharing {
    /// One set of draws per step shared by all agents: the transfer draw (and NeASh's
    /// normals) and the exploration draw (the paper's synchronized version).
    #[default]
    Synchronized,
    /// Every agent draws its own (Algorithm 1 line 18, Algorithm 2 lines 11-13).
    Independent,
    /// The authors' code: the transfer draw (CoSh's and NeASh's beta draw, NeASh's normals)
    /// is shared, each agent's exploration draw (epsilon-greedy or softmax) is its own.
    Authors,
}

impl DrawSharing {
    /// Every value, in the order of the FMU's Enumeration.
    pub const ALL: [DrawSharing; 3] = [
        DrawSharing::Synchronized,
        DrawSharing::Independent,
        DrawSharing::Authors,
    ];
}

/// The action-selection rule of the learners when no action is transferred.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExplorationRule {
    /// A uniformly random action with probability epsilon, else greedy (the paper).
    #[default]
    #[serde(alias = "epsilon_greedy")]
    EpsilonGreedy,
    /// Boltzmann: `P(a) = exp(Q(a) / tau) / sum_b exp(Q(b) / tau)` (the authors' 2D
    /// dribbling code, tau0 = 70).
    Softmax,
}

impl ExplorationRule {
    /// Every value, in the order of the FMU's Enumeration.
    pub const ALL: [ExplorationRule; 2] =
        [ExplorationRule::EpsilonGreedy, ExplorationRule::Softmax];
}

/// What NeASh does when it does not transfer (Algorithm 2 lines 2.22-2.28).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeashExploit {
    /// Its own selection: a normal draw around the greedy action with sigma `s beta`
    /// (lines 2.23-2.26; the authors' code).
    #[default]
    Nearby,
    /// "The current RL action selection mechanism" (line 2.28): the [`ExplorationRule`]
    /// with epsilon (or tau) of the schedule.
    Exploration,
}

impl NeashExploit {
    /// Every value, in the order of the FMU's Enumeration.
    pub const ALL: [NeashExploit; 2] = [NeashExploit::Nearby, NeashExploit::Exploration];
}

/// What NeASh's per-agent `rho` means: the spread is `s (1 - beta)` around the source and
/// `s beta` around the greedy action, with `s` as below.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NeashSpread {
    /// `s = range / rho`: rho divides the agent's action range (the authors' aScale;
    /// Table 1's rho = 25 and 16 read this way; larger rho, narrower spread).
    #[default]
    #[serde(alias = "range_over_rho")]
    RangeOverRho,
    /// `s = rho`: rho is a standard deviation in the action's unit (the paper's text,
    /// sigma = rho (1 - beta); rho = 0 turns NeASh into CoSh).
    Rho,
}

impl NeashSpread {
    /// Every value, in the order of the FMU's Enumeration.
    pub const ALL: [NeashSpread; 2] = [NeashSpread::RangeOverRho, NeashSpread::Rho];
}

/// What an episode's first action is (and the first after an interruption, when no
/// `(s, a)` is pending).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FirstAction {
    /// Chosen like every other action (exploration, transfer, greedy).
    #[default]
    Select,
    /// Each agent's first action of its set, with no draw: the authors' code opens every
    /// episode with index 1 (1-based) of each agent, (0, -70, -30) in kicking (reference
    /// data, `hq-grid-trajectories.csv`, step 1).
    Fixed,
}

impl FirstAction {
    /// Every value, in the order of the FMU's Enumeration.
    pub const ALL: [FirstAction; 2] = [FirstAction::Select, FirstAction::Fixed];
}

/// Exploration and transfer schedule and rules, shared by all agents.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorationParams {
    /// Initial exploration probability epsilon0 in [0, 1] (paper: 1; mountain car 0.06).
    pub epsilon0: f64,
    /// Initial transfer probability beta0 in [0, 1] (paper: 1; dribbling NeASh 0.5).
    pub beta0: f64,
    /// Decay of epsilon, beta and tau with the episode index.
    pub decay: Decay,
    /// Which draws the agents share (default synchronized).
    pub draws: DrawSharing,
    /// Epsilon-greedy (default) or softmax.
    pub rule: ExplorationRule,
    /// Initial softmax temperature tau0 > 0, in units of Q (authors' dribbling: 70); used by
    /// [`ExplorationRule::Softmax`] only, decayed like epsilon.
    pub tau0: f64,
    /// Greedy ties go to a uniformly drawn one of the tied actions (default, the authors'
    /// code), else to the lowest index (with all-equal Q that is [0, -70, -30] in kicking).
    pub random_ties: bool,
    /// NeASh without transfer: nearby greedy (default) or the exploration rule.
    pub neash_exploit: NeashExploit,
    /// How NeASh's rho sets its spread (default range / rho).
    pub neash_spread: NeashSpread,
    /// The first action of an episode (default: selected).
    pub first_action: FirstAction,
}

impl Default for ExplorationParams {
    fn default() -> Self {
        Self {
            epsilon0: 1.0,
            beta0: 1.0,
            decay: Decay::default(),
            draws: DrawSharing::Synchronized,
            rule: ExplorationRule::EpsilonGreedy,
            tau0: 70.0,
            random_ties: true,
            neash_exploit: NeashExploit::Nearby,
            neash_spread: NeashSpread::RangeOverRho,
            first_action: FirstAction::Select,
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
    /// NeASh scale factor (the paper's rho): the normal draws have sigma up to `range / rho`
    /// (the authors' aScale; kicking HQ: 25) or up to `rho` in the action's unit, as
    /// [`ExplorationParams::neash_spread`] says. Unused by other schemes.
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
    /// The smallest reward: the 3D mountain car's joint reward in the authors' code, -1 until
    /// every coordinate is at its goal.
    Min,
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
            let rho_ok = match self.exploration.neash_spread {
                NeashSpread::RangeOverRho => a.rho > 0.0,
                NeashSpread::Rho => a.rho >= 0.0,
            };
            if !(a.rho.is_finite() && rho_ok) {
                return Err(fail(format!(
                    "rho must be > 0 (>= 0 with neash_spread = rho), got {}",
                    Shortest(a.rho)
                )));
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
                    "{name} = {} not in [0, 1]",
                    Shortest(v)
                )));
            }
        }
        if !e.decay.is_valid() {
            return Err(ConfigError::Exploration(format!(
                "invalid decay {:?}",
                e.decay
            )));
        }
        if e.rule == ExplorationRule::Softmax && !(e.tau0.is_finite() && e.tau0 > 0.0) {
            return Err(ConfigError::Exploration(format!(
                "softmax needs tau0 > 0, got {}",
                Shortest(e.tau0)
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
