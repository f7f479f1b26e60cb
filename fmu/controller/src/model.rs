//! The [`fmi2::Model`] implementation: the variable table, parameters in, one controller step
//! per communication step.

use std::path::PathBuf;

use drl::{Controller, EpisodeEnd};
use fmi2::{
    DefaultExperiment, Environment, Model, ModelInfo, StepError, Values, Variability, Variable,
};

use crate::params::{
    choice, codes, parse_scheme, Params, Task, DRAWS as DRAW_CODES, EXPLORATION as RULE_CODES,
    FIRST_ACTION as FIRST_CODES, NEASH_EXPLOIT as EXPLOIT_CODES, NEASH_SPREAD as SPREAD_CODES,
};
use crate::telemetry::{StepInfo, Tally, Telemetry};
use crate::vr::*;

/// The `DrlController` FMU model.
pub struct ControllerModel {
    controller: Controller,
    policy_out: Option<PathBuf>,
    telemetry: Option<Telemetry>,
}

fn real_in(name: &str, vr: fmi2::RealRef, unit: &str, description: &str) -> Variable {
    Variable::real(name, vr.0)
        .input()
        .variability(Variability::Discrete)
        .unit(unit)
        .description(description)
}

fn real_out(name: &str, vr: fmi2::RealRef, unit: &str, description: &str) -> Variable {
    Variable::real(name, vr.0)
        .output()
        .variability(Variability::Discrete)
        .unit(unit)
        .description(description)
}

fn real_param(name: &str, vr: fmi2::RealRef, start: f64, description: &str) -> Variable {
    Variable::real(name, vr.0)
        .parameter()
        .start(start)
        .description(description)
}

/// An Integer parameter with documented codes (0 first), bounded to them.
fn choice_param<T>(
    name: &str,
    vr: fmi2::IntegerRef,
    table: &[(&str, T)],
    description: &str,
) -> Variable {
    Variable::integer(name, vr.0)
        .parameter()
        .start(0)
        .min(0.0)
        .max((table.len() - 1) as f64)
        .description(&format!("{description}: {}", codes(table)))
}

/// The smallest positive double: as a `min` it says "greater than 0" exactly, which is what
/// the learner accepts for alpha and rho (FMI 2.0 has no exclusive bounds).
const SMALLEST_POSITIVE: f64 = 5e-324;

const GAIN_NAMES: [&str; 9] = [
    "k_vx_rho",
    "k_vx_gamma",
    "k_vx_phi",
    "k_vy_rho",
    "k_vy_gamma",
    "k_vy_phi",
    "k_vtheta_rho",
    "k_vtheta_gamma",
    "k_vtheta_phi",
];
/// The kicking low-quality source: vy = -0.1 phi, vtheta = gamma.
const GAIN_STARTS: [f64; 9] = [0.0, 0.0, 0.0, 0.0, 0.0, -0.1, 0.0, 1.0, 0.0];
const OFFSET_NAMES: [&str; 3] = ["offset_vx", "offset_vy", "offset_vtheta"];
const OFFSET_STARTS: [f64; 3] = [120.0, 0.0, 0.0];

