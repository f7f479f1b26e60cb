//! `NaoPlant`: the [`Plant`] behind the FMI 2.0 glue of [`fmi2`]. A communication step may
//! have any size: the [`WalkClock`] keeps the walk period (0.2 s by default) inside the plant,
//! latching the command at each walk-step boundary. At one period per step it is the plain
//! per-period plant, bit for bit.

use fmi2::{
    BooleanRef, Capabilities, DefaultExperiment, Environment, IntegerRef, Model, ModelInfo,
    RealRef, StepError, StringRef, Values, Variability, Variable,
};

use crate::clock::WalkClock;
use crate::{DribblingParams, KickingParams, MountainCarParams, Readings};
#[cfg(test)]
use crate::{GoalTest, PerceptionNoise, PushHeading, RollOut, RollSpeed};
use crate::{Plant, PlantConfig, TaskConfig, WorldView};

/// Value references of the plant's variables.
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
    /// Parameter: the authors' NOISE level (negative: the task's default).
    pub const NOISE: RealRef = RealRef(20);
    /// Parameter: ball rolling deceleration (negative: the task's default).
    pub const BALL_DECEL: RealRef = RealRef(21);
    /// Parameter: push radius (negative: the task's default).
    pub const PUSH_RADIUS: RealRef = RealRef(22);
    /// Parameter: K of Eq. 2.
    pub const K: RealRef = RealRef(23);
    /// Parameter: psi0 of Eq. 2.
    pub const PSI0: RealRef = RealRef(24);
    /// Parameter: alpha0 of Eq. 2.
    pub const ALPHA0: RealRef = RealRef(25);
    /// Parameter: goal half-width (negative: the model's).
    pub const GOAL_HALF_WIDTH: RealRef = RealRef(26);
    /// Parameter: start |phi| lower bound (negative: the model's).
    pub const START_PHI_MIN: RealRef = RealRef(27);
    /// Parameter: failure penalty (negative: the model's).
    pub const FAILURE_PENALTY: RealRef = RealRef(28);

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
    /// Parameter: hold the velocity per 0.25 s walk step (model: keep the configuration's;
    /// off; on).
    pub const HOLD_WALK_STEP: IntegerRef = IntegerRef(32);
    /// Parameter: B-Human's perception noise (model: keep the configuration's; off; on).
    pub const BHUMAN_PERCEPTION: IntegerRef = IntegerRef(33);
    /// Parameter: one control period of latency (model: keep the configuration's; off; on).
    pub const LATENCY: IntegerRef = IntegerRef(34);
    /// Output: with `done`, the end is a truncation (the learners bootstrap).
    pub const TRUNCATED: BooleanRef = BooleanRef(5);

    /// Parameter: task (Enumeration of [`TASKS`]).
    pub const TASK: IntegerRef = IntegerRef(20);
    /// The items of `task`, in value order (1, 2, ...).
    pub const TASKS: [&str; 3] = ["kicking", "dribbling", "mountain-car-3d"];
    /// Parameter: a whole plant configuration as TOML.
    pub const CONFIG: StringRef = StringRef(1);
    /// Parameters: the reading of the task and its behaviour switches (see `Readings`), as
    /// Enumerations whose first item keeps the configuration's (or the model's) choice.
    pub const MODEL: IntegerRef = IntegerRef(21);
    /// Parameter: what the push is measured against.
    pub const PUSH_REFERENCE: IntegerRef = IntegerRef(22);
    /// Parameter: the speed-noise reading.
    pub const SPEED_NOISE: IntegerRef = IntegerRef(23);
    /// Parameter: which tests end a kicking episode.
    pub const ENDS: IntegerRef = IntegerRef(24);
    /// Parameter: which ends bootstrap.
    pub const END_SIGNAL: IntegerRef = IntegerRef(25);
    /// Parameter: the kicked ball's roll.
    pub const ROLL_OUT: IntegerRef = IntegerRef(26);
    /// Parameter: the reward.
    pub const REWARD: IntegerRef = IntegerRef(27);
    /// Parameter: the heading of the push's alignment term.
    pub const PUSH_HEADING: IntegerRef = IntegerRef(28);
    /// Parameter: how the perception noise is drawn.
    pub const PERCEPTION: IntegerRef = IntegerRef(29);
    /// Parameter: how the rolling ball slows.
    pub const ROLL_SPEED: IntegerRef = IntegerRef(30);
    /// Parameter: where the goal test reads the rolling ball.
    pub const GOAL_TEST: IntegerRef = IntegerRef(31);
    /// Parameter: walk substeps per control period (0: the model's).
    pub const SUBSTEPS: IntegerRef = IntegerRef(4);
    /// Output: the step was a period of the kicked ball's roll (nothing to learn).
    pub const ROLLING: BooleanRef = BooleanRef(6);
}
use vr::*;

