//! `naodrl robot-sim`: the plant behind a robot's keys, a stand-in robot for the bridge.
//!
//! [`Emulator`] is the robot: a `nao_plant::Plant`, a `RobotCommandGate` that holds it at
//! zero when commands stop or expire, and the counters. [`robot_sim`] wires it to zenoh
//! through two seeded `Impairer`s (commands in, states out) and steps it:
//! - lock-step (default): one period whenever the gate accepts a fresh command, or after
//!   `--timeout` with whatever the gate says then (zero). Until the first command ever
//!   arrives the state is only re-sent, so the episodes do not start before a controller is
//!   there;
//! - `--realtime`: one period every 0.2 s of the monotonic clock.
//!
//! Each start is a new session (a random id in every state, seq again at 1), so that the
//! bridge lets a restarted robot in at once. Every timer runs on the monotonic clock
//! (`link::bridge::mono_us`); the wall clock only labels the states, and `--clock-skew`
//! shifts that label to show that nothing depends on it.

use std::sync::mpsc;
use std::time::Duration;

use link::bridge::{mono_us, now_us};
use link::gate::{GateParams, GateState, RobotCommandGate};
use link::impair::{ImpairParams, Impairer};
use link::presence::PresenceWatch;
use link::{keys, LcmMessage, RobotState};
use nao_plant::{EpisodeMetrics, Plant, PlantConfig, TaskConfig, WorldView};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;
use zenoh::Wait;

use super::{open_session, write_json, StopCause, Stopper};
use crate::cli::RobotSimArgs;

/// Counters of the emulated robot.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SimCounters {
    /// Plant steps.
    pub steps: u64,
    /// Steps that walked with a live command.
    pub applied_commands: u64,
    /// Steps at which the last command had expired (the gate gave zero instead).
    pub expired_at_step: u64,
    /// Steps that applied a command past its expiry: must stay 0.
    pub expired_applied: u64,
    /// Steps at zero because no command had come for the gate's timeout (or none yet).
    pub timeouts: u64,
    /// Lock-step: periods advanced because no fresh command came within the timeout.
    pub wait_timeouts: u64,
    /// Finished episodes.
    pub episodes: u64,
    /// Of which goals.
    pub goals: u64,
    /// States published (re-sent ones included).
    pub states_sent: u64,
}

/// The robot: plant, gate and counters, stepped by the caller's monotonic clock (us).
pub struct Emulator {
    robot: String,
    session: i64,
    /// Added to the wall clock of the `utime` labels, us (`--clock-skew`).
    clock_skew_us: i64,
    plant: Plant,
    gate: RobotCommandGate,
    seq: i64,
    counters: SimCounters,
    episodes: Vec<EpisodeMetrics>,
}

impl Emulator {
    /// A robot `robot` around `plant` whose gate times out after `timeout_s`, with a fresh
    /// session id; its states' wall-clock labels are shifted by `clock_skew_us`.
    pub fn new(
        robot: &str,
        plant: Plant,
        timeout_s: f64,
        clock_skew_us: i64,
    ) -> anyhow::Result<Self> {
        if !matches!(plant.world(), WorldView::Soccer { .. }) {
            anyhow::bail!("robot-sim emulates a walking robot: kicking or dribbling");
        }
        Ok(Self {
            robot: robot.to_owned(),
            session: link::peer::new_session_id(),
            clock_skew_us,
            plant,
            gate: RobotCommandGate::new(GateParams { timeout_s }),
            seq: 0,
            counters: SimCounters::default(),
            episodes: Vec::new(),
        })
    }

    /// Offers a received command payload to the gate; true if accepted (a fresh command).
    pub fn on_command(&mut self, bytes: &[u8], now_us: i64) -> bool {
        self.gate.on_payload(bytes, now_us)
    }

    /// The bridge's liveliness token (re)appeared: its next command starts afresh.
    pub fn on_bridge_appeared(&mut self) {
        self.gate.on_bridge_appeared();
    }

    /// This robot's session id.
    pub fn session(&self) -> i64 {
        self.session
    }

    /// Whether a command was ever accepted.
    pub fn has_commands(&self) -> bool {
        self.gate.last().is_some()
    }

    /// Advances one control period with what the gate passes at `now_us`; returns whether an
    /// episode ended.
    pub fn step(&mut self, now_us: i64) -> bool {
        let v = self.gate.velocity(now_us);
        match self.gate.state(now_us) {
            GateState::Active => {
                self.counters.applied_commands += 1;
                // Checked apart from the gate: a command past its expiry must never walk.
                if self
                    .gate
                    .last()
                    .is_some_and(|(c, rx)| rx.saturating_add(c.live_for_us()) < now_us)
                {
                    self.counters.expired_applied += 1;
                }
            }
            GateState::Expired => self.counters.expired_at_step += 1,
            _ => self.counters.timeouts += 1,
        }
        self.counters.steps += 1;
        let out = *self.plant.step(&v);
        if out.done {
            if let Some(m) = self.plant.last_metrics() {
                self.counters.episodes += 1;
                self.counters.goals += u64::from(m.outcome.goal());
                self.episodes.push(*m);
            }
        }
        out.done
    }

