//! The controller's table: one [`fmi2::Row`] per variable, each parameter with the field of
//! [`Settings`] (the drl configuration and the instance's own settings) it sets and reads.
//!
//! Precedence, lowest first: the preset that `task`, `scheme` and `source` choose (Tables 1
//! and 2 in [`drl::presets`]); the `config` string, which replaces that preset whole; every
//! other parameter the master set. A parameter the master did not set keeps what lies under
//! it, so a scheme's Table 1 values are what a scenario that names nothing runs with.

use std::path::PathBuf;

use drl::sarsa::SarsaParams;
use drl::{DrawSharing, ExplorationRule, FirstAction, NeashExploit, NeashSpread, Scheme};
use fmi2::{Row, Table, Values, Variable};
use serde::Serialize;

use crate::settings::{items, Settings, Source};
use crate::vr::*;
use nao_plant::Task;

thread_local! {
    /// The table, built once per thread (its rows hold closures).
    static TABLE: Table<Settings> = table();
}

/// Sets in `s` every parameter the master set in `v` (see the module doc).
pub(crate) fn apply(v: &Values, s: &mut Settings) -> Result<(), String> {
    TABLE.with(|t| t.apply(v, s))
}

/// The controller's variables, as [`fmi2::Model::variables`] gives them.
pub fn variables() -> Vec<Variable> {
    TABLE.with(Table::variables)
}

/// The value a parameter runs with under `settings` when the master does not set it.
pub fn value_of(name_: &str, settings: &Settings) -> Option<fmi2::Start> {
    TABLE.with(|t| t.row(name_).and_then(|r| r.get(settings)))
}

/// The smallest positive double: as a `min` it says "greater than 0" exactly, which is what
/// the learner accepts for alpha and rho (FMI 2.0 has no exclusive bounds).
const SMALLEST_POSITIVE: f64 = 5e-324;

fn ok<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    Ok(f())
}

/// A Real parameter over every learner's SARSA parameters.
fn sarsa_real(
    name: &str,
    vr: u32,
    d: &str,
    get: fn(&SarsaParams) -> f64,
    set: fn(&mut SarsaParams, f64),
) -> Row<Settings> {
    Row::real(
        Variable::real(name, vr).parameter().description(d),
        move |s: &Settings| s.learner().map(get),
        move |s, x| ok(|| s.learners().for_each(|l| set(l, x))),
    )
}

/// A Boolean parameter over every learner's SARSA parameters.
fn sarsa_switch(
    name: &str,
    vr: u32,
    d: &str,
    get: fn(&SarsaParams) -> bool,
    set: fn(&mut SarsaParams, bool),
) -> Row<Settings> {
    Row::boolean(
        Variable::boolean(name, vr).parameter().description(d),
        move |s: &Settings| s.learner().map(get),
        move |s, x| ok(|| s.learners().for_each(|l| set(l, x))),
    )
}

/// An Enumeration parameter over a choice of the exploration parameters.
fn exploration_choice<T: Serialize + Copy + PartialEq + Send + Sync + 'static>(
    name: &str,
    vr: u32,
    type_name: &str,
    all: &[T],
    d: &str,
    field: fn(&mut drl::ExplorationParams) -> &mut T,
) -> Row<Settings> {
    Row::choice(
        name,
        vr,
        type_name,
        items(all),
        move |s: &Settings| Some(*field(&mut s.config.exploration.clone())),
        move |s, x| ok(|| *field(&mut s.config.exploration) = x),
    )
    .with(|v| v.description(d))
}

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
const OFFSET_NAMES: [&str; 3] = ["offset_vx", "offset_vy", "offset_vtheta"];

fn path(s: String) -> Option<PathBuf> {
    (!s.is_empty()).then(|| PathBuf::from(s))
}

fn shown(p: &Option<PathBuf>) -> Option<String> {
    Some(
        p.as_ref()
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_default(),
    )
}

