//! The plant's table: one [`fmi2::Row`] per variable, each parameter with the field of
//! [`PlantConfig`] it sets and reads.
//!
//! Precedence, lowest first: the preset that `task` and `model` choose
//! ([`PlantConfig::kicking`], [`DribblingModel::params`]); the `config` string, which
//! replaces that preset whole; every other parameter the master set. A parameter the master
//! did not set keeps what lies under it, so a switch goes either way over a `config` string.

use fmi2::{Row, Table, Values, Variable};
use serde::Serialize;

use crate::fmu::vr::*;
use crate::preset::model_items;
use fmi2::items::{items, name};
use nao_plant::Task;
use nao_plant::{
    DribbleReward, EndSignal, FieldParams, GoalTest, KickEnds, KickModel, KickReward,
    KickingParams, PerceptionNoise, PlantConfig, PushHeading, PushReference, RollOut, RollSpeed,
    SoccerParams, SpeedNoise, TaskConfig,
};

/// The reward of either soccer task: one `reward` Enumeration over both tasks' items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reward {
    Kick(KickReward),
    Dribble(DribbleReward),
}

thread_local! {
    /// The table, built once per thread (its rows hold closures).
    static TABLE: Table<PlantConfig> = table();
}

/// Sets in `config` every parameter the master set in `v` (see the module doc).
pub(crate) fn apply(v: &Values, config: &mut PlantConfig) -> Result<(), String> {
    TABLE.with(|t| t.apply(v, config))
}

/// The variable `name` of the table.
pub(crate) fn variable(name: &str) -> Option<Variable> {
    TABLE.with(|t| t.row(name).map(|r| r.var.clone()))
}

/// The plant's variables, as [`fmi2::Model::variables`] gives them.
pub fn variables() -> Vec<Variable> {
    TABLE.with(Table::variables)
}

/// How a parameter reaches its part of the configuration, or why it does not apply.
type Access<P> = fn(&mut PlantConfig) -> Result<&mut P, String>;

fn soccer(c: &mut PlantConfig) -> Result<&mut SoccerParams, String> {
    match &mut c.task {
        TaskConfig::Kicking(k) => Ok(&mut k.soccer),
        TaskConfig::Dribbling(d) => Ok(&mut d.soccer),
        TaskConfig::MountainCar3d(_) => Err("applies to the soccer tasks only".into()),
    }
}

fn kicking(c: &mut PlantConfig) -> Result<&mut KickingParams, String> {
    match &mut c.task {
        TaskConfig::Kicking(k) => Ok(k),
        _ => Err("applies to kicking only".into()),
    }
}

fn kicking_field(c: &mut PlantConfig) -> Result<&mut FieldParams, String> {
    kicking(c)?;
    Ok(&mut c.field)
}

fn failure_penalty(c: &mut PlantConfig) -> Result<&mut f64, String> {
    match &mut c.task {
        TaskConfig::Kicking(k) => Ok(&mut k.failure_penalty),
        TaskConfig::Dribbling(d) => Ok(&mut d.failure_penalty),
        TaskConfig::MountainCar3d(_) => Err("applies to the soccer tasks only".into()),
    }
}

fn end_signal(c: &mut PlantConfig) -> Result<&mut EndSignal, String> {
    match &mut c.task {
        TaskConfig::Kicking(k) => Ok(&mut k.end_signal),
        TaskConfig::Dribbling(d) => Ok(&mut d.end_signal),
        TaskConfig::MountainCar3d(_) => Err("applies to the soccer tasks only".into()),
    }
}

fn substeps(c: &mut PlantConfig) -> Result<&mut u32, String> {
    soccer(c)?;
    Ok(&mut c.walk.substeps)
}

/// A Real parameter over the field `field` of the part `access` reaches.
fn real<P: 'static>(
    name: &str,
    vr: u32,
    unit: &str,
    d: &str,
    access: Access<P>,
    field: fn(&mut P) -> &mut f64,
) -> Row<PlantConfig> {
    Row::value(
        Variable::real(name, vr)
            .parameter()
            .unit(unit)
            .description(d),
        move |c: &PlantConfig| access(&mut c.clone()).ok().map(|p| *field(p)),
        move |c, x| access(c).map(|p| *field(p) = x),
    )
}

/// An Enumeration parameter over the field `field` of the part `access` reaches.
fn choice<P: 'static, T: Serialize + Copy + PartialEq + Send + Sync + 'static>(
    name: &str,
    vr: u32,
    type_name: &str,
    all: &[T],
    d: &str,
    access: Access<P>,
    field: fn(&mut P) -> &mut T,
) -> Row<PlantConfig> {
    Row::choice(
        name,
        vr,
        type_name,
        items(all),
        move |c: &PlantConfig| access(&mut c.clone()).ok().map(|p| *field(p)),
        move |c, x| access(c).map(|p| *field(p) = x),
    )
    .with(|v| v.description(d))
}