fn read_params(v: &Values) -> Result<Params, String> {
    let path = |s: &str| (!s.is_empty()).then(|| PathBuf::from(s));
    let seed = v.integer(SEED);
    let max_episodes = v.integer(MAX_EPISODES);
    if max_episodes < 1 {
        return Err(format!(
            "max_episodes must be at least 1, not {max_episodes}"
        ));
    }
    Ok(Params {
        task: Task::parse(v.item(TASK))?,
        scheme: parse_scheme(v.item(SCHEME))?,
        source: v.item(SOURCE).to_owned(),
        alpha: v.real(ALPHA),
        lambda: v.real(LAMBDA),
        gamma: v.real(DISCOUNT),
        epsilon0: v.real(EPSILON0),
        dec: v.real(DEC),
        beta0: v.real(BETA0),
        rho: v.real(NEASH_RHO),
        max_episodes: max_episodes as u64,
        paper_q0: v.boolean(PAPER_Q0),
        q0: v.real(Q0),
        draws: choice(&DRAW_CODES, "draws", v.integer(DRAWS))?,
        exploration: choice(&RULE_CODES, "exploration", v.integer(EXPLORATION))?,
        tau0: v.real(TAU0),
        random_ties: v.boolean(RANDOM_TIES),
        neash_exploit: choice(&EXPLOIT_CODES, "neash_exploit", v.integer(NEASH_EXPLOIT))?,
        neash_spread: choice(&SPREAD_CODES, "neash_spread", v.integer(NEASH_SPREAD))?,
        raw_trace_activations: v.boolean(RAW_TRACE_ACTIVATIONS),
        step_ramp: v.boolean(STEP_RAMP),
        first_action: choice(&FIRST_CODES, "first_action", v.integer(FIRST_ACTION))?,
        gains: [0, 1, 2].map(|i| [0, 1, 2].map(|j| v.real(GAINS[3 * i + j]))),
        offsets: OFFSETS.map(|h| v.real(h)),
        config: v.string(CONFIG).to_owned(),
        seed: seed as u32 as u64,
        learning: v.boolean(LEARNING),
        policy_in: path(v.string(POLICY_IN)),
        policy_out: path(v.string(POLICY_OUT)),
    })
}

impl ControllerModel {
    /// The controller the parameters in `v` describe, and the policy file to write at the
    /// end; `with_policy` loads `policy_in` (a restored FMU state brings its own weights).
    fn build_controller(
        v: &Values,
        with_policy: bool,
    ) -> Result<(Controller, Option<PathBuf>), String> {
        let params = read_params(v)?;
        let config = params.controller_config()?;
        let mut controller =
            Controller::new(config, params.seed).map_err(|e| format!("configuration: {e}"))?;
        if let (true, Some(path)) = (with_policy, &params.policy_in) {
            controller
                .load_policy_file(path)
                .map_err(|e| format!("policy_in {}: {e}", path.display()))?;
        }
        controller.set_learning(params.learning);
        Ok((controller, params.policy_out))
    }

    /// The telemetry session, if the `telemetry` parameter asks for one: opened once per
    /// instance (at initialization, or at a restore into an instance that had no model).
    fn open_telemetry(v: &Values) -> Result<Option<Telemetry>, String> {
        if !v.boolean(TELEMETRY) {
            return Ok(None);
        }
        let run = v.string(RUN_ID);
        let decimation = v.integer(TELEMETRY_DECIMATION).max(1) as u32;
        let config =
            (!v.string(ZENOH_CONFIG).is_empty()).then(|| PathBuf::from(v.string(ZENOH_CONFIG)));
        Telemetry::open(run, v.item(SCHEME), decimation, config).map(Some)
    }

    /// Splits an FMU state into the controller's snapshot and the telemetry tally.
    fn split_state(bytes: &[u8]) -> Result<(&[u8], Tally), String> {
        let at = bytes
            .len()
            .checked_sub(16)
            .ok_or_else(|| format!("FMU state: {} bytes, too short", bytes.len()))?;
        let (snapshot, tally) = bytes.split_at(at);
        Ok((
            snapshot,
            Tally::from_bytes(tally.try_into().expect("16 bytes")),
        ))
    }

    fn write_outputs(&self, v: &mut Values, action: [f64; 3]) {
        v.set_real(VX, action[0]);
        v.set_real(VY, action[1]);
        v.set_real(VTHETA, action[2]);
        v.set_real(EPSILON, self.controller.epsilon());
        v.set_real(BETA, self.controller.beta());
        v.set_integer(
            EPISODE,
            self.controller.episode().min(i32::MAX as u64) as i32,
        );
        v.set_integer(
            UPDATES,
            self.controller.updates().min(i32::MAX as u64) as i32,
        );
        v.set_integer(
            REJECTED,
            self.controller.rejected_steps().min(i32::MAX as u64) as i32,
        );
    }
}

