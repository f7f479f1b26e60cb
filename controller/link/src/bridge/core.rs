use super::{BallLost, BridgeParams, CommandPolicy};
use crate::lcm::{LcmError, LcmMessage};
use crate::peer::{PeerOrder, SeqCheck};
use crate::{RobotState, WalkCommand};

/// Counters of a bridge, all since it started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct BridgeStats {
    /// State payloads received (all, good or bad).
    pub received: u64,
    /// States accepted and answered with a command (the ball-not-seen ones included).
    pub accepted: u64,
    /// Commands issued (policy answers, safe commands and watchdog zeros).
    pub commands: u64,
    /// States dropped because their sequence number was already seen in their session.
    pub duplicates: u64,
    /// States dropped because a newer sequence number was already seen in their session.
    pub out_of_order: u64,
    /// States from a session the robot already left (a restarted robot's stragglers).
    pub stale_session: u64,
    /// Robot restarts seen as a new session id.
    pub robot_restarts: u64,
    /// Times the robot's liveliness token came back while a robot session was current
    /// (its order is then forgotten).
    pub robot_reappeared: u64,
    /// States dropped because the robot reported them older than `max_state_age_s`.
    pub late: u64,
    /// Payloads that did not decode.
    pub malformed: u64,
    /// States rejected for NaN, infinite or out-of-range values.
    pub invalid: u64,
    /// States from another robot id.
    pub wrong_robot: u64,
    /// States without the ball in sight, answered with the safe command (no policy, no
    /// learning).
    pub ball_lost: u64,
    /// Policy answers that were not finite (replaced by zero).
    pub policy_invalid: u64,
    /// Commands changed by clamping.
    pub clamped: u64,
    /// Times the watchdog fired (a fresh state had not come in time).
    pub watchdog_trips: u64,
    /// Zero commands sent by the watchdog.
    pub watchdog_zeros: u64,
}

/// Why a state was dropped.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DropReason {
    /// Its sequence number was already accepted in its session.
    Duplicate,
    /// A newer sequence number was already accepted in its session.
    OutOfOrder,
    /// Its session is one the robot already left.
    StaleSession,
    /// The robot reports it older than `max_state_age_s`.
    Late,
    /// It did not decode.
    Malformed(LcmError),
    /// A value is NaN, infinite or out of range; names the member.
    Invalid(&'static str),
    /// It is from another robot.
    WrongRobot,
}

/// What to do about one state.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// Publish this command.
    Command(WalkCommand),
    /// Publish nothing; the state was dropped.
    Drop(DropReason),
}

/// What to do at a timer tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tick {
    /// Nothing: states are fresh, or the last watchdog zero is recent.
    Idle,
    /// The watchdog just fired: publish this zero command and log it.
    WatchdogFired(WalkCommand),
    /// Still stale: publish this zero command again (once per period).
    Zero(WalkCommand),
}

/// The bridge's logic as a pure state machine: states in, commands out, a watchdog, and
/// counters.
///
/// Time is in us on the caller's monotonic clock ([`mono_us`](super::mono_us) in the
/// [`Bridge`](super::Bridge)), read at the moment a state is received: no time stamp of
/// the robot's is ever compared with it, so clock skew and NTP steps change nothing. The
/// `utime` of the commands it makes is that clock too; the `Bridge` stamps its wall clock
/// over it when publishing.
#[derive(Debug, Clone)]
pub struct BridgeCore<P> {
    robot: String,
    params: BridgeParams,
    policy: P,
    session: i64,
    order: PeerOrder,
    /// Time of the last accepted state, or of the start.
    last_fresh_us: i64,
    stale: bool,
    last_zero_us: i64,
    next_seq: i64,
    stats: BridgeStats,
}

fn us(s: f64) -> i64 {
    // Saturating float-to-int conversion; infinity maps to i64::MAX.
    (s * 1e6).round() as i64
}

