//! The robot side's command gate: the last valid walk command, and zero when commands stop.
//!
//! The robot (or its emulator) feeds every received payload to
//! [`RobotCommandGate::on_payload`] with the time of receipt on its own monotonic clock, and
//! asks [`RobotCommandGate::velocity`] once per control period. The gate holds the robot at
//! zero when no command has come for [`GateParams::timeout_s`], or when the last command has
//! expired: [`WalkCommand::live_for_us`] after its receipt, on the same clock. The bridge's
//! clock is never consulted, so clock skew between the machines changes nothing.
//!
//! Commands with NaN or infinite velocities, stale sequence numbers within the bridge's
//! session, from a session the bridge already left, or with no time to live left are
//! dropped and counted. A new bridge session (a restarted bridge), or the bridge's liveliness
//! token coming back ([`RobotCommandGate::on_bridge_appeared`]), starts afresh.

use crate::lcm::LcmMessage;
use crate::peer::{PeerOrder, SeqCheck};
use crate::WalkCommand;

/// Gate parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateParams {
    /// With no command for this long the robot stops, s (default 0.5, as twist_mux and
    /// diff_drive_controller).
    pub timeout_s: f64,
}

impl Default for GateParams {
    fn default() -> Self {
        Self { timeout_s: 0.5 }
    }
}

/// Counters of a gate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct GateStats {
    /// Commands accepted.
    pub accepted: u64,
    /// Payloads that did not decode.
    pub malformed: u64,
    /// Commands with a NaN or infinite velocity.
    pub non_finite: u64,
    /// Commands whose sequence number was not newer than the last accepted one of their
    /// session.
    pub stale_seq: u64,
    /// Commands from a bridge session that was replaced by a newer one.
    pub stale_session: u64,
    /// Bridge restarts seen as a new session id.
    pub bridge_restarts: u64,
    /// Commands with no time to live left on arrival (`age_us >= ttl_ms`).
    pub expired_on_arrival: u64,
}

/// Why the gate answers zero, or that it passes a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum GateState {
    /// No command yet.
    Idle,
    /// The last command is live and passed through.
    Active,
    /// The last command's time to live has passed.
    Expired,
    /// No command for `timeout_s`.
    TimedOut,
}

/// The robot side's command gate.
#[derive(Debug, Clone, Default)]
pub struct RobotCommandGate {
    params: GateParams,
    order: PeerOrder,
    /// The last accepted command and its time of receipt.
    last: Option<(WalkCommand, i64)>,
    stats: GateStats,
}

