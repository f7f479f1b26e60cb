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
use fmi2::{Row, StartValue, Table, Values, Variable};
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

/// A parameter over a field of every learner's SARSA parameters.
fn sarsa<T: StartValue + Copy + 'static>(
    var: Variable,
    field: fn(&mut SarsaParams) -> &mut T,
) -> Row<Settings> {
    Row::value(
        var.parameter(),
        move |s: &Settings| s.learner().map(|l| *field(&mut l.clone())),
        move |s, x| ok(|| s.learners().for_each(|l| *field(l) = x)),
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

/// A String parameter over a path of the settings (empty: none).
fn path_param(
    var: Variable,
    d: &str,
    get: fn(&Settings) -> &Option<PathBuf>,
    set: fn(&mut Settings) -> &mut Option<PathBuf>,
) -> Row<Settings> {
    Row::value(
        var.parameter().description(d),
        move |s: &Settings| {
            let shown = get(s).as_ref().map(|p| p.to_string_lossy().into_owned());
            Some(shown.unwrap_or_default())
        },
        move |s, x: String| ok(|| *set(s) = (!x.is_empty()).then(|| PathBuf::from(x))),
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
        Row::value(
            Variable::real("alpha", 12)
                .parameter()
                .min(SMALLEST_POSITIVE)
                .max(1.0)
                .description("learning rate (0 < alpha <= 1)"),
            |s: &Settings| s.learner().map(|l| l.alpha),
            |s, x| ok(|| s.learners().for_each(|l| l.alpha = x)),
        ),
        sarsa(
            Variable::real("lambda", 13).description("eligibility trace decay"),
            |l| &mut l.lambda,
        )
        .with(|v| v.min(0.0).max(1.0)),
        sarsa(
            Variable::real("discount", 14).description("discount factor (the paper's gamma)"),
            |l| &mut l.gamma,
        )
        .with(|v| v.min(0.0).max(1.0)),
        Row::value(
            Variable::real("epsilon0", 15)
                .parameter()
                .min(0.0)
                .max(1.0)
                .description("initial exploration probability"),
            move |s: &Settings| Some(ex(s).epsilon0),
            |s, x| ok(|| s.config.exploration.epsilon0 = x),
        ),
        Row::value(
            Variable::real("dec", 16).parameter().min(0.0).description(
                "decay factor: epsilon = epsilon0 exp(-dec episode / max_episodes); unset: \
                 the scheme's Table 1 value",
            ),
            |s: &Settings| s.exponential().map(|(d, _)| d),
            |s, x| s.decay(|dec, _| *dec = x),
        ),
        Row::value(
            Variable::real("beta0", 17)
                .parameter()
                .min(0.0)
                .max(1.0)
                .description("initial transfer probability (CoSh, NeASh)"),
            move |s: &Settings| Some(ex(s).beta0),
            |s, x| ok(|| s.config.exploration.beta0 = x),
        ),
        Row::value(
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
        Row::value(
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
        sarsa(
            Variable::real("q0", 19).description("initial Q of every learner (over paper_q0)"),
            |l| &mut l.initial_q,
        ),
        Row::value(
            Variable::real("tau0", 32).parameter().min(0.0).description(
                "initial softmax temperature in units of Q, decayed like epsilon (exploration \
                 = softmax)",
            ),
            move |s: &Settings| Some(ex(s).tau0),
            |s, x| ok(|| s.config.exploration.tau0 = x),
        ),
        Row::value(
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
        Row::value(
            Variable::integer("seed", 4)
                .parameter()
                .description("seed of the controller's random generator"),
            |s: &Settings| Some(s.seed as u32 as i32),
            |s, x| ok(|| s.seed = u64::from(x as u32)),
        ),
        Row::value(
            Variable::boolean("learning", 1)
                .parameter()
                .description("learn (else act greedily on a frozen policy)"),
            |s: &Settings| Some(s.learning),
            |s, x| ok(|| s.learning = x),
        ),
        Row::value(
            Variable::boolean("random_ties", 3).parameter().description(
                "greedy ties go to a random one of the tied actions (else the lowest index)",
            ),
            move |s: &Settings| Some(ex(s).random_ties),
            |s, x| ok(|| s.config.exploration.random_ties = x),
        ),
        sarsa(
            Variable::boolean("raw_trace_activations", 6).description(
                "traces accumulate the raw RBF activations while Q is the normalised sum (the \
                 authors' step size)",
            ),
            |l| &mut l.raw_trace_activations,
        ),
        sarsa(
            Variable::boolean("step_ramp", 7).description(
                "scale the k-th update of an episode by a factor from 1/n_actions halving its \
                 distance to 1 each step (the authors' code)",
            ),
            |l| &mut l.step_ramp,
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
        path_param(
            Variable::string("policy_in", 3),
            "policy file to start from (empty: fresh weights)",
            |s| &s.policy_in,
            |s| &mut s.policy_in,
        ),
        path_param(
            Variable::string("policy_out", 4),
            "policy file written at fmi2Terminate (empty: none)",
            |s| &s.policy_out,
            |s| &mut s.policy_out,
        ),
        Row::value(
            Variable::boolean("telemetry", 4)
                .parameter()
                .description("publish per-step telemetry and episode summaries on zenoh"),
            |s: &Settings| Some(s.telemetry),
            |s, x| ok(|| s.telemetry = x),
        ),
        Row::value(
            Variable::integer("telemetry_decimation", 5)
                .parameter()
                .min(1.0)
                .description("publish every Nth step's telemetry"),
            |s: &Settings| i32::try_from(s.telemetry_decimation).ok(),
            |s, x| ok(|| s.telemetry_decimation = x.max(1) as u32),
        ),
        Row::value(
            Variable::string("run_id", 6)
                .parameter()
                .description("run id of the keys naodrl/run/<run_id>/telemetry and /controller"),
            |s: &Settings| Some(s.run_id.clone()),
            |s, x| ok(|| s.run_id = x),
        ),
        path_param(
            Variable::string("zenoh_config", 7),
            "zenoh JSON5 config file (empty: peer on loopback, tcp/127.0.0.1:7447)",
            |s| &s.zenoh_config,
            |s| &mut s.zenoh_config,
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
        rows.push(Row::value(
            Variable::real(name, 20 + i as u32)
                .parameter()
                .description("Eq. 5 gain of the source's default branch (source = linear)"),
            move |s: &Settings| s.config.source.as_ref().map(|x| x.default.k[r][c]),
            move |s, x| s.gains().map(|g| g.k[r][c] = x),
        ));
    }
    for (i, name) in OFFSET_NAMES.iter().enumerate() {
        rows.push(Row::value(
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