/// The `NaoPlant` FMU model.
pub struct PlantModel {
    plant: Plant,
    clock: WalkClock,
}

/// Bytes of the [`WalkClock`] in front of the plant's snapshot in a saved FMU state.
const CLOCK_BYTES: usize = 33;

fn out(name: &str, h: RealRef, unit: &str, description: &str) -> Variable {
    Variable::real(name, h.0)
        .output()
        .variability(Variability::Discrete)
        .unit(unit)
        .description(description)
}

fn param(name: &str, h: RealRef, start: f64, unit: &str, description: &str) -> Variable {
    Variable::real(name, h.0)
        .parameter()
        .start(start)
        .unit(unit)
        .description(description)
}

/// A realism switch: an Enumeration of [`KEEP`] (the configuration's), `off` and `on`, so
/// that a scenario can turn it either way over a `config` string.
fn flag(name: &str, h: IntegerRef, description: &str) -> Variable {
    choice(name, h, "Switch", &["off", "on"], description)
}

/// The item of a reading Enumeration that keeps the configuration's or the model's choice.
const KEEP: &str = "model";

/// A reading switch: an Enumeration of [`KEEP`] then `items`, starting at [`KEEP`].
fn choice(
    name: &str,
    h: IntegerRef,
    type_name: &str,
    items: &[&str],
    description: &str,
) -> Variable {
    let all: Vec<&str> = std::iter::once(KEEP).chain(items.iter().copied()).collect();
    Variable::enumeration(name, h.0, type_name, &all)
        .parameter()
        .start_item(KEEP)
        .description(description)
}

/// An Enumeration's item, or "" for [`KEEP`] (what [`Readings`] takes as "keep").
fn reading(v: &Values, h: IntegerRef) -> &str {
    match v.item(h) {
        KEEP => "",
        item => item,
    }
}