/// A realism switch: `off` or `on`, set either way over a `config` string.
fn switch(
    name: &str,
    vr: u32,
    d: &str,
    field: fn(&mut nao_plant::RealismParams) -> &mut bool,
) -> Row<PlantConfig> {
    Row::choice(
        name,
        vr,
        "Switch",
        vec![("off".into(), false), ("on".into(), true)],
        move |c: &PlantConfig| Some(*field(&mut c.realism.clone())),
        move |c, on| {
            *field(&mut c.realism) = on;
            Ok(())
        },
    )
    .with(|v| v.description(d))
}

fn table() -> Table<PlantConfig> {
    let mut rows = vec![
        Row::real_input(
            "vx",
            VX,
            "mm/s",
            "forward speed command (mountain car: fx in [-1, 1])",
        ),
        Row::real_input(
            "vy",
            VY,
            "mm/s",
            "sideways speed command (mountain car: fy in [-1, 1])",
        ),
        Row::real_input("vtheta", VTHETA, "deg/s", "turn rate command"),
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
        rows.push(Row::real_output(name, *h, unit, d));
    }
    for (h, name) in REWARDS.iter().zip(["reward_x", "reward_y", "reward_theta"]) {
        rows.push(Row::real_output(
            name,
            *h,
            "1",
            "reward of this step (Eq. 2 kicking, Eq. 6 dribbling)",
        ));
    }
    let plain = Row::plain;
    rows.extend([
        Row::real_output("episode_time", EPISODE_TIME, "s", "time within the episode"),
        Row::real_output(
            "episode_return",
            EPISODE_RETURN,
            "1",
            "mean return of the last finished episode",
        ),
        Row::real_output(
            "speed_pct",
            SPEED_PCT,
            "1",
            "%S_Fmax of the last finished dribbling episode",
        ),
        Row::real_output(
            "fault_pct",
            FAULT_PCT,
            "1",
            "%T_FS of the last finished dribbling episode",
        ),
        Row::real_output(
            "fitness",
            FITNESS,
            "1",
            "fitness F of the last finished dribbling episode",
        ),
        Row::real_output(
            "robot_x",
            ROBOT[0],
            "mm",
            "robot x in the field frame (mountain car: x)",
        ),
        Row::real_output(
            "robot_y",
            ROBOT[1],
            "mm",
            "robot y in the field frame (mountain car: y)",
        ),
        Row::real_output("robot_theta", ROBOT[2], "deg", "robot heading"),
        Row::real_output("ball_x", BALL[0], "mm", "ball x in the field frame"),
        Row::real_output("ball_y", BALL[1], "mm", "ball y in the field frame"),
        Row::real_output(
            "ball_z",
            BALL_Z,
            "mm",
            "nao-3d: ball centre height (0 on the 2D models)",
        ),
        Row::real_output(
            "left_foot_x",
            FEET[0][0],
            "mm",
            "nao-3d: left sole centre x",
        ),
        Row::real_output(
            "left_foot_y",
            FEET[0][1],
            "mm",
            "nao-3d: left sole centre y",
        ),
        Row::real_output("left_foot_z", FEET[0][2], "mm", "nao-3d: left sole height"),
        Row::real_output(
            "right_foot_x",
            FEET[1][0],
            "mm",
            "nao-3d: right sole centre x",
        ),
        Row::real_output(
            "right_foot_y",
            FEET[1][1],
            "mm",
            "nao-3d: right sole centre y",
        ),
        Row::real_output(
            "right_foot_z",
            FEET[1][2],
            "mm",
            "nao-3d: right sole height",
        ),
        Row::real_output("head_yaw", HEAD[0], "deg", "nao-3d: HeadYaw"),
        Row::real_output(
            "head_pitch",
            HEAD[1],
            "deg",
            "nao-3d: HeadPitch (positive down)",
        ),
        Row::real_output(
            "ball_estimate_x",
            ESTIMATE[0],
            "mm",
            "nao-3d: the robot's ball estimate x, from its camera (what it observes)",
        ),
        Row::real_output(
            "ball_estimate_y",
            ESTIMATE[1],
            "mm",
            "nao-3d: the ball estimate y",
        ),
        Row::real_output(
            "ball_age",
            BALL_AGE,
            "s",
            "nao-3d: seconds since the camera last saw the ball",
        ),
        plain(
            Variable::boolean("ball_seen", BALL_SEEN.0)
                .output()
                .description("nao-3d: the last camera frame saw the ball"),
        ),
        plain(
            Variable::boolean("done", DONE.0)
                .output()
                .description("the episode ended at this step; the next step starts a new one"),
        ),
        plain(
            Variable::boolean("truncated", TRUNCATED.0)
                .output()
                .description(
                    "with done: the end is a truncation (time limit, or every end of the authors' \
             reading), so learners bootstrap; else a true terminal state",
                ),
        ),
        plain(
            Variable::boolean("rolling", ROLLING.0)
                .output()
                .description(
                    "the step was a period of the kicked ball's roll that did not end the episode \
             (roll_out = per-period): the walk ignored the command; learners choose and \
             update nothing",
                ),
        ),
        plain(
            Variable::boolean("goal", GOAL.0)
                .output()
                .description("the last finished kicking episode scored"),
        ),
        plain(
            Variable::integer("episode", EPISODE.0)
                .output()
                .description(
                    "index of the current episode (0 first; moves up the step after done)",
                ),
        ),
        plain(
            Variable::integer("episode_steps", EPISODE_STEPS.0)
                .output()
                .description("steps of the last finished episode"),
        ),
        plain(
            Variable::integer("end_cause", END_CAUSE.0)
                .output()
                .description(
                "why the last episode ended: 0 running, 1 goal, 2 wide, 3 stopped, 4 robot out, \
             5 ball out, 6 gamma limit, 7 phi limit, 8 timeout, 9 target reached, 10 both at \
             goal, 11 step limit",
            ),
        ),
        Row::choice(
            "task",
            TASK.0,
            "Task",
            items(&Task::ALL),
            |c: &PlantConfig| Some(c.task.task()),
            |c, t| match c.task.task() == t {
                true => Ok(()),
                false => Err("the task chooses the preset, it cannot change it".into()),
            },
        )
        .with(|v| v.description("the preset's task: kicking, dribbling or mountain-car-3d")),
        plain(
            Variable::integer("seed", SEED.0)
                .parameter()
                .start(1)
                .description("seed of the plant's random generator"),
        ),
        real(
            "noise",
            20,
            "1",
            "the authors' NOISE level (kicking 0.01, dribbling 0.1)",
            soccer,
            |s| &mut s.noise,
        )
        .with(|v| v.min(0.0)),
        real(
            "ball_decel",
            21,
            "mm/s2",
            "ball rolling deceleration (750 kicking, 150 dribbling)",
            soccer,
            |s| &mut s.ball_decel,
        )
        .with(|v| v.min(0.0)),
        real(
            "push_radius",
            22,
            "mm",
            "push distance (50 kicking, 30 dribbling)",
            soccer,
            |s| &mut s.push_radius,
        )
        .with(|v| v.min(0.0)),
        real(
            "k",
            23,
            "1",
            "K of Eq. 2: reward of a perfect kick",
            kicking,
            |k| &mut k.k,
        )
        .with(|v| v.min(0.0)),
        real("psi0", 24, "mm", "psi0 of Eq. 2", kicking, |k| &mut k.psi0).with(|v| v.min(1e-9)),
        real("alpha0", 25, "deg", "alpha0 of Eq. 2", kicking, |k| {
            &mut k.alpha0
        })
        .with(|v| v.min(1e-9)),
        switch(
            "hold_walk_step",
            32,
            "hold the velocity per 0.25 s walk step",
            |r| &mut r.hold_walk_step,
        ),
        switch(
            "bhuman_perception",
            33,
            "B-Human's bearing and distance noise",
            |r| &mut r.bhuman_perception,
        ),
        switch(
            "latency",
            34,
            "one control period of command latency",
            |r| &mut r.latency,
        ),
        real(
            "goal_half_width",
            26,
            "mm",
            "kicking: a goal is the ball crossing the line at |y| below this (eq2 750, \
             authors-2d 1500)",
            kicking_field,
            |f| &mut f.goal_half_width,
        )
        .with(|v| v.min(0.0)),
        real(
            "start_phi_min",
            27,
            "deg",
            "kicking: the start's |phi| lower bound (eq2 0, authors-2d 20)",
            kicking,
            |k| &mut k.start_phi_min,
        )
        .with(|v| v.min(0.0)),
        real(
            "failure_penalty",
            28,
            "1",
            "subtracted from the reward when a true terminal state loses the ball (eq2 100, \
             eq6 99, authors-2d 0)",
            failure_penalty,
            |p| p,
        )
        .with(|v| v.min(0.0)),
        plain({
            let names = model_items();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            Variable::enumeration("model", MODEL.0, "Model", &names)
                .parameter()
                .description(
                    "the preset's reading of the task: kicking eq2 or authors-2d, dribbling \
                     eq6 or authors-2d; unset: eq2, eq6",
                )
        }),
        choice(
            "push_reference",
            22,
            "PushReference",
            &PushReference::ALL,
            "bearing or ball-direction (the authors')",
            soccer,
            |s| &mut s.push_reference,
        ),
        choice(
            "speed_noise",
            23,
            "SpeedNoise",
            &SpeedNoise::ALL,
            "absolute or scaled (the authors' NOISE-scaled clip, fed back)",
            soccer,
            |s| &mut s.speed_noise,
        ),
        choice(
            "ends",
            24,
            "KickEnds",
            &KickEnds::ALL,
            "kicking: eq2 or authors (no angle ends, robot out on one side)",
            kicking,
            |k| &mut k.ends,
        ),
        choice(
            "end_signal",
            25,
            "EndSignal",
            &EndSignal::ALL,
            "semantic (only the timeout bootstraps) or bootstrap (every end, the authors')",
            end_signal,
            |e| e,
        ),
        choice(
            "roll_out",
            26,
            "RollOut",
            &RollOut::ALL,
            "kicking: instant, real-time (in the push's step) or per-period (a step a period, \
             the authors')",
            kicking,
            |k| &mut k.roll_out,
        ),
        choice(
            "roll_speed",
            30,
            "RollSpeed",
            &RollSpeed::ALL,
            "kicking: the rolling ball loses decel Ts a period (linear) or v^2 falls by \
             2 decel Ts v (energy, the authors')",
            kicking,
            |k| &mut k.roll_speed,
        ),
        choice(
            "goal_test",
            31,
            "GoalTest",
            &GoalTest::ALL,
            "kicking: the goal test at the interpolated crossing, or at the first period past \
             the line (the authors')",
            kicking,
            |k| &mut k.goal_test,
        ),
        choice(
            "push_heading",
            28,
            "PushHeading",
            &PushHeading::ALL,
            "the heading that turns the walk into the field frame for the push: at contact, \
             or the period's start (the authors')",
            soccer,
            |s| &mut s.push_heading,
        ),
        choice(
            "perception",
            29,
            "PerceptionNoise",
            &PerceptionNoise::ALL,
            "perception noise: a factor per component, or one NOISE-scaled factor (the \
             authors')",
            soccer,
            |s| &mut s.perception,
        ),
        Row::value(
            Variable::integer("substeps", 4)
                .parameter()
                .min(1.0)
                .max(1000.0)
                .description(
                    "walk substeps per control period (contact tests per period; soccer \
                     tasks; kicking eq2 4, authors-2d 1)",
                ),
            |c: &PlantConfig| {
                let n = *substeps(&mut c.clone()).ok()?;
                i32::try_from(n).ok()
            },
            |c, n| substeps(c).map(|s| *s = n as u32),
        ),
        reward(),
        plain(
            Variable::string("config", CONFIG.0)
                .parameter()
                .description(
                "a whole nao_plant PlantConfig as TOML: replaces the preset of task and model; \
             the parameters set beside it apply over it",
            ),
        ),
    ]);
    Table::new(rows, &PlantConfig::kicking(KickModel::default()))
}

