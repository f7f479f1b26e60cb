//! The controller's parameters, as read from the FMU's variables, and the drl configuration
//! they make.

use std::path::PathBuf;

use drl::presets::{self, FeatureKind, Simulator, SourceQuality};
use drl::schedule::Decay;
use drl::source::{Gains, LinearSource};
use drl::{
    ControllerConfig, DrawSharing, ExplorationRule, FirstAction, NeashExploit, NeashSpread, Scheme,
};

/// Codes of the Integer parameter `draws` (index = code).
pub const DRAWS: [(&str, DrawSharing); 3] = [
    ("synchronized", DrawSharing::Synchronized),
    ("independent", DrawSharing::Independent),
    ("authors", DrawSharing::Authors),
];
/// Codes of the Integer parameter `exploration`.
pub const EXPLORATION: [(&str, ExplorationRule); 2] = [
    ("epsilon-greedy", ExplorationRule::EpsilonGreedy),
    ("softmax", ExplorationRule::Softmax),
];
/// Codes of the Integer parameter `neash_exploit`.
pub const NEASH_EXPLOIT: [(&str, NeashExploit); 2] = [
    ("nearby", NeashExploit::Nearby),
    ("exploration", NeashExploit::Exploration),
];
/// Codes of the Integer parameter `neash_spread`.
pub const NEASH_SPREAD: [(&str, NeashSpread); 2] = [
    ("range-over-rho", NeashSpread::RangeOverRho),
    ("rho", NeashSpread::Rho),
];

/// Codes of the Integer parameter `first_action`.
pub const FIRST_ACTION: [(&str, FirstAction); 2] = [
    ("select", FirstAction::Select),
    ("fixed", FirstAction::Fixed),
];

/// The names of the codes of an Integer choice parameter (`draws`, `exploration`,
/// `neash_exploit`, `neash_spread`, `first_action`), code 0 first; `None` for any other
/// parameter.
pub fn choice_names(param: &str) -> Option<Vec<&'static str>> {
    fn names<T>(t: &[(&'static str, T)]) -> Vec<&'static str> {
        t.iter().map(|c| c.0).collect()
    }
    match param {
        "draws" => Some(names(&DRAWS)),
        "exploration" => Some(names(&EXPLORATION)),
        "neash_exploit" => Some(names(&NEASH_EXPLOIT)),
        "neash_spread" => Some(names(&NEASH_SPREAD)),
        "first_action" => Some(names(&FIRST_ACTION)),
        _ => None,
    }
}

/// The code of `name` for the choice parameter `param` (a scenario may write the name).
pub fn choice_code(param: &str, name: &str) -> Option<i32> {
    let names = choice_names(param)?;
    names.iter().position(|&n| n == name).map(|i| i as i32)
}

/// The choice of code `code` in `table`, or an error naming the parameter and the codes.
pub fn choice<T: Copy>(table: &[(&str, T)], param: &str, code: i32) -> Result<T, String> {
    usize::try_from(code)
        .ok()
        .and_then(|i| table.get(i))
        .map(|c| c.1)
        .ok_or_else(|| format!("{param} = {code} is not one of {}", codes(table)))
}

/// "0 a, 1 b, ...": the codes of a table, for descriptions and errors.
pub fn codes<T>(table: &[(&str, T)]) -> String {
    let items: Vec<String> = table
        .iter()
        .enumerate()
        .map(|(i, c)| format!("{i} {}", c.0))
        .collect();
    items.join(", ")
}

/// The task the controller is set up for (which preset of Table 1 and 2 it starts from).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Task {
    /// Inwalk-kicking.
    Kicking,
    /// Ball-dribbling.
    Dribbling,
    /// 3D mountain car; the four observation inputs carry x, xdot, y, ydot.
    MountainCar3d,
}

impl Task {
    /// Parses the `task` parameter.
    pub fn parse(s: &str) -> Result<Task, String> {
        match s {
            "kicking" => Ok(Task::Kicking),
            "dribbling" => Ok(Task::Dribbling),
            "mountain-car-3d" => Ok(Task::MountainCar3d),
            _ => Err(format!(
                "task \"{s}\" is not one of kicking, dribbling, mountain-car-3d"
            )),
        }
    }
}

/// Parses the `scheme` parameter: the names `--schemes` and summary.json use.
pub fn parse_scheme(s: &str) -> Result<Scheme, String> {
    match s {
        "Ind" => Ok(Scheme::Ind),
        "CoSh" => Ok(Scheme::CoSh),
        "NeASh" => Ok(Scheme::NeASh),
        "CRL" => Ok(Scheme::Crl),
        "Src" => Ok(Scheme::SourceOnly),
        _ => Err(format!(
            "scheme \"{s}\" is not one of Ind, CoSh, NeASh, CRL, Src"
        )),
    }
}

/// Every parameter of the controller FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Task preset.
    pub task: Task,
    /// Learning scheme.
    pub scheme: Scheme,
    /// Source of knowledge: kicking-hq, kicking-lq, dribbling, linear (the gains below), none.
    pub source: String,
    /// Learning rate alpha.
    pub alpha: f64,
    /// Trace decay lambda.
    pub lambda: f64,
    /// Discount gamma.
    pub gamma: f64,
    /// Initial exploration probability.
    pub epsilon0: f64,
    /// Decay factor of epsilon and beta (Eq. 3 with its minus sign).
    pub dec: f64,
    /// Initial transfer probability.
    pub beta0: f64,
    /// NeASh scale factor: sigma up to range / rho.
    pub rho: f64,
    /// maxEpisodes of Eq. 3.
    pub max_episodes: u64,
    /// The paper's per-scheme initial Q (0, 3, -3/gamma) instead of `q0`.
    pub paper_q0: bool,
    /// Initial Q when `paper_q0` is false.
    pub q0: f64,
    /// Which random draws the agents share.
    pub draws: DrawSharing,
    /// Epsilon-greedy or softmax.
    pub exploration: ExplorationRule,
    /// Initial softmax temperature (units of Q).
    pub tau0: f64,
    /// Greedy ties broken at random.
    pub random_ties: bool,
    /// NeASh without transfer: nearby greedy or the exploration rule.
    pub neash_exploit: NeashExploit,
    /// What NeASh's rho means.
    pub neash_spread: NeashSpread,
    /// Traces accumulate the raw RBF activations (the authors' step size).
    pub raw_trace_activations: bool,
    /// The authors' per-episode step factor.
    pub step_ramp: bool,
    /// An episode's first action: selected, or each agent's first (the authors').
    pub first_action: FirstAction,
    /// Eq. 5 gains, row-major over [rho, gamma, phi], for `source = "linear"`.
    pub gains: [[f64; 3]; 3],
    /// Eq. 5 offsets for `source = "linear"`.
    pub offsets: [f64; 3],
    /// A full drl configuration (TOML) that replaces the preset and the values above.
    pub config: String,
    /// Seed of the controller's random generator.
    pub seed: u64,
    /// Learning on (else the greedy policy, frozen).
    pub learning: bool,
    /// Policy file to start from.
    pub policy_in: Option<PathBuf>,
    /// Policy file written at termination.
    pub policy_out: Option<PathBuf>,
}