    /// The state to publish now (a new sequence number each call); its `utime` label is the
    /// wall clock plus the injected skew.
    pub fn state(&mut self) -> RobotState {
        self.seq += 1;
        self.counters.states_sent += 1;
        let out = self.plant.output();
        let (odometry, velocity) = match self.plant.world() {
            WorldView::Soccer {
                robot,
                robot_velocity,
                ..
            } => (
                [
                    robot.translation.x,
                    robot.translation.y,
                    robot.rotation.angle().to_degrees(),
                ],
                robot_velocity,
            ),
            _ => ([0.0; 3], [0.0; 3]),
        };
        RobotState {
            utime: now_us().saturating_add(self.clock_skew_us),
            seq: self.seq,
            session: self.session,
            // The plant's output is current when it is sent.
            age_us: 0,
            robot_id: self.robot.clone(),
            rho: out.obs[0],
            gamma: out.obs[1],
            phi: out.obs[2],
            psi: out.obs[3],
            ball_seen: true,
            odometry,
            velocity,
            episode: i64::try_from(self.plant.episode()).unwrap_or(i64::MAX),
            done: out.done,
            reward: out.rewards,
        }
    }

    /// The counters.
    pub fn counters(&self) -> SimCounters {
        self.counters
    }

    /// The stats file's content.
    pub fn stats_json(&self) -> serde_json::Value {
        let c = self.counters;
        let g = self.gate.stats();
        serde_json::json!({
            "episodes": c.episodes,
            "goals": c.goals,
            "goal_rate": if c.episodes > 0 { c.goals as f64 / c.episodes as f64 } else { 0.0 },
            "applied_commands": c.applied_commands,
            "expired_applied": c.expired_applied,
            "expired_commands_rejected": g.expired_on_arrival + c.expired_at_step,
            "timeouts": c.timeouts,
            "counters": c,
            "gate": g,
            "episode_log": self.episodes.iter().map(flat).collect::<Vec<_>>(),
        })
    }
}

/// An episode of the stats file: its outcome's fields beside the episode's own, in one object.
fn flat(m: &EpisodeMetrics) -> serde_json::Value {
    let mut v = serde_json::json!(m.outcome);
    v["goal"] = m.outcome.goal().into();
    v["episode"] = m.episode.into();
    v["duration"] = m.duration.into();
    v["returns"] = serde_json::json!(m.returns);
    v["n_agents"] = m.n_agents.into();
    v
}

/// What the zenoh callbacks hand to the robot's loop.
enum Inbound {
    /// A walk command payload (it goes through the impairer).
    Command(Vec<u8>),
    /// The bridge's liveliness token appeared.
    BridgeUp,
}

fn plant_for(task: &str, seed: u64) -> anyhow::Result<Plant> {
    let task = match task {
        "kicking" => TaskConfig::Kicking(Default::default()),
        "dribbling" => TaskConfig::Dribbling(Default::default()),
        other => anyhow::bail!("--task must be kicking or dribbling, got {other:?}"),
    };
    Ok(Plant::new(PlantConfig::with_task(task), seed)?)
}

fn impair_params(args: &RobotSimArgs, stream: u64) -> anyhow::Result<ImpairParams> {
    for (name, p) in [
        ("loss", args.loss),
        ("duplicate", args.duplicate),
        ("reorder", args.reorder),
    ] {
        if !(0.0..=1.0).contains(&p) {
            anyhow::bail!(
                "--{name} must be a probability in 0..=1, got {}",
                shortest::Shortest(p)
            );
        }
    }
    for (name, s) in [("delay", args.delay), ("jitter", args.jitter)] {
        if !(s.is_finite() && s >= 0.0) {
            anyhow::bail!(
                "--{name} must be a non-negative number of seconds, got {}",
                shortest::Shortest(s)
            );
        }
    }
    Ok(ImpairParams {
        loss: args.loss,
        delay_s: args.delay,
        jitter_s: args.jitter,
        duplicate: args.duplicate,
        reorder: args.reorder,
        seed: args.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ stream,
        ..ImpairParams::default()
    })
}

fn us(s: f64) -> i64 {
    (s * 1e6).round() as i64
}

