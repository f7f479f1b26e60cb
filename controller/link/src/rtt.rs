//! Round-trip time through the bridge on loopback, and the time a restarted robot needs to
//! walk again, for `naodrl bench`.
//!
//! A robot-side session publishes a state, the [`Bridge`] (in its own session) answers with
//! a walk command, and the robot side times the answer. Messages go one at a time; the first
//! [`WARMUP`] are not counted.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use zenoh::qos::{CongestionControl, Priority};
use zenoh::Wait;

use crate::bridge::{now_us, Bridge, BridgeConfig, BridgeParams, WalkLimits};
use crate::{keys, LcmMessage, LinkError, LinkSession, RobotState, SessionConfig, WalkCommand};

/// Round trips run before measuring.
pub const WARMUP: usize = 20;

/// How long to wait for one answer, ms.
pub const REPLY_TIMEOUT_MS: u64 = 1000;

/// Round-trip statistics, us.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RttStats {
    /// Round trips measured.
    pub n: usize,
    /// Median, us.
    pub p50_us: f64,
    /// 99th percentile, us.
    pub p99_us: f64,
    /// Mean, us.
    pub mean_us: f64,
    /// Largest, us.
    pub max_us: f64,
}

impl RttStats {
    /// Statistics of a sample (nearest-rank percentiles); all zero when empty.
    pub fn from_samples(mut us: Vec<f64>) -> Self {
        if us.is_empty() {
            return Self::default();
        }
        us.sort_by(f64::total_cmp);
        let n = us.len();
        let rank = |p: f64| us[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        Self {
            n,
            p50_us: rank(0.50),
            p99_us: rank(0.99),
            mean_us: us.iter().sum::<f64>() / n as f64,
            max_us: us[n - 1],
        }
    }
}

/// Measures `n` state -> bridge -> command round trips on the loopback `endpoint`
/// (e.g. `tcp/127.0.0.1:7447`).
pub fn measure_bridge_rtt(n: usize, endpoint: &str) -> Result<RttStats, LinkError> {
    let cfg = SessionConfig {
        endpoint: endpoint.to_owned(),
        ..SessionConfig::default()
    };
    let robot_side = LinkSession::open(&cfg)?;
    let bridge_side = LinkSession::open(&cfg)?;
    let robot = format!("rtt{}", std::process::id());
    let params = BridgeParams {
        // The bench runs for a while before the first state: no watchdog noise.
        watchdog_s: 3600.0,
        // The policy echoes rho as vx, so the limits must let it through.
        ..BridgeParams::with_limits(WalkLimits::NONE)
    };
    let config = BridgeConfig {
        robot: robot.clone(),
        params,
        ros2_twist: None,
    };
    let bridge = Bridge::start(&bridge_side, &config, |s: &RobotState| [s.rho, 0.0, 0.0])?;
    let (_sub, publisher, rx) = robot_end(robot_side.session(), &robot, CongestionControl::Block)?;
    let timeout = Duration::from_millis(REPLY_TIMEOUT_MS);
    let mut samples = Vec::with_capacity(n);
    let mut state = RobotState {
        robot_id: robot,
        psi: 1000.0,
        ball_seen: true,
        ..RobotState::default()
    };
    let total = n + WARMUP;
    // Declarations propagate asynchronously: retry the first message until it is answered.
    let mut i = 0;
    let mut first_tries = 0;
    while i < total {
        state.seq += 1;
        state.rho = (i % 10_000) as f64 + 1.0;
        state.utime = now_us();
        let bytes = state.encode()?;
        let t0 = Instant::now();
        publisher
            .put(bytes)
            .wait()
            .map_err(LinkError::zenoh("put rtt state"))?;
        let answered = loop {
            match rx.recv_timeout(timeout.saturating_sub(t0.elapsed())) {
                Ok(cmd) if cmd.vx == state.rho => break true,
                Ok(_) => continue,
                Err(_) => break false,
            }
        };
        if answered {
            if i >= WARMUP {
                samples.push(t0.elapsed().as_secs_f64() * 1e6);
            }
            i += 1;
        } else if i == 0 && first_tries < 5 {
            first_tries += 1;
        } else {
            return Err(LinkError::NoReply {
                timeout_ms: REPLY_TIMEOUT_MS,
                got: samples.len(),
                wanted: n,
            });
        }
    }
    bridge.stop();
    // Closing is best effort once the numbers are in.
    let _ = bridge_side.close();
    let _ = robot_side.close();
    Ok(RttStats::from_samples(samples))
}

/// The robot's end of a measurement on `s`: every walk command for `robot` into a channel
/// (keep the subscriber alive while reading it), and a real-time state publisher.
#[allow(clippy::type_complexity)] // The three handles the two measurements use.
fn robot_end(
    s: &zenoh::Session,
    robot: &str,
    congestion: CongestionControl,
) -> Result<
    (
        zenoh::pubsub::Subscriber<()>,
        zenoh::pubsub::Publisher<'static>,
        mpsc::Receiver<WalkCommand>,
    ),
    LinkError,
> {
    let (tx, rx) = mpsc::channel::<WalkCommand>();
    let sub = s
        .declare_subscriber(keys::walk_command(robot)?)
        .callback(move |sample| {
            if let Ok(cmd) = WalkCommand::decode(&sample.payload().to_bytes()) {
                // The receiver lives until the end of the measurement.
                let _ = tx.send(cmd);
            }
        })
        .wait()
        .map_err(LinkError::zenoh("declare robot-side subscriber"))?;
    let publisher = s
        .declare_publisher(keys::state(robot)?)
        .congestion_control(congestion)
        .priority(Priority::RealTime)
        .express(true)
        .wait()
        .map_err(LinkError::zenoh("declare robot-side publisher"))?;
    Ok((sub, publisher, rx))
}

/// Measures `restarts` robot restarts against one running bridge on the loopback
/// `endpoint`: each time a new robot session (a new zenoh session, a new session id, seq
/// again at 1, after the previous one reached seq 100) sends a state every `period_ms`
/// until a walking command answers it. Returns the times, first state to walking command,
/// in us.
pub fn measure_restart_to_walk(
    restarts: usize,
    period_ms: u64,
    endpoint: &str,
) -> Result<RttStats, LinkError> {
    let cfg = SessionConfig {
        endpoint: endpoint.to_owned(),
        ..SessionConfig::default()
    };
    let bridge_side = LinkSession::open(&cfg)?;
    let robot = format!("restart{}", std::process::id());
    let config = BridgeConfig {
        robot: robot.clone(),
        params: BridgeParams::with_limits(WalkLimits::NONE),
        ros2_twist: None,
    };
    let bridge = Bridge::start(&bridge_side, &config, |_: &RobotState| [100.0, 0.0, 0.0])?;
    let timeout = Duration::from_millis(REPLY_TIMEOUT_MS * 5);
    let mut samples = Vec::with_capacity(restarts);
    for _ in 0..restarts {
        let robot_side = LinkSession::open(&cfg)?;
        let (_sub, publisher, rx) =
            robot_end(robot_side.session(), &robot, CongestionControl::Drop)?;
        let mut state = RobotState {
            session: crate::peer::new_session_id(),
            robot_id: robot.clone(),
            rho: 500.0,
            psi: 1000.0,
            ball_seen: true,
            ..RobotState::default()
        };
        let t0 = Instant::now();
        let walked = loop {
            state.seq += 1;
            state.utime = now_us();
            publisher
                .put(state.encode()?)
                .wait()
                .map_err(LinkError::zenoh("put restart state"))?;
            let next = Instant::now() + Duration::from_millis(period_ms);
            let answered = loop {
                match rx.recv_timeout(next.saturating_duration_since(Instant::now())) {
                    Ok(cmd) if cmd.vx > 0.0 => break true,
                    Ok(_) => continue,
                    Err(_) => break false,
                }
            };
            if answered {
                break Some(t0.elapsed());
            }
            if t0.elapsed() > timeout {
                break None;
            }
        };
        let Some(walked) = walked else {
            return Err(LinkError::NoReply {
                timeout_ms: REPLY_TIMEOUT_MS * 5,
                got: samples.len(),
                wanted: restarts,
            });
        };
        samples.push(walked.as_secs_f64() * 1e6);
        // Run on to seq 100, so that the next session starts far below it.
        while state.seq < 100 {
            state.seq += 1;
            publisher
                .put(state.encode()?)
                .wait()
                .map_err(LinkError::zenoh("put restart state"))?;
        }
        drop(publisher);
        // The robot "crashes": its session goes without a word to the bridge.
        let _ = robot_side.close();
    }
    bridge.stop();
    let _ = bridge_side.close();
    Ok(RttStats::from_samples(samples))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let s = RttStats::from_samples((1..=100).rev().map(f64::from).collect());
        assert_eq!(
            (s.n, s.p50_us, s.p99_us, s.max_us, s.mean_us),
            (100, 50.0, 99.0, 100.0, 50.5)
        );
        assert_eq!(RttStats::from_samples(vec![]), RttStats::default());
    }

    #[test]
    fn a_restarted_robot_walks_again_at_once() {
        let s = measure_restart_to_walk(5, 20, "tcp/127.0.0.1:27462").unwrap();
        assert_eq!(s.n, 5);
        // Far inside the watchdog (0.8 s): no restart is locked out.
        assert!(s.max_us < 800_000.0, "{s:?}");
        eprintln!("restart to walk: {s:?}");
    }

    #[test]
    fn measures_on_a_private_port() {
        let s = measure_bridge_rtt(2000, "tcp/127.0.0.1:27461").unwrap();
        assert_eq!(s.n, 2000);
        assert!(s.p50_us > 0.0 && s.p50_us <= s.p99_us && s.p99_us <= s.max_us);
        eprintln!("bridge rtt: {s:?}");
    }
}