impl Params {
    /// The drl configuration these parameters describe.
    pub fn controller_config(&self) -> Result<ControllerConfig, String> {
        if !self.config.trim().is_empty() {
            return toml::from_str(&self.config)
                .map_err(|e| format!("parameter config is not a drl configuration: {e}"));
        }
        let quality = match self.source.as_str() {
            "kicking-lq" => SourceQuality::Low,
            _ => SourceQuality::High,
        };
        let mut config = match self.task {
            Task::Kicking => presets::kicking(self.scheme, quality, Simulator::TwoD),
            Task::Dribbling => presets::dribbling(self.scheme, FeatureKind::Rbf),
            Task::MountainCar3d => presets::mountain_car(self.scheme),
        };
        config.source = match (self.task, self.source.as_str()) {
            (Task::Kicking, "kicking-hq") => Some(LinearSource::kicking_hq()),
            (Task::Kicking, "kicking-lq") => Some(LinearSource::kicking_lq()),
            (Task::Dribbling, "dribbling") => Some(LinearSource::dribbling()),
            (Task::MountainCar3d, "none") => None,
            (_, "linear") => Some(LinearSource {
                branches: Vec::new(),
                default: Gains {
                    k: self.gains,
                    offset: self.offsets,
                    ..Gains::default()
                },
                input_clip: None,
            }),
            (_, "none") => None,
            (task, other) => {
                return Err(format!(
                    "source \"{other}\" does not fit task {task:?} (kicking-hq, kicking-lq, \
                     dribbling, linear or none)"
                ))
            }
        };
        let ex = &mut config.exploration;
        ex.draws = self.draws;
        ex.rule = self.exploration;
        ex.tau0 = self.tau0;
        ex.random_ties = self.random_ties;
        ex.neash_exploit = self.neash_exploit;
        ex.neash_spread = self.neash_spread;
        ex.first_action = self.first_action;
        let learner = |s: &mut drl::sarsa::SarsaParams| {
            s.raw_trace_activations = self.raw_trace_activations;
            s.step_ramp = self.step_ramp;
        };
        config.agents.iter_mut().for_each(|a| learner(&mut a.sarsa));
        if let Some(crl) = &mut config.crl {
            learner(&mut crl.sarsa);
        }
        if self.task == Task::MountainCar3d {
            // Fig. 1's learner (alpha 0.2, lambda 0.95, epsilon 0.06 x 0.99 per episode) as
            // the preset has it: the soccer parameters do not carry over.
            return Ok(config);
        }
        let q0 = if self.paper_q0 { None } else { Some(self.q0) };
        let sarsa = |s: &mut drl::sarsa::SarsaParams| {
            s.alpha = self.alpha;
            s.lambda = self.lambda;
            s.gamma = self.gamma;
            if let Some(q) = q0 {
                s.initial_q = q;
            } else if self.scheme == Scheme::CoSh {
                // The authors' CoSh initial Q is -3/gamma: keep it consistent with gamma.
                s.initial_q = -3.0 / self.gamma;
            }
        };
        for agent in &mut config.agents {
            sarsa(&mut agent.sarsa);
            agent.rho = self.rho;
        }
        if let Some(crl) = &mut config.crl {
            sarsa(&mut crl.sarsa);
        }
        let ex = &mut config.exploration;
        ex.epsilon0 = self.epsilon0;
        ex.beta0 = self.beta0;
        ex.decay = Decay::Exponential {
            dec: self.dec,
            max_episodes: self.max_episodes,
        };
        Ok(config)
    }
}