/// The configuration the parameters in `v` describe.
fn read_config(v: &Values) -> Result<PlantConfig, String> {
    let toml_text = v.string(CONFIG);
    let mut config: PlantConfig = if toml_text.trim().is_empty() {
        PlantConfig::default()
    } else {
        toml::from_str(toml_text).map_err(|e| format!("parameter config: {e}"))?
    };
    let task = v.item(TASK);
    config.task = match (task, config.task) {
        ("kicking", t @ TaskConfig::Kicking(_)) => t,
        ("kicking", _) => TaskConfig::Kicking(KickingParams::default()),
        ("dribbling", t @ TaskConfig::Dribbling(_)) => t,
        ("dribbling", _) => TaskConfig::Dribbling(DribblingParams::default()),
        ("mountain-car-3d", t @ TaskConfig::MountainCar3d(_)) => t,
        ("mountain-car-3d", _) => TaskConfig::MountainCar3d(MountainCarParams::default()),
        _ => {
            return Err(format!(
                "task \"{task}\" is not one of kicking, dribbling, mountain-car-3d"
            ))
        }
    };
    // The model first: it replaces the task's parameters, which the ones below then set.
    Readings {
        model: reading(v, MODEL),
        push_reference: reading(v, PUSH_REFERENCE),
        speed_noise: reading(v, SPEED_NOISE),
        push_heading: reading(v, PUSH_HEADING),
        perception: reading(v, PERCEPTION),
        ends: reading(v, ENDS),
        end_signal: reading(v, END_SIGNAL),
        roll_out: reading(v, ROLL_OUT),
        roll_speed: reading(v, ROLL_SPEED),
        goal_test: reading(v, GOAL_TEST),
        reward: reading(v, REWARD),
        goal_half_width: v.real(GOAL_HALF_WIDTH),
        start_phi_min: v.real(START_PHI_MIN),
        failure_penalty: v.real(FAILURE_PENALTY),
        substeps: v.integer(SUBSTEPS),
    }
    .apply(&mut config)?;
    let set = |target: &mut f64, h: RealRef| {
        let x = v.real(h);
        if x >= 0.0 {
            *target = x;
        }
    };
    match &mut config.task {
        TaskConfig::Kicking(k) => {
            set(&mut k.soccer.noise, NOISE);
            set(&mut k.soccer.ball_decel, BALL_DECEL);
            set(&mut k.soccer.push_radius, PUSH_RADIUS);
            k.k = v.real(K);
            k.psi0 = v.real(PSI0);
            k.alpha0 = v.real(ALPHA0);
        }
        TaskConfig::Dribbling(d) => {
            set(&mut d.soccer.noise, NOISE);
            set(&mut d.soccer.ball_decel, BALL_DECEL);
            set(&mut d.soccer.push_radius, PUSH_RADIUS);
        }
        TaskConfig::MountainCar3d(_) => {}
    }
    let r = &mut config.realism;
    for (flag, h) in [
        (&mut r.hold_walk_step, HOLD_WALK_STEP),
        (&mut r.bhuman_perception, BHUMAN_PERCEPTION),
        (&mut r.latency, LATENCY),
    ] {
        match reading(v, h) {
            "off" => *flag = false,
            "on" => *flag = true,
            _ => {}
        }
    }
    Ok(config)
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
            WorldView::Soccer { robot, ball, .. } => {
                v.set_real(ROBOT[0], robot.translation.x);
                v.set_real(ROBOT[1], robot.translation.y);
                v.set_real(ROBOT[2], robot.rotation.angle().to_degrees());
                v.set_real(BALL[0], ball.x);
                v.set_real(BALL[1], ball.y);
            }
            WorldView::MountainCar { position, .. } => {
                v.set_real(ROBOT[0], position[0]);
                v.set_real(ROBOT[1], position[1]);
            }
        }
        if let Some(m) = self.plant.last_metrics() {
            v.set_integer(EPISODE_STEPS, m.steps.min(i32::MAX as u64) as i32);
            v.set_integer(END_CAUSE, m.end.code());
            v.set_real(EPISODE_RETURN, m.mean_return);
            v.set_boolean(GOAL, m.goal);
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
        ModelInfo {
            name: "NaoPlant".into(),
            identifier: "NaoPlant".into(),
            guid: "{0f7d4b2e-6a35-4e8c-b1d9-3c58e2a7f604}".into(),
            description: "2D kinematic NAO walk and ball: inwalk-kicking, ball-dribbling, and \
                          the 3D mountain car"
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
        let input = |name, h: RealRef, unit, d| {
            Variable::real(name, h.0)
                .input()
                .variability(Variability::Discrete)
                .unit(unit)
                .description(d)
        };
        let mut vars = vec![
            input(
                "vx",
                VX,
                "mm/s",
                "forward speed command (mountain car: fx in [-1, 1])",
            ),
            input(
                "vy",
                VY,
                "mm/s",
                "sideways speed command (mountain car: fy in [-1, 1])",
            ),
            input("vtheta", VTHETA, "deg/s", "turn rate command"),
        ];
        let obs = [
            ("rho", "mm", "robot-ball distance (mountain car: x)"),
            (
                "gamma",
                "deg",
                "ball bearing in the robot frame (mountain car: xdot)",
            ),
            (
                "phi",
                "deg",
                "robot-ball-target angle, 0 when aligned (mountain car: y)",
            ),
            ("psi", "mm", "ball-target distance (mountain car: ydot)"),
        ];
        for (h, (name, unit, d)) in OBS.iter().zip(obs) {
            vars.push(out(name, *h, unit, d));
        }
        for (h, name) in REWARDS.iter().zip(["reward_x", "reward_y", "reward_theta"]) {
            vars.push(out(
                name,
                *h,
                "1",
                "reward of this step (Eq. 2 kicking, Eq. 6 dribbling)",
            ));
        }
        vars.extend([
            out("episode_time", EPISODE_TIME, "s", "time within the episode"),
            out(
                "episode_return",
                EPISODE_RETURN,
                "1",
                "mean return of the last finished episode",
            ),
            out(
                "speed_pct",
                SPEED_PCT,
                "1",
                "%S_Fmax of the last finished dribbling episode",
            ),
            out(
                "fault_pct",
                FAULT_PCT,
                "1",
                "%T_FS of the last finished dribbling episode",
            ),
            out(
                "fitness",
                FITNESS,
                "1",
                "fitness F of the last finished dribbling episode",
            ),
            out(
                "robot_x",
                ROBOT[0],
                "mm",
                "robot x in the field frame (mountain car: x)",
            ),
            out(
                "robot_y",
                ROBOT[1],
                "mm",
                "robot y in the field frame (mountain car: y)",
            ),
            out("robot_theta", ROBOT[2], "deg", "robot heading"),
            out("ball_x", BALL[0], "mm", "ball x in the field frame"),
            out("ball_y", BALL[1], "mm", "ball y in the field frame"),
            Variable::boolean("done", DONE.0)
                .output()
                .description("the episode ended at this step; the next step starts a new one"),
            Variable::boolean("truncated", TRUNCATED.0)
                .output()
                .description(
                    "with done: the end is a truncation (time limit, or every end of the \
                     authors' reading), so learners bootstrap; else a true terminal state",
                ),
            Variable::boolean("rolling", ROLLING.0)
                .output()
                .description(
                    "the step was a period of the kicked ball's roll that did not end the \
                     episode (roll_out = per-period): the walk ignored the command; learners \
                     choose and update nothing",
                ),
            Variable::boolean("goal", GOAL.0)
                .output()
                .description("the last finished kicking episode scored"),
            Variable::integer("episode", EPISODE.0)
                .output()
                .description(
                    "index of the current episode (0 first; moves up the step after done)",
                ),
            Variable::integer("episode_steps", EPISODE_STEPS.0)
                .output()
                .description("steps of the last finished episode"),
            Variable::integer("end_cause", END_CAUSE.0)
                .output()
                .description(
                "why the last episode ended: 0 running, 1 goal, 2 wide, 3 stopped, 4 robot out, \
                 5 ball out, 6 gamma limit, 7 phi limit, 8 timeout, 9 target reached, \
                 10 both at goal, 11 step limit",
            ),
            Variable::enumeration("task", TASK.0, "Task", &TASKS)
                .parameter()
                .start_item("kicking")
                .description("kicking, dribbling or mountain-car-3d"),
            Variable::integer("seed", SEED.0)
                .parameter()
                .start(1)
                .description("seed of the plant's random generator"),
            param(
                "noise",
                NOISE,
                -1.0,
                "1",
                "the authors' NOISE level; negative: the task's (kicking 0.01, dribbling 0.1)",
            )
            .min(-1.0),
            param(
                "ball_decel",
                BALL_DECEL,
                -1.0,
                "mm/s2",
                "ball rolling deceleration; negative: the task's (750 kicking, 150 dribbling)",
            )
            .min(-1.0),
            param(
                "push_radius",
                PUSH_RADIUS,
                -1.0,
                "mm",
                "push distance; negative: the task's (50 kicking, 30 dribbling)",
            )
            .min(-1.0),
            param(
                "k",
                K,
                KickingParams::default().k,
                "1",
                "K of Eq. 2: reward of a perfect kick",
            )
            .min(0.0),
            param(
                "psi0",
                PSI0,
                KickingParams::default().psi0,
                "mm",
                "psi0 of Eq. 2",
            )
            .min(1e-9),
            param(
                "alpha0",
                ALPHA0,
                KickingParams::default().alpha0,
                "deg",
                "alpha0 of Eq. 2",
            )
            .min(1e-9),
            flag(
                "hold_walk_step",
                HOLD_WALK_STEP,
                "hold the velocity per 0.25 s walk step: off, on; model: keep the config's (off by default)",
            ),
            flag(
                "bhuman_perception",
                BHUMAN_PERCEPTION,
                "B-Human's bearing and distance noise: off, on; model: keep the config's (off by default)",
            ),
            flag(
                "latency",
                LATENCY,
                "one control period of command latency: off, on; model: keep the config's (off by default)",
            ),
            param(
                "goal_half_width",
                GOAL_HALF_WIDTH,
                -1.0,
                "mm",
                "kicking: a goal is the ball crossing the line at |y| below this; negative: \
                 the model's (eq2 750, authors-2d 1500)",
            )
            .min(-1.0),
            param(
                "start_phi_min",
                START_PHI_MIN,
                -1.0,
                "deg",
                "kicking: the start's |phi| lower bound; negative: the model's (eq2 0, \
                 authors-2d 20)",
            )
            .min(-1.0),
            param(
                "failure_penalty",
                FAILURE_PENALTY,
                -1.0,
                "1",
                "subtracted from the reward when a true terminal state loses the ball; \
                 negative: the model's (eq2 100, eq6 99, authors-2d 0)",
            )
            .min(-1.0),
            choice(
                "model",
                MODEL,
                "Model",
                &["eq2", "eq6", "authors-2d"],
                "the task's reading: kicking eq2 or authors-2d, dribbling eq6 or authors-2d; \
                 model: the config's (eq2, eq6 by default)",
            ),
            choice(
                "push_reference",
                PUSH_REFERENCE,
                "PushReference",
                &["bearing", "ball-direction"],
                "bearing or ball-direction (the authors'); model: the model's",
            ),
            choice(
                "speed_noise",
                SPEED_NOISE,
                "SpeedNoise",
                &["absolute", "scaled"],
                "absolute or scaled (the authors' NOISE-scaled clip, fed back); model: the \
                 model's",
            ),
            choice(
                "ends",
                ENDS,
                "KickEnds",
                &["eq2", "authors"],
                "kicking: eq2 or authors (no angle ends, robot out on one side); model: the \
                 model's",
            ),
            choice(
                "end_signal",
                END_SIGNAL,
                "EndSignal",
                &["semantic", "bootstrap"],
                "semantic (only the timeout bootstraps) or bootstrap (every end, the \
                 authors'); model: the model's",
            ),
            choice(
                "roll_out",
                ROLL_OUT,
                "RollOut",
                &["instant", "real-time", "per-period"],
                "kicking: instant, real-time (in the push's step) or per-period (a step a \
                 period, the authors'); model: the model's",
            ),
            choice(
                "roll_speed",
                ROLL_SPEED,
                "RollSpeed",
                &["linear", "energy"],
                "kicking: the rolling ball loses decel Ts a period (linear) or v^2 falls by \
                 2 decel Ts v (energy, the authors'); model: the model's",
            ),
            choice(
                "goal_test",
                GOAL_TEST,
                "GoalTest",
                &["crossing", "past-line"],
                "kicking: the goal test at the interpolated crossing, or at the first period \
                 past the line (the authors'); model: the model's",
            ),
            choice(
                "push_heading",
                PUSH_HEADING,
                "PushHeading",
                &["contact", "period-start"],
                "the heading that turns the walk into the field frame for the push: at \
                 contact, or the period's start (the authors'); model: the model's",
            ),
            choice(
                "perception",
                PERCEPTION,
                "PerceptionNoise",
                &["per-component", "shared"],
                "perception noise: a factor per component, or one NOISE-scaled factor (the \
                 authors'); model: the model's",
            ),
            Variable::integer("substeps", SUBSTEPS.0)
                .parameter()
                .start(0)
                .min(0.0)
                .max(1000.0)
                .description(
                    "walk substeps per control period (contact tests per period; soccer \
                     tasks); 0: the model's (kicking eq2 4, authors-2d 1) or the config's",
                ),
            choice(
                "reward",
                REWARD,
                "Reward",
                &["eq2", "authors", "eq6", "graded"],
                "kicking eq2 or authors; dribbling eq6 or graded; model: the model's",
            ),
            Variable::string("config", CONFIG.0)
                .parameter()
                .description(
                    "a whole nao_plant PlantConfig as TOML; the parameters above override it",
                ),
        ]);
        vars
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

    const CAPABILITIES: Capabilities = Capabilities {
        variable_step_size: true,
        get_and_set_state: true,
        serialize_state: true,
        only_one_instance_per_process: false,
    };

    fn save(&self) -> Result<Vec<u8>, String> {
        let mut bytes = self.clock.to_bytes().to_vec();
        bytes.extend_from_slice(&self.plant.snapshot());
        Ok(bytes)
    }

    fn load(values: &Values, _env: &Environment, bytes: &[u8]) -> Result<Self, String> {
        let config = read_config(values)?;
        let seed = values.integer(SEED) as u32 as u64;
        let mut plant = Plant::new(config, seed).map_err(|e| format!("configuration: {e}"))?;
        if bytes.len() < CLOCK_BYTES {
            return Err(format!("FMU state: {} bytes are too few", bytes.len()));
        }
        let (clock, snapshot) = bytes.split_at(CLOCK_BYTES);
        let clock = WalkClock::from_bytes(clock).ok_or("FMU state: bad walk clock bytes")?;
        plant
            .restore(snapshot)
            .map_err(|e| format!("FMU state: {e}"))?;
        Ok(PlantModel { plant, clock })
    }
}

#[cfg(test)]
#[path = "fmu_tests.rs"]
mod tests;