impl<P: CommandPolicy> BridgeCore<P> {
    /// A bridge for `robot`, started at `now_us`, with a fresh random session id. The
    /// watchdog counts from the start.
    pub fn new(robot: &str, params: BridgeParams, policy: P, now_us: i64) -> Self {
        Self {
            robot: robot.to_owned(),
            params,
            policy,
            session: crate::peer::new_session_id(),
            order: PeerOrder::default(),
            last_fresh_us: now_us,
            stale: false,
            last_zero_us: i64::MIN,
            next_seq: 1,
            stats: BridgeStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> BridgeStats {
        self.stats
    }

    /// The parameters.
    pub fn params(&self) -> &BridgeParams {
        &self.params
    }

    /// This bridge's session id, carried by every command.
    pub fn session(&self) -> i64 {
        self.session
    }

    /// Whether the watchdog holds the robot at zero.
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// The robot's liveliness token (re)appeared: whatever session and sequence number come
    /// next start afresh, so that a restarted robot that reuses its session id (or sends
    /// none, 0) is not locked out.
    pub fn on_robot_appeared(&mut self) {
        if self.order.forget() {
            self.stats.robot_reappeared += 1;
            self.policy.interrupt();
        }
    }

    /// Handles an encoded state payload received at `now_us`.
    pub fn on_payload(&mut self, bytes: &[u8], now_us: i64) -> Decision {
        match RobotState::decode(bytes) {
            Ok(state) => self.on_state(&state, now_us),
            Err(e) => {
                self.stats.received += 1;
                self.stats.malformed += 1;
                Decision::Drop(DropReason::Malformed(e))
            }
        }
    }

    /// Handles a decoded state received at `now_us`: validity, robot, session, sequence and
    /// age checks, then the policy (or the safe command when the ball is not seen),
    /// clamping, and the command.
    pub fn on_state(&mut self, state: &RobotState, now_us: i64) -> Decision {
        self.stats.received += 1;
        let reason = if state.robot_id != self.robot {
            self.stats.wrong_robot += 1;
            Some(DropReason::WrongRobot)
        } else if let Some(member) = self.invalid_member(state) {
            self.stats.invalid += 1;
            Some(DropReason::Invalid(member))
        } else if f64::from(state.age_us) > self.params.max_state_age_s * 1e6 {
            self.stats.late += 1;
            Some(DropReason::Late)
        } else {
            match self.order.check(state.session, state.seq) {
                SeqCheck::Next => None,
                SeqCheck::NewSession { restart } => {
                    if restart {
                        self.stats.robot_restarts += 1;
                        self.policy.interrupt();
                    }
                    None
                }
                SeqCheck::Duplicate => {
                    self.stats.duplicates += 1;
                    Some(DropReason::Duplicate)
                }
                SeqCheck::OutOfOrder => {
                    self.stats.out_of_order += 1;
                    Some(DropReason::OutOfOrder)
                }
                SeqCheck::StaleSession => {
                    self.stats.stale_session += 1;
                    Some(DropReason::StaleSession)
                }
            }
        };
        if let Some(reason) = reason {
            return Decision::Drop(reason);
        }
        self.last_fresh_us = now_us;
        if self.stale {
            // The link was down: the steps in between were not the policy's.
            self.policy.interrupt();
        }
        self.stale = false;
        self.stats.accepted += 1;
        let raw = if state.ball_seen {
            self.policy.command(state)
        } else {
            self.stats.ball_lost += 1;
            self.policy.interrupt();
            match self.params.ball_lost {
                BallLost::Stop => [0.0; 3],
                BallLost::Turn { vtheta } => [0.0, 0.0, vtheta],
            }
        };
        let v = if raw.iter().all(|x| x.is_finite()) {
            let (v, moved) = self.params.limits.clamp(raw);
            self.stats.clamped += u64::from(moved);
            v
        } else {
            self.stats.policy_invalid += 1;
            [0.0; 3]
        };
        Decision::Command(self.command(v, state.age_us.max(0), now_us))
    }

    /// Advances the watchdog. Call it a few times per period.
    pub fn on_tick(&mut self, now_us: i64) -> Tick {
        let age = now_us.saturating_sub(self.last_fresh_us);
        if age < us(self.params.watchdog_s) {
            return Tick::Idle;
        }
        if !self.stale {
            self.stale = true;
            self.stats.watchdog_trips += 1;
            self.stats.watchdog_zeros += 1;
            self.last_zero_us = now_us;
            return Tick::WatchdogFired(self.command([0.0; 3], 0, now_us));
        }
        if now_us.saturating_sub(self.last_zero_us) >= us(self.params.period_s) {
            self.stats.watchdog_zeros += 1;
            self.last_zero_us = now_us;
            return Tick::Zero(self.command([0.0; 3], 0, now_us));
        }
        Tick::Idle
    }

    /// A zero command, counted like the others: for a bridge that stops on purpose and
    /// leaves the robot standing rather than walking on until its own timeout.
    pub fn zero_command(&mut self, now_us: i64) -> WalkCommand {
        self.command([0.0; 3], 0, now_us)
    }

    fn command(&mut self, v: [f64; 3], age_us: i32, now_us: i64) -> WalkCommand {
        self.stats.commands += 1;
        let seq = self.next_seq;
        self.next_seq += 1;
        WalkCommand {
            utime: now_us,
            seq,
            session: self.session,
            age_us,
            vx: v[0],
            vy: v[1],
            vtheta: v[2],
            ttl_ms: self.params.command_ttl_ms,
        }
    }

    fn invalid_member(&self, s: &RobotState) -> Option<&'static str> {
        let d = self.params.max_distance_mm;
        let dist = |x: f64| x.is_finite() && (0.0..=d).contains(&x);
        let angle = |x: f64| x.is_finite() && (-180.0..=180.0).contains(&x);
        let coord = |x: f64| x.is_finite() && x.abs() <= d;
        // Without the ball in sight the observation is not used: it may hold anything.
        let seen = s.ball_seen;
        if seen && !dist(s.rho) {
            Some("rho")
        } else if seen && !angle(s.gamma) {
            Some("gamma")
        } else if seen && !angle(s.phi) {
            Some("phi")
        } else if seen && !dist(s.psi) {
            Some("psi")
        } else if !coord(s.odometry[0]) || !coord(s.odometry[1]) || !s.odometry[2].is_finite() {
            Some("odometry")
        } else if !s.velocity.iter().all(|v| v.is_finite()) {
            Some("velocity")
        } else if !s.reward.iter().all(|r| r.is_finite()) {
            Some("reward")
        } else if s.episode < 0 {
            Some("episode")
        } else if s.age_us < 0 {
            Some("age_us")
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests;