impl Model for ControllerModel {
    fn info() -> ModelInfo {
        ModelInfo {
            name: "DrlController".into(),
            identifier: "DrlController".into(),
            guid: "{5b0d3c52-8f1e-4c7a-9a41-6d2e0b7f3a11}".into(),
            description: "Decentralized SARSA(lambda) walk controller for a NAO (DRL-Ind, \
                          DRL+CoSh, DRL+NeASh, CRL), after Leottau et al. 2019"
                .into(),
            author: "naodrl".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            generation_tool: "naodrl".into(),
            default_experiment: Some(DefaultExperiment {
                start_time: 0.0,
                stop_time: 60.0,
                step_size: 0.2,
            }),
        }
    }

    fn variables() -> Vec<Variable> {
        let mut vars = vec![
            real_in("rho", RHO, "mm", "robot-ball distance (mountain car: x)"),
            real_in("gamma", GAMMA, "deg", "ball bearing in the robot frame (mountain car: xdot)"),
            real_in("phi", PHI, "deg", "robot-ball-target angle, 0 when aligned (mountain car: y)"),
            real_in("psi", PSI, "mm", "ball-target distance (mountain car: ydot)"),
            real_in("reward_x", REWARD_X, "1", "reward of the vx agent"),
            real_in("reward_y", REWARD_Y, "1", "reward of the vy agent"),
            real_in("reward_theta", REWARD_THETA, "1", "reward of the vtheta agent"),
            Variable::boolean("done", DONE.0)
                .input()
                .description("the plant's episode ended: last update, then a new episode"),
            Variable::boolean("truncated", TRUNCATED.0)
                .input()
                .description("read with done: the episode was truncated (the last update bootstraps on discount Q(s', a')); false: a terminal state (no bootstrap)"),
            Variable::boolean("rolling", ROLLING.0)
                .input()
                .description("the plant's kicked ball is rolling (the authors' roll-out): an action is chosen, nothing is learned"),
            real_out("vx", VX, "mm/s", "forward speed command (mountain car: fx)"),
            real_out("vy", VY, "mm/s", "sideways speed command (mountain car: fy)"),
            real_out("vtheta", VTHETA, "deg/s", "turn rate command"),
            real_out("epsilon", EPSILON, "1", "exploration probability of this episode"),
            real_out("beta", BETA, "1", "transfer probability of this episode"),
            Variable::integer("episode", EPISODE.0)
                .output()
                .description("completed episodes"),
            Variable::integer("updates", UPDATES.0)
                .output()
                .description("SARSA(lambda) updates made"),
            Variable::integer("rejected", REJECTED.0)
                .output()
                .description("steps rejected for non-finite inputs (zero command, no update)"),
            Variable::enumeration("task", TASK.0, "Task", &TASKS)
                .parameter()
                .start_item("kicking")
                .description("task preset: kicking, dribbling, mountain-car-3d"),
            Variable::enumeration("scheme", SCHEME.0, "Scheme", &SCHEMES)
                .parameter()
                .start_item("Ind")
                .description("Ind, CoSh, NeASh, CRL or Src (the source alone)"),
            Variable::enumeration("source", SOURCE.0, "Source", &SOURCES)
                .parameter()
                .start_item("kicking-hq")
                .description("source of knowledge: kicking-hq, kicking-lq, dribbling, linear (the k_* gains), none"),
            real_param("alpha", ALPHA, 0.2, "learning rate (0 < alpha <= 1)")
                .min(SMALLEST_POSITIVE)
                .max(1.0),
            real_param("lambda", LAMBDA, 0.9, "eligibility trace decay").min(0.0).max(1.0),
            real_param("discount", DISCOUNT, 0.99, "discount factor (the paper's gamma)")
                .min(0.0)
                .max(1.0),
            real_param("epsilon0", EPSILON0, 1.0, "initial exploration probability")
                .min(0.0)
                .max(1.0),
            real_param("dec", DEC, 30.0, "decay factor: epsilon = epsilon0 exp(-dec episode / max_episodes)")
                .min(0.0),
            real_param("beta0", BETA0, 1.0, "initial transfer probability (CoSh, NeASh)")
                .min(0.0)
                .max(1.0),
            real_param("neash_rho", NEASH_RHO, 25.0, "NeASh scale factor: sigma up to range / rho (neash_spread = 0) or rho (neash_spread = 1)")
                .min(0.0),
            real_param("q0", Q0, 0.0, "initial Q when paper_q0 is false"),
            real_param("tau0", TAU0, 70.0, "initial softmax temperature in units of Q, decayed like epsilon (exploration = softmax)")
                .min(0.0),
            Variable::integer("max_episodes", MAX_EPISODES.0)
                .parameter()
                .start(2000)
                .min(1.0)
                .description("maxEpisodes of the decay"),
            Variable::integer("seed", SEED.0)
                .parameter()
                .start(1)
                .description("seed of the controller's random generator"),
            Variable::boolean("learning", LEARNING.0)
                .parameter()
                .start(true)
                .description("learn (else act greedily on a frozen policy)"),
            Variable::boolean("paper_q0", PAPER_Q0.0)
                .parameter()
                .start(true)
                .description("initial Q of the authors: 0 Ind, 3 NeASh, -3/gamma CoSh"),
            Variable::boolean("random_ties", RANDOM_TIES.0)
                .parameter()
                .start(true)
                .description("greedy ties go to a random one of the tied actions (else the lowest index)"),
            Variable::boolean("raw_trace_activations", RAW_TRACE_ACTIVATIONS.0)
                .parameter()
                .start(false)
                .description("traces accumulate the raw RBF activations while Q is the normalised sum (the authors' step size)"),
            Variable::boolean("step_ramp", STEP_RAMP.0)
                .parameter()
                .start(false)
                .description("scale the k-th update of an episode by a factor from 1/n_actions halving its distance to 1 each step (the authors' code)"),
            choice_param("first_action", FIRST_ACTION, &FIRST_CODES, "an episode's first action: select (as any other), or fixed (each agent's first, the authors' code)"),
            choice_param("draws", DRAWS, &DRAW_CODES, "random draws shared by the agents: synchronized all, independent none, authors the transfer draws only"),
            choice_param("exploration", EXPLORATION, &RULE_CODES, "exploration rule"),
            choice_param("neash_exploit", NEASH_EXPLOIT, &EXPLOIT_CODES, "NeASh without transfer: nearby greedy, or the exploration rule (Algorithm 2 line 2.28)"),
            choice_param("neash_spread", NEASH_SPREAD, &SPREAD_CODES, "NeASh spread s (1 - beta): s = range / neash_rho (authors), or s = neash_rho in action units (paper text)"),
            Variable::string("policy_in", POLICY_IN.0)
                .parameter()
                .description("policy file to start from (empty: fresh weights)"),
            Variable::string("policy_out", POLICY_OUT.0)
                .parameter()
                .description("policy file written at fmi2Terminate (empty: none)"),
            Variable::boolean("telemetry", TELEMETRY.0)
                .parameter()
                .start(false)
                .description("publish per-step telemetry and episode summaries on zenoh"),
            Variable::integer("telemetry_decimation", TELEMETRY_DECIMATION.0)
                .parameter()
                .start(10)
                .min(1.0)
                .description("publish every Nth step's telemetry"),
            Variable::string("run_id", RUN_ID.0)
                .parameter()
                .start("DrlController")
                .description("run id of the keys naodrl/run/<run_id>/telemetry and /controller"),
            Variable::string("zenoh_config", ZENOH_CONFIG.0)
                .parameter()
                .description("zenoh JSON5 config file (empty: peer on loopback, tcp/127.0.0.1:7447)"),
            Variable::string("config", CONFIG.0)
                .parameter()
                .description("a whole drl ControllerConfig as TOML; replaces the preset and the parameters above"),
        ];
        for (i, name) in GAIN_NAMES.iter().enumerate() {
            vars.push(real_param(
                name,
                GAINS[i],
                GAIN_STARTS[i],
                "Eq. 5 gain for source = linear",
            ));
        }
        for (i, name) in OFFSET_NAMES.iter().enumerate() {
            vars.push(
                real_param(
                    name,
                    OFFSETS[i],
                    OFFSET_STARTS[i],
                    "Eq. 5 offset for source = linear",
                )
                .unit(if i == 2 { "deg/s" } else { "mm/s" }),
            );
        }
        vars
    }