fn table() -> Table<Settings> {
    let ex = |s: &Settings| s.config.exploration;
    let mut rows = vec![
        Row::real_input("rho", RHO, "mm", "robot-ball distance (mountain car: x)"),
        Row::real_input(
            "gamma",
            GAMMA,
            "deg",
            "ball bearing in the robot frame (mountain car: xdot)",
        ),
        Row::real_input(
            "phi",
            PHI,
            "deg",
            "robot-ball-target angle, 0 when aligned (mountain car: y)",
        ),
        Row::real_input(
            "psi",
            PSI,
            "mm",
            "ball-target distance (mountain car: ydot)",
        ),
        Row::real_input("reward_x", REWARD_X, "1", "reward of the vx agent"),
        Row::real_input("reward_y", REWARD_Y, "1", "reward of the vy agent"),
        Row::real_input(
            "reward_theta",
            REWARD_THETA,
            "1",
            "reward of the vtheta agent",
        ),
        Row::plain(
            Variable::boolean("done", DONE.0)
                .input()
                .description("the plant's episode ended: last update, then a new episode"),
        ),
        Row::plain(
            Variable::boolean("truncated", TRUNCATED.0)
                .input()
                .description(
                    "read with done: the episode was truncated (the last update bootstraps on \
             discount Q(s', a')); false: a terminal state (no bootstrap)",
                ),
        ),
        Row::plain(Variable::boolean("rolling", ROLLING.0).input().description(
            "the plant's kicked ball is rolling (the authors' roll-out): an action is chosen, \
             nothing is learned",
        )),
        Row::real_output("vx", VX, "mm/s", "forward speed command (mountain car: fx)"),
        Row::real_output(
            "vy",
            VY,
            "mm/s",
            "sideways speed command (mountain car: fy)",
        ),
        Row::real_output("vtheta", VTHETA, "deg/s", "turn rate command"),
        Row::real_output(
            "epsilon",
            EPSILON,
            "1",
            "exploration probability of this episode",
        ),
        Row::real_output(
            "beta",
            BETA,
            "1",
            "transfer probability of this episode (CoSh, NeASh; 0 for the schemes that share \
             nothing)",
        ),
        Row::plain(
            Variable::integer("episode", EPISODE.0)
                .output()
                .description("completed episodes"),
        ),
        Row::plain(
            Variable::integer("updates", UPDATES.0)
                .output()
                .description("SARSA(lambda) updates made"),
        ),
        Row::plain(
            Variable::integer("rejected", REJECTED.0)
                .output()
                .description("steps rejected for non-finite inputs (zero command, no update)"),
        ),
        Row::choice(
            "task",
            TASK.0,
            "Task",
            items(&Task::ALL),
            |s: &Settings| Some(s.task),
            |s, t| match t == s.task {
                true => Ok(()),
                false => Err("the task chooses the preset, it cannot change it".into()),
            },
        )
        .with(|v| v.description("the preset's task (Tables 1 and 2)")),
        Row::choice(
            "scheme",
            SCHEME.0,
            "Scheme",
            items(&Scheme::ALL),
            |s: &Settings| Some(s.config.scheme),
            |s, x| ok(|| s.config.scheme = x),
        )
        .with(|v| {
            v.description(
                "the preset's scheme (Table 1's row), and the scheme over a config string: Ind, \
                 CoSh, NeASh, CRL or Src (the source alone)",
            )
        }),
        Row::choice(
            "source",
            SOURCE.0,
            "Source",
            items(&Source::ALL),
            |s: &Settings| Some(s.source),
            |s, x| {
                s.config.source = x.for_task(s.task)?;
                s.source = x;
                Ok(())
            },
        )
        .with(|v| {
            v.description(
                "the source of knowledge, and the preset's Table 1 row for kicking (SrcHQ or \
                 SrcLQ): kicking-hq, kicking-lq, dribbling, linear (the k_* gains), none",
            )
        }),
        Row::real(
            Variable::real("alpha", 12)
                .parameter()
                .min(SMALLEST_POSITIVE)
                .max(1.0)
                .description("learning rate (0 < alpha <= 1)"),
            |s: &Settings| s.learner().map(|l| l.alpha),
            |s, x| ok(|| s.learners().for_each(|l| l.alpha = x)),
        ),
        sarsa_real(
            "lambda",
            13,
            "eligibility trace decay",
            |l| l.lambda,
            |l, x| l.lambda = x,
        )
        .with(|v| v.min(0.0).max(1.0)),
        sarsa_real(
            "discount",
            14,
            "discount factor (the paper's gamma)",
            |l| l.gamma,
            |l, x| l.gamma = x,
        )
        .with(|v| v.min(0.0).max(1.0)),
        Row::real(
            Variable::real("epsilon0", 15)
                .parameter()
                .min(0.0)
                .max(1.0)
                .description("initial exploration probability"),
            move |s: &Settings| Some(ex(s).epsilon0),
            |s, x| ok(|| s.config.exploration.epsilon0 = x),
        ),
        Row::real(
            Variable::real("dec", 16).parameter().min(0.0).description(
                "decay factor: epsilon = epsilon0 exp(-dec episode / max_episodes); unset: \
                 the scheme's Table 1 value",
            ),
            |s: &Settings| s.exponential().map(|(d, _)| d),
            |s, x| s.decay(|dec, _| *dec = x),
        ),
        Row::real(
            Variable::real("beta0", 17)
                .parameter()
                .min(0.0)
                .max(1.0)
                .description("initial transfer probability (CoSh, NeASh)"),
            move |s: &Settings| Some(ex(s).beta0),
            |s, x| ok(|| s.config.exploration.beta0 = x),
        ),
        Row::real(
            Variable::real("neash_rho", 18)
                .parameter()
                .min(0.0)
                .description(
                    "NeASh scale factor: sigma up to range / rho (neash_spread = range-over-rho) \
                 or rho (neash_spread = rho); unset: the scheme's Table 1 value",
                ),
            |s: &Settings| s.config.agents.first().map(|a| a.rho),
            |s, x| ok(|| s.config.agents.iter_mut().for_each(|a| a.rho = x)),
        ),
        Row::boolean(
            Variable::boolean("paper_q0", 2).parameter().description(
                "true: the authors' initial Q at this discount (0 Ind, 3 NeASh, -3/gamma CoSh); \
                 false: q0 (the presets start from the authors' at discount 0.99)",
            ),
            |s: &Settings| {
                let l = s.learner()?;
                Some(l.initial_q == s.paper_q0(l.gamma))
            },
            |s, on| {
                let q = match (on, s.learner()) {
                    (true, Some(l)) => s.paper_q0(l.gamma),
                    _ => 0.0,
                };
                ok(|| s.learners().for_each(|l| l.initial_q = q))
            },
        ),
        sarsa_real(
            "q0",
            19,
            "initial Q of every learner (over paper_q0)",
            |l| l.initial_q,
            |l, x| l.initial_q = x,
        ),
        Row::real(
            Variable::real("tau0", 32).parameter().min(0.0).description(
                "initial softmax temperature in units of Q, decayed like epsilon (exploration \
                 = softmax)",
            ),
            move |s: &Settings| Some(ex(s).tau0),
            |s, x| ok(|| s.config.exploration.tau0 = x),
        ),
        Row::integer(
            Variable::integer("max_episodes", 3)
                .parameter()
                .min(1.0)
                .description("maxEpisodes of the exponential decay (no effect on another)"),
            |s: &Settings| s.exponential().and_then(|(_, m)| i32::try_from(m).ok()),
            |s, m| {
                let m = u64::try_from(m).map_err(|_| format!("{m} is negative"))?;
                let _ = s.decay(|_, max| *max = m);
                Ok(())
            },
        ),
        Row::integer(
            Variable::integer("seed", 4)
                .parameter()
                .description("seed of the controller's random generator"),
            |s: &Settings| Some(s.seed as u32 as i32),
            |s, x| ok(|| s.seed = u64::from(x as u32)),
        ),
        Row::boolean(
            Variable::boolean("learning", 1)
                .parameter()
                .description("learn (else act greedily on a frozen policy)"),
            |s: &Settings| Some(s.learning),
            |s, x| ok(|| s.learning = x),
        ),
        Row::boolean(
            Variable::boolean("random_ties", 3).parameter().description(
                "greedy ties go to a random one of the tied actions (else the lowest index)",
            ),
            move |s: &Settings| Some(ex(s).random_ties),
            |s, x| ok(|| s.config.exploration.random_ties = x),
        ),
        sarsa_switch(
            "raw_trace_activations",
            6,
            "traces accumulate the raw RBF activations while Q is the normalised sum (the \
             authors' step size)",
            |l| l.raw_trace_activations,
            |l, x| l.raw_trace_activations = x,
        ),
        sarsa_switch(
            "step_ramp",
            7,
            "scale the k-th update of an episode by a factor from 1/n_actions halving its \
             distance to 1 each step (the authors' code)",
            |l| l.step_ramp,
            |l, x| l.step_ramp = x,
        ),
        exploration_choice(
            "first_action",
            10,
            "FirstAction",
            &FirstAction::ALL,
            "an episode's first action: select (as any other), or fixed (each agent's first, \
             the authors' code)",
            |e| &mut e.first_action,
        ),
        exploration_choice(
            "draws",
            6,
            "DrawSharing",
            &DrawSharing::ALL,
            "random draws shared by the agents: synchronized all, independent none, authors \
             the transfer draws only",
            |e| &mut e.draws,
        ),
        exploration_choice(
            "exploration",
            7,
            "ExplorationRule",
            &ExplorationRule::ALL,
            "exploration rule",
            |e| &mut e.rule,
        ),
        exploration_choice(
            "neash_exploit",
            8,
            "NeashExploit",
            &NeashExploit::ALL,
            "NeASh without transfer: nearby greedy, or the exploration rule (Algorithm 2 \
             line 2.28)",
            |e| &mut e.neash_exploit,
        ),
        exploration_choice(
            "neash_spread",
            9,
            "NeashSpread",
            &NeashSpread::ALL,
            "NeASh spread s (1 - beta): s = range / neash_rho (authors), or s = neash_rho in \
             action units (paper text)",
            |e| &mut e.neash_spread,
        ),
        Row::string(
            Variable::string("policy_in", 3)
                .parameter()
                .description("policy file to start from (empty: fresh weights)"),
            |s: &Settings| shown(&s.policy_in),
            |s, x| ok(|| s.policy_in = path(x)),
        ),
        Row::string(
            Variable::string("policy_out", 4)
                .parameter()
                .description("policy file written at fmi2Terminate (empty: none)"),
            |s: &Settings| shown(&s.policy_out),
            |s, x| ok(|| s.policy_out = path(x)),
        ),
        Row::boolean(
            Variable::boolean("telemetry", 4)
                .parameter()
                .description("publish per-step telemetry and episode summaries on zenoh"),
            |s: &Settings| Some(s.telemetry),
            |s, x| ok(|| s.telemetry = x),
        ),
        Row::integer(
            Variable::integer("telemetry_decimation", 5)
                .parameter()
                .min(1.0)
                .description("publish every Nth step's telemetry"),
            |s: &Settings| i32::try_from(s.telemetry_decimation).ok(),
            |s, x| ok(|| s.telemetry_decimation = x.max(1) as u32),
        ),
        Row::string(
            Variable::string("run_id", 6)
                .parameter()
                .description("run id of the keys naodrl/run/<run_id>/telemetry and /controller"),
            |s: &Settings| Some(s.run_id.clone()),
            |s, x| ok(|| s.run_id = x),
        ),
        Row::string(
            Variable::string("zenoh_config", 7).parameter().description(
                "zenoh JSON5 config file (empty: peer on loopback, tcp/127.0.0.1:7447)",
            ),
            |s: &Settings| shown(&s.zenoh_config),
            |s, x| ok(|| s.zenoh_config = path(x)),
        ),
        Row::plain(
            Variable::string("config", CONFIG.0)
                .parameter()
                .description(
                "a whole drl ControllerConfig as TOML: replaces the preset; the parameters set \
             beside it apply over it",
            ),
        ),
    ];
    for (i, name) in GAIN_NAMES.iter().enumerate() {
        let (r, c) = (i / 3, i % 3);
        rows.push(Row::real(
            Variable::real(name, 20 + i as u32)
                .parameter()
                .description("Eq. 5 gain of the source's default branch (source = linear)"),
            move |s: &Settings| s.config.source.as_ref().map(|x| x.default.k[r][c]),
            move |s, x| s.gains().map(|g| g.k[r][c] = x),
        ));
    }
    for (i, name) in OFFSET_NAMES.iter().enumerate() {
        rows.push(Row::real(
            Variable::real(name, 29 + i as u32)
                .parameter()
                .unit(if i == 2 { "deg/s" } else { "mm/s" })
                .description("Eq. 5 offset of the source's default branch (source = linear)"),
            move |s: &Settings| s.config.source.as_ref().map(|x| x.default.offset[i]),
            move |s, x| s.gains().map(|g| g.offset[i] = x),
        ));
    }
    let default = Settings::preset(Task::Kicking, Scheme::Ind, Source::KickingHq)
        .expect("the default preset exists");
    Table::new(rows, &default)
}

#[cfg(test)]
#[path = "params_tests.rs"]
mod tests;