impl RobotCommandGate {
    /// A gate with no command yet (it answers zero).
    pub fn new(params: GateParams) -> Self {
        Self {
            params,
            order: PeerOrder::default(),
            last: None,
            stats: GateStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> GateStats {
        self.stats
    }

    /// The bridge's liveliness token (re)appeared: the next command starts afresh, whatever
    /// its session and sequence number.
    pub fn on_bridge_appeared(&mut self) {
        self.order.forget();
    }

    /// Handles an encoded command received at `now_us` (monotonic); returns whether it was
    /// accepted.
    pub fn on_payload(&mut self, bytes: &[u8], now_us: i64) -> bool {
        match WalkCommand::decode(bytes) {
            Ok(cmd) => self.on_command(&cmd, now_us),
            Err(_) => {
                self.stats.malformed += 1;
                false
            }
        }
    }

    /// Handles a command received at `now_us` (monotonic); returns whether it was accepted.
    pub fn on_command(&mut self, cmd: &WalkCommand, now_us: i64) -> bool {
        if !cmd.velocity().iter().all(|v| v.is_finite()) {
            self.stats.non_finite += 1;
            return false;
        }
        if cmd.live_for_us() == 0 {
            self.stats.expired_on_arrival += 1;
            return false;
        }
        match self.order.check(cmd.session, cmd.seq) {
            SeqCheck::Next => {}
            SeqCheck::NewSession { restart } => {
                self.stats.bridge_restarts += u64::from(restart);
            }
            SeqCheck::Duplicate | SeqCheck::OutOfOrder => {
                self.stats.stale_seq += 1;
                return false;
            }
            SeqCheck::StaleSession => {
                self.stats.stale_session += 1;
                return false;
            }
        }
        self.stats.accepted += 1;
        self.last = Some((*cmd, now_us));
        true
    }

    /// The gate's state at `now_us` (monotonic).
    pub fn state(&self, now_us: i64) -> GateState {
        match self.last {
            None => GateState::Idle,
            Some((cmd, rx_us)) => {
                let timeout_us = (self.params.timeout_s * 1e6).round() as i64;
                let age = now_us.saturating_sub(rx_us);
                if age >= timeout_us {
                    GateState::TimedOut
                } else if age > cmd.live_for_us() {
                    GateState::Expired
                } else {
                    GateState::Active
                }
            }
        }
    }

    /// The last accepted command and its time of receipt, if any.
    pub fn last(&self) -> Option<(WalkCommand, i64)> {
        self.last
    }

    /// The velocity to walk at `now_us`: the last command's while it is live, else zero.
    pub fn velocity(&self, now_us: i64) -> [f64; 3] {
        match (self.state(now_us), self.last) {
            (GateState::Active, Some((cmd, _))) => cmd.velocity(),
            _ => [0.0; 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T0: i64 = 5_000_000;
    const MS: i64 = 1000;
    const BRIDGE: i64 = 77;

    fn cmd(seq: i64, age_us: i32, ttl_ms: i32) -> WalkCommand {
        WalkCommand {
            utime: 0,
            seq,
            session: BRIDGE,
            age_us,
            vx: 100.0,
            vy: 10.0,
            vtheta: -5.0,
            ttl_ms,
        }
    }

    #[test]
    fn passes_a_live_command_and_stops_at_expiry() {
        let mut g = RobotCommandGate::new(GateParams { timeout_s: 10.0 });
        assert_eq!(g.velocity(T0), [0.0; 3]);
        assert_eq!(g.state(T0), GateState::Idle);
        assert!(g.on_command(&cmd(1, 0, 300), T0));
        assert_eq!(g.velocity(T0 + 300 * MS), [100.0, 10.0, -5.0]);
        // 300 ms after receipt, expired 1 us later.
        assert_eq!(g.velocity(T0 + 300 * MS + 1), [0.0; 3]);
        assert_eq!(g.state(T0 + 300 * MS + 1), GateState::Expired);
    }

    #[test]
    fn the_senders_age_shortens_the_time_to_live_and_its_clock_is_ignored() {
        let mut g = RobotCommandGate::new(GateParams { timeout_s: 10.0 });
        // 100 ms old when sent: live for 200 ms after receipt.
        let mut c = cmd(1, 100_000, 300);
        // The bridge's wall clock 10 s ahead or behind changes nothing.
        for utime in [i64::MIN, -10_000_000, 10_000_000_000_000] {
            c.utime = utime;
            let mut g2 = RobotCommandGate::new(GateParams { timeout_s: 10.0 });
            assert!(g2.on_command(&c, T0));
            assert_eq!(g2.state(T0 + 200 * MS), GateState::Active);
            assert_eq!(g2.state(T0 + 200 * MS + 1), GateState::Expired);
        }
        assert!(g.on_command(&c, T0));
        // Older than its time to live when sent: refused.
        assert!(!g.on_command(&cmd(2, 300_000, 300), T0));
        assert_eq!(g.stats().expired_on_arrival, 1);
    }

    #[test]
    fn stops_when_commands_stop_coming() {
        let mut g = RobotCommandGate::new(GateParams::default());
        assert!(g.on_command(&cmd(1, 0, 10_000), T0));
        assert_eq!(g.state(T0 + 499 * MS), GateState::Active);
        assert_eq!(g.state(T0 + 500 * MS), GateState::TimedOut);
        assert_eq!(g.velocity(T0 + 500 * MS), [0.0; 3]);
        // A new command revives it.
        assert!(g.on_command(&cmd(2, 0, 10_000), T0 + 600 * MS));
        assert_eq!(g.velocity(T0 + 700 * MS), [100.0, 10.0, -5.0]);
    }

    #[test]
    fn a_restarted_bridge_is_let_in_at_once_and_its_old_self_is_not() {
        let mut g = RobotCommandGate::new(GateParams::default());
        assert!(g.on_command(&cmd(500, 0, 600), T0));
        // The restarted bridge: a new session, seq 1 again.
        let mut fresh = cmd(1, 0, 600);
        fresh.session = BRIDGE + 1;
        fresh.vx = 42.0;
        assert!(g.on_command(&fresh, T0 + MS));
        assert_eq!(g.velocity(T0 + 2 * MS)[0], 42.0);
        // A delayed command of the old bridge does not take over again.
        assert!(!g.on_command(&cmd(501, 0, 600), T0 + 3 * MS));
        let s = g.stats();
        assert_eq!((s.bridge_restarts, s.stale_session), (1, 1));
        // A bridge without session ids (0) that restarts is let in when its token returns.
        let mut g = RobotCommandGate::new(GateParams::default());
        let mut c = cmd(9, 0, 600);
        c.session = 0;
        assert!(g.on_command(&c, T0));
        c.seq = 1;
        assert!(!g.on_command(&c, T0));
        g.on_bridge_appeared();
        assert!(g.on_command(&c, T0));
    }

    #[test]
    fn rejects_nan_stale_sequence_expired_and_malformed() {
        let mut g = RobotCommandGate::new(GateParams::default());
        assert!(g.on_command(&cmd(5, 0, 1000), T0));
        let mut nan = cmd(6, 0, 1000);
        nan.vtheta = f64::NAN;
        assert!(!g.on_command(&nan, T0));
        assert!(!g.on_command(&cmd(5, 0, 1000), T0));
        assert!(!g.on_command(&cmd(4, 0, 1000), T0));
        assert!(!g.on_command(&cmd(7, 0, 0), T0));
        assert!(!g.on_payload(&[0; 12], T0));
        let s = g.stats();
        assert_eq!(
            (
                s.accepted,
                s.non_finite,
                s.stale_seq,
                s.expired_on_arrival,
                s.malformed
            ),
            (1, 1, 2, 1, 1)
        );
        // The accepted command still rules.
        assert_eq!(g.velocity(T0 + MS), [100.0, 10.0, -5.0]);
        let good = cmd(8, 0, 1000).encode().unwrap();
        assert!(g.on_payload(&good, T0));
    }
}