/// Runs the emulated robot until `--episodes`, `--duration` or SIGINT/SIGTERM; writes
/// `--stats` at exit.
pub fn robot_sim(args: &RobotSimArgs) -> anyhow::Result<()> {
    super::positive_seconds("--timeout", args.timeout)?;
    let stopper = Stopper::install(args.duration)?;
    let plant = plant_for(&args.task, args.seed)?;
    let period_us = us(plant.control_period());
    if !args.clock_skew.is_finite() {
        anyhow::bail!(
            "--clock-skew must be a number of seconds, got {}",
            args.clock_skew
        );
    }
    let mut emu = Emulator::new(&args.robot, plant, args.timeout, us(args.clock_skew))?;
    let mut inbound: Impairer<Vec<u8>> = Impairer::new(impair_params(args, 1)?);
    let mut outbound: Impairer<Vec<u8>> = Impairer::new(impair_params(args, 2)?);

    let session = open_session(args.endpoint.as_deref(), args.zenoh_config.as_deref())?;
    let s = session.session();
    let state_key = keys::state(&args.robot)?;
    let publisher = s
        .declare_publisher(state_key.clone())
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(|e| anyhow::anyhow!("declare publisher {state_key}: {e}"))?;
    let (tx, rx) = mpsc::channel::<Inbound>();
    let cmd_key = keys::walk_command(&args.robot)?;
    let _commands = {
        let tx = tx.clone();
        s.declare_subscriber(cmd_key.clone())
            .callback(move |sample| {
                // The receiver lives as long as the loop below; a send error means it ended.
                let _ = tx.send(Inbound::Command(sample.payload().to_bytes().into_owned()));
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("declare subscriber {cmd_key}: {e}"))?
    };
    let bridge_key = keys::alive_bridge(&args.robot)?;
    let _bridge_up = s
        .liveliness()
        .declare_subscriber(bridge_key.clone())
        .callback(move |sample| {
            if sample.kind() == SampleKind::Put {
                let _ = tx.send(Inbound::BridgeUp);
            }
        })
        .wait()
        .map_err(|e| anyhow::anyhow!("declare liveliness subscriber {bridge_key}: {e}"))?;
    let token_key = keys::alive_robot(&args.robot)?;
    let _token = s
        .liveliness()
        .declare_token(token_key.clone())
        .wait()
        .map_err(|e| anyhow::anyhow!("declare token {token_key}: {e}"))?;
    let who = format!("naodrl robot-sim {}", args.robot);
    let bridge_presence = PresenceWatch::start(&session, &keys::alive_bridge(&args.robot)?, &who)?;
    eprintln!(
        "{who}: {} plant (seed {}), {}, gate timeout {} s, state on {state_key}",
        args.task,
        args.seed,
        if args.realtime {
            "real time"
        } else {
            "lock-step"
        },
        args.timeout
    );

    let timeout_us = us(args.timeout);
    let send =
        |emu: &mut Emulator, outbound: &mut Impairer<Vec<u8>>, now: i64| -> anyhow::Result<()> {
            outbound.push(emu.state().encode()?, now);
            Ok(())
        };
    let mut now = mono_us();
    send(&mut emu, &mut outbound, now)?;
    let mut last_step = now;
    let mut fresh = false;
    let cause = loop {
        if let Some(c) = stopper.check() {
            break c;
        }
        if let Ok(first) = rx.recv_timeout(Duration::from_millis(1)) {
            for msg in std::iter::once(first).chain(std::iter::from_fn(|| rx.try_recv().ok())) {
                match msg {
                    Inbound::Command(bytes) => inbound.push(bytes, mono_us()),
                    Inbound::BridgeUp => emu.on_bridge_appeared(),
                }
            }
        }
        now = mono_us();
        for bytes in inbound.pop_due(now) {
            fresh |= emu.on_command(&bytes, now);
        }
        for bytes in outbound.pop_due(now) {
            if let Err(e) = publisher.put(bytes).wait() {
                eprintln!("{who}: state put failed: {e}");
            }
        }
        let due = if args.realtime {
            now - last_step >= period_us
        } else {
            fresh || now - last_step >= timeout_us
        };
        if !due {
            continue;
        }
        let mut ended = false;
        if args.realtime || emu.has_commands() {
            if !args.realtime && !fresh {
                emu.counters.wait_timeouts += 1;
            }
            ended = emu.step(now);
        }
        // Real time keeps its own cadence; lock-step counts from this step.
        last_step = if args.realtime {
            last_step + period_us
        } else {
            now
        };
        fresh = false;
        if ended && args.episodes.is_some_and(|n| emu.counters().episodes >= n) {
            break StopCause::Done;
        }
        send(&mut emu, &mut outbound, now)?;
    };
    let cause = fmi2::items::name(&cause);
    let c = emu.counters();
    eprintln!(
        "{who}: stopping ({cause}): {} episodes, {} goals, {} steps",
        c.episodes, c.goals, c.steps
    );
    if let Some(path) = &args.stats {
        let mut value = emu.stats_json();
        value["robot"] = args.robot.clone().into();
        value["task"] = args.task.clone().into();
        value["seed"] = args.seed.into();
        value["session"] = emu.session().into();
        value["clock_skew_s"] = args.clock_skew.into();
        value["stop"] = cause.into();
        value["impair_commands"] = serde_json::to_value(inbound.stats())?;
        value["impair_states"] = serde_json::to_value(outbound.stats())?;
        value["bridge_presence"] = serde_json::json!({"appeared": bridge_presence.appeared(), "left": bridge_presence.left()});
        write_json(path, &value)?;
    }
    drop(bridge_presence);
    session.close()?;
    Ok(())
}