    fn new(values: &mut Values, _env: &Environment) -> Result<Self, String> {
        let (controller, policy_out) = ControllerModel::build_controller(values, true)?;
        let model = ControllerModel {
            controller,
            policy_out,
            telemetry: ControllerModel::open_telemetry(values)?,
        };
        model.write_outputs(values, [0.0; 3]);
        Ok(model)
    }

    fn do_step(&mut self, v: &mut Values, _time: f64, _step: f64) -> Result<(), StepError> {
        let obs = [v.real(RHO), v.real(GAMMA), v.real(PHI), v.real(PSI)];
        let n = self.controller.config().agents.len();
        let rewards = [v.real(REWARD_X), v.real(REWARD_Y), v.real(REWARD_THETA)];
        let done = v.boolean(DONE);
        let end = EpisodeEnd::from_flags(done, v.boolean(TRUNCATED));
        // Non-finite inputs cannot arrive through the glue (it refuses NaN at fmi2SetReal);
        // the controller still guards itself and counts a rejection in `rejected`.
        // Epsilon and beta of this step: a done step moves them on to the next episode's.
        let (epsilon, beta) = (self.controller.epsilon(), self.controller.beta());
        let episode = self.controller.episode();
        let a = if v.boolean(ROLLING) && !done {
            self.controller.step_without_update(&obs, &rewards[..n])
        } else {
            self.controller.step(&obs, &rewards[..n], end)
        };
        let mut action = [0.0; 3];
        action[..a.len()].copy_from_slice(a);
        if let Some(t) = self.telemetry.as_mut() {
            t.step(&StepInfo {
                episode,
                obs: &obs,
                action: &action[..n],
                rewards: &rewards[..n],
                done: end.is_end(),
                epsilon,
                beta,
                updates: self.controller.updates(),
                rejected: self.controller.rejected_steps(),
            });
        }
        self.write_outputs(v, action);
        Ok(())
    }

