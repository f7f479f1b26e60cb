//! The robot bridge: the robot's state in, a policy, walk commands out, and a watchdog.
//!
//! [`BridgeCore`] is the whole logic as a pure state machine; [`Bridge`] wires it to zenoh:
//! a subscriber on `naodrl/robot/<robot>/state` feeds [`BridgeCore::on_payload`], a timer thread
//! calls [`BridgeCore::on_tick`] four times per period, every command goes out on
//! `naodrl/robot/<robot>/cmd/walk` (and, with [`BridgeConfig::ros2_twist`], as a ROS 2 Twist), and
//! a liveliness token `naodrl/robot/<robot>/alive/bridge` announces the bridge. The robot's own
//! token coming back ([`BridgeCore::on_robot_appeared`]) starts its order afresh.
//!
//! Every local timer runs on [`mono_us`], a monotonic clock read at the moment of receipt;
//! the wall clock ([`now_us`]) only labels messages for logs.

mod core;
mod params;

pub use self::core::{BridgeCore, BridgeStats, Decision, DropReason, Tick};
#[cfg(test)]
pub(crate) use params::kicking;
pub use params::{BallLost, BridgeParams, WalkLimits};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;
use zenoh::Wait;

use crate::{keys, twist, LcmMessage, LinkError, LinkSession, RobotState, WalkCommand};

/// What the bridge asks for a command.
pub trait CommandPolicy {
    /// The walk command `[vx, vy, vtheta]` (mm/s, mm/s, deg/s) for a validated state.
    fn command(&mut self, state: &RobotState) -> [f64; 3];

    /// The loop was interrupted (the ball out of sight, the link down, the robot restarted):
    /// the steps since the last [`command`](Self::command) were not the policy's, so a
    /// learning policy must not connect its next update across them.
    fn interrupt(&mut self) {}
}

impl<F: FnMut(&RobotState) -> [f64; 3]> CommandPolicy for F {
    fn command(&mut self, state: &RobotState) -> [f64; 3] {
        self(state)
    }
}

/// Microseconds on this process's monotonic clock (from its first call): the clock of
/// every local timer (watchdog, time to live, gate timeout). It never jumps with NTP and
/// is never compared with another machine's.
pub fn mono_us() -> i64 {
    static START: OnceLock<Instant> = OnceLock::new();
    let start = *START.get_or_init(Instant::now);
    i64::try_from(start.elapsed().as_micros()).unwrap_or(i64::MAX)
}

/// Microseconds since the Unix epoch, the clock of `utime`: a label for logs only.
pub fn now_us() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_micros()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

/// Where and how a bridge runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// The robot id (the `<robot>` of the keys).
    pub robot: String,
    /// The core's parameters.
    pub params: BridgeParams,
    /// Also publish each command as a CDR `geometry_msgs/Twist` on this key (`--ros2-twist`).
    pub ros2_twist: Option<String>,
}

impl BridgeConfig {
    /// Default parameters for `robot` walking within `limits`, no ROS 2 output.
    pub fn new(robot: &str, limits: WalkLimits) -> Self {
        Self {
            robot: robot.to_owned(),
            params: BridgeParams::with_limits(limits),
            ros2_twist: None,
        }
    }
}

/// A boxed policy, so that a running [`Bridge`] need not be generic.
struct BoxedPolicy(Box<dyn CommandPolicy + Send>);

impl CommandPolicy for BoxedPolicy {
    fn command(&mut self, state: &RobotState) -> [f64; 3] {
        self.0.command(state)
    }

    fn interrupt(&mut self) {
        self.0.interrupt();
    }
}

type Core = BridgeCore<BoxedPolicy>;

struct Outputs {
    walk: zenoh::pubsub::Publisher<'static>,
    twist: Option<zenoh::pubsub::Publisher<'static>>,
}

impl Outputs {
    /// Publishes `cmd` with the wall clock as its `utime` label (the core's is monotonic).
    fn send(&self, cmd: &WalkCommand) {
        let cmd = WalkCommand {
            utime: now_us(),
            ..*cmd
        };
        // Errors here are counted nowhere else; a failed put on a live session is a
        // transport fault, reported on stderr.
        match cmd.encode() {
            Ok(bytes) => {
                if let Err(e) = self.walk.put(bytes).wait() {
                    eprintln!("naodrl-link bridge: walk command put failed: {e}");
                }
            }
            Err(e) => eprintln!("naodrl-link bridge: walk command encode failed: {e}"),
        }
        if let Some(p) = &self.twist {
            if let Err(e) = p.put(twist::twist_cdr(&cmd).to_vec()).wait() {
                eprintln!("naodrl-link bridge: twist put failed: {e}");
            }
        }
    }
}

fn lock(core: &Mutex<Core>) -> MutexGuard<'_, Core> {
    // A panic inside a policy poisons the lock; the core's state stays consistent (every
    // update is a few plain assignments), so keep going.
    core.lock().unwrap_or_else(|p| p.into_inner())
}

/// A running bridge. Dropping it (or [`Bridge::stop`]) stops the timer and undeclares
/// everything.
pub struct Bridge {
    core: Arc<Mutex<Core>>,
    outputs: Arc<Outputs>,
    running: Arc<AtomicBool>,
    ticker: Option<JoinHandle<()>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _robot_presence: zenoh::pubsub::Subscriber<()>,
    _token: zenoh::liveliness::LivelinessToken,
}

