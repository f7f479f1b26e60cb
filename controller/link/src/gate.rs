//! The robot side's command gate: the last valid walk command, and zero when commands stop.
//!
//! The robot (or its emulator) feeds every received payload to
//! [`RobotCommandGate::on_payload`] and asks [`RobotCommandGate::velocity`] once per control
//! period. The gate holds the robot at zero when no command has come for
//! [`GateParams::timeout_s`], or when the last command has expired (`utime + ttl_ms < now`).
//! Commands with NaN or infinite velocities, stale sequence numbers, or that are already
//! expired are dropped and counted. Time is in us since the Unix epoch.

use crate::lcm::LcmMessage;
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
    /// Commands whose sequence number was not newer than the last accepted one.
    pub stale_seq: u64,
    /// Commands already expired on arrival.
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
    last: Option<(WalkCommand, i64)>,
    stats: GateStats,
}

impl RobotCommandGate {
    /// A gate with no command yet (it answers zero).
    pub fn new(params: GateParams) -> Self {
        Self {
            params,
            last: None,
            stats: GateStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> GateStats {
        self.stats
    }

    /// Handles an encoded command; returns whether it was accepted.
    pub fn on_payload(&mut self, bytes: &[u8], now_us: i64) -> bool {
        match WalkCommand::decode(bytes) {
            Ok(cmd) => self.on_command(&cmd, now_us),
            Err(_) => {
                self.stats.malformed += 1;
                false
            }
        }
    }

    /// Handles a command received at `now_us`; returns whether it was accepted.
    pub fn on_command(&mut self, cmd: &WalkCommand, now_us: i64) -> bool {
        if !cmd.velocity().iter().all(|v| v.is_finite()) {
            self.stats.non_finite += 1;
            return false;
        }
        if self.last.is_some_and(|(last, _)| cmd.seq <= last.seq) {
            self.stats.stale_seq += 1;
            return false;
        }
        if cmd.expires_at_us() < now_us {
            self.stats.expired_on_arrival += 1;
            return false;
        }
        self.stats.accepted += 1;
        self.last = Some((*cmd, now_us));
        true
    }

    /// The gate's state at `now_us`.
    pub fn state(&self, now_us: i64) -> GateState {
        match self.last {
            None => GateState::Idle,
            Some((cmd, rx_us)) => {
                let timeout_us = (self.params.timeout_s * 1e6).round() as i64;
                if now_us.saturating_sub(rx_us) >= timeout_us {
                    GateState::TimedOut
                } else if cmd.expires_at_us() < now_us {
                    GateState::Expired
                } else {
                    GateState::Active
                }
            }
        }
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

    const T0: i64 = 1_700_000_000_000_000;
    const MS: i64 = 1000;

    fn cmd(seq: i64, utime: i64, ttl_ms: i32) -> WalkCommand {
        WalkCommand {
            utime,
            seq,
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
        assert!(g.on_command(&cmd(0, T0, 300), T0));
        assert_eq!(g.velocity(T0 + 300 * MS), [100.0, 10.0, -5.0]);
        // utime + ttl < now: expired, 1 us later.
        assert_eq!(g.velocity(T0 + 300 * MS + 1), [0.0; 3]);
        assert_eq!(g.state(T0 + 300 * MS + 1), GateState::Expired);
    }

    #[test]
    fn stops_when_commands_stop_coming() {
        let mut g = RobotCommandGate::new(GateParams::default());
        assert!(g.on_command(&cmd(0, T0, 10_000), T0));
        assert_eq!(g.state(T0 + 499 * MS), GateState::Active);
        assert_eq!(g.state(T0 + 500 * MS), GateState::TimedOut);
        assert_eq!(g.velocity(T0 + 500 * MS), [0.0; 3]);
        // A new command revives it.
        assert!(g.on_command(&cmd(1, T0 + 600 * MS, 10_000), T0 + 600 * MS));
        assert_eq!(g.velocity(T0 + 700 * MS), [100.0, 10.0, -5.0]);
    }

    #[test]
    fn rejects_nan_stale_sequence_expired_and_malformed() {
        let mut g = RobotCommandGate::new(GateParams::default());
        assert!(g.on_command(&cmd(5, T0, 1000), T0));
        let mut nan = cmd(6, T0, 1000);
        nan.vtheta = f64::NAN;
        assert!(!g.on_command(&nan, T0));
        assert!(!g.on_command(&cmd(5, T0, 1000), T0));
        assert!(!g.on_command(&cmd(4, T0, 1000), T0));
        assert!(!g.on_command(&cmd(7, T0 - 2000 * MS, 1000), T0));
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
        let good = cmd(8, T0, 1000).encode().unwrap();
        assert!(g.on_payload(&good, T0));
    }
}