/// `reward`: kicking eq2 or authors, dribbling eq6 or graded.
fn reward() -> Row<PlantConfig> {
    let mut all: Vec<(String, Reward)> = KickReward::ALL
        .iter()
        .map(|r| (name(r), Reward::Kick(*r)))
        .collect();
    all.extend(
        DribbleReward::ALL
            .iter()
            .map(|r| (name(r), Reward::Dribble(*r))),
    );
    Row::choice(
        "reward",
        27,
        "Reward",
        all,
        |c: &PlantConfig| match &c.task {
            TaskConfig::Kicking(k) => Some(Reward::Kick(k.reward)),
            TaskConfig::Dribbling(d) => Some(Reward::Dribble(d.reward)),
            TaskConfig::MountainCar3d(_) => None,
        },
        |c, r| match (&mut c.task, r) {
            (TaskConfig::Kicking(k), Reward::Kick(r)) => {
                k.reward = r;
                Ok(())
            }
            (TaskConfig::Dribbling(d), Reward::Dribble(r)) => {
                d.reward = r;
                Ok(())
            }
            (TaskConfig::Kicking(_), _) => Err("kicking's are eq2 and authors".into()),
            (TaskConfig::Dribbling(_), _) => Err("dribbling's are eq6 and graded".into()),
            (TaskConfig::MountainCar3d(_), _) => Err("applies to the soccer tasks only".into()),
        },
    )
    .with(|v| v.description("kicking eq2 or authors; dribbling eq6 or graded"))
}