impl std::fmt::Debug for Bridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bridge")
            .field("stats", &self.stats())
            .finish()
    }
}

fn publisher(
    session: &zenoh::Session,
    key: String,
) -> Result<zenoh::pubsub::Publisher<'static>, LinkError> {
    session
        .declare_publisher(key.clone())
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(LinkError::zenoh(format!("declare publisher {key}")))
}

impl Bridge {
    /// Starts a bridge on `session` with `policy`.
    pub fn start<P: CommandPolicy + Send + 'static>(
        session: &LinkSession,
        config: &BridgeConfig,
        policy: P,
    ) -> Result<Self, LinkError> {
        let s = session.session();
        let outputs = Arc::new(Outputs {
            walk: publisher(s, keys::walk_command(&config.robot)?)?,
            twist: match &config.ros2_twist {
                Some(key) => Some(publisher(s, key.clone())?),
                None => None,
            },
        });
        let policy = BoxedPolicy(Box::new(policy));
        let core = Arc::new(Mutex::new(BridgeCore::new(
            &config.robot,
            config.params,
            policy,
            mono_us(),
        )));
        let state_key = keys::state(&config.robot)?;
        let running = Arc::new(AtomicBool::new(true));
        let subscriber = {
            let core = Arc::clone(&core);
            let outputs = Arc::clone(&outputs);
            let running = Arc::clone(&running);
            s.declare_subscriber(state_key.clone())
                .callback(move |sample| {
                    let bytes = sample.payload().to_bytes();
                    // The lock is held through the send, and `running` read under it, so
                    // that nothing is published after `stop_with_zero`'s last zero.
                    let mut core = lock(&core);
                    if !running.load(Ordering::Relaxed) {
                        return;
                    }
                    match core.on_payload(&bytes, mono_us()) {
                        Decision::Command(cmd) => outputs.send(&cmd),
                        Decision::Drop(DropReason::Malformed(e)) => {
                            eprintln!("naodrl-link bridge: malformed state dropped: {e}");
                        }
                        Decision::Drop(_) => {}
                    }
                })
                .wait()
                .map_err(LinkError::zenoh(format!("declare subscriber {state_key}")))?
        };
        let robot_presence = {
            let core = Arc::clone(&core);
            let key = keys::alive_robot(&config.robot)?;
            s.liveliness()
                .declare_subscriber(key.clone())
                .callback(move |sample| {
                    if sample.kind() == SampleKind::Put {
                        lock(&core).on_robot_appeared();
                    }
                })
                .wait()
                .map_err(LinkError::zenoh(format!(
                    "declare liveliness subscriber {key}"
                )))?
        };
        let token_key = keys::alive_bridge(&config.robot)?;
        let token = s
            .liveliness()
            .declare_token(token_key.clone())
            .wait()
            .map_err(LinkError::zenoh(format!("declare token {token_key}")))?;
        let ticker = {
            let core = Arc::clone(&core);
            let outputs = Arc::clone(&outputs);
            let running = Arc::clone(&running);
            let robot = config.robot.clone();
            let tick = Duration::from_secs_f64((config.params.period_s / 4.0).clamp(1e-3, 1.0));
            std::thread::Builder::new()
                .name(format!("naodrl-bridge-{robot}"))
                .spawn(move || {
                    while running.load(Ordering::Relaxed) {
                        std::thread::sleep(tick);
                        let t = lock(&core).on_tick(mono_us());
                        match t {
                            Tick::Idle => {}
                            Tick::WatchdogFired(cmd) => {
                                eprintln!(
                                    "naodrl-link bridge {robot}: no fresh state for {} s, \
                                     commanding zero",
                                    lock(&core).params().watchdog_s
                                );
                                outputs.send(&cmd);
                            }
                            Tick::Zero(cmd) => outputs.send(&cmd),
                        }
                    }
                })
                .map_err(|source| LinkError::Io {
                    path: "bridge timer thread".into(),
                    source,
                })?
        };
        Ok(Self {
            core,
            outputs,
            running,
            ticker: Some(ticker),
            _subscriber: subscriber,
            _robot_presence: robot_presence,
            _token: token,
        })
    }

    /// The counters so far.
    pub fn stats(&self) -> BridgeStats {
        lock(&self.core).stats()
    }

    /// Stops the timer and undeclares the subscriber, publishers and token.
    pub fn stop(mut self) {
        self.halt();
    }

    /// Stops the timer, publishes one last zero command (a bridge that exits on purpose
    /// leaves the robot standing at once, not after the robot's own timeout), and returns
    /// the final counters. Dropping the bridge then undeclares everything.
    pub fn stop_with_zero(mut self) -> BridgeStats {
        self.halt();
        let mut core = lock(&self.core);
        let cmd = core.zero_command(mono_us());
        self.outputs.send(&cmd);
        core.stats()
    }

    fn halt(&mut self) {
        self.running.store(false, Ordering::Relaxed);
        if let Some(t) = self.ticker.take() {
            // The thread only sleeps and ticks; it cannot panic but through a policy-free
            // path, so a join error carries nothing to report.
            let _ = t.join();
        }
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.halt();
    }
}