    fn terminate(&mut self, _values: &Values) -> Result<(), String> {
        match &self.policy_out {
            Some(path) => self
                .controller
                .save_policy_file(path)
                .map_err(|e| format!("policy_out {}: {e}", path.display())),
            None => Ok(()),
        }
    }

    // One decision per communication point, whatever its length: the step size only sets
    // when the next observation comes.
    const CAPABILITIES: fmi2::Capabilities = fmi2::Capabilities {
        variable_step_size: true,
        get_and_set_state: true,
        serialize_state: true,
        only_one_instance_per_process: false,
    };

    fn save(&self) -> Result<Vec<u8>, String> {
        let tally = self
            .telemetry
            .as_ref()
            .map(Telemetry::tally)
            .unwrap_or_default();
        let mut bytes = self.controller.snapshot();
        bytes.extend_from_slice(&tally.to_bytes());
        Ok(bytes)
    }

    fn load(values: &Values, _env: &Environment, bytes: &[u8]) -> Result<Self, String> {
        let (snapshot, tally) = ControllerModel::split_state(bytes)?;
        let (mut controller, policy_out) = ControllerModel::build_controller(values, false)?;
        controller
            .restore(snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        let mut telemetry = ControllerModel::open_telemetry(values)?;
        if let Some(t) = telemetry.as_mut() {
            t.restore(tally);
        }
        Ok(ControllerModel {
            controller,
            policy_out,
            telemetry,
        })
    }

    /// Restores the controller and the episode's tally, and keeps the telemetry session:
    /// it is the instance's, not part of its state, and a second one must not be opened
    /// while the first lives.
    fn restore(&mut self, values: &Values, _env: &Environment, bytes: &[u8]) -> Result<(), String> {
        let (snapshot, tally) = ControllerModel::split_state(bytes)?;
        let (mut controller, policy_out) = ControllerModel::build_controller(values, false)?;
        controller
            .restore(snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        self.controller = controller;
        self.policy_out = policy_out;
        if let Some(t) = self.telemetry.as_mut() {
            t.restore(tally);
        }
        Ok(())
    }
}
