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
mod tests {
    use super::*;
    use crate::LcmMessage;

    /// The bridge's monotonic clock at start, us.
    const T0: i64 = 3_000_000;
    const MS: i64 = 1000;
    const ROBOT: i64 = 0x5eed;

    /// A state of the robot's session `ROBOT`; its `utime` is the robot's wall clock, which
    /// the bridge never compares with its own.
    fn state(seq: i64, age_us: i32) -> RobotState {
        RobotState {
            utime: 1_700_000_000_000_000 + seq,
            seq,
            session: ROBOT,
            age_us,
            robot_id: "nao".into(),
            rho: 500.0,
            gamma: 10.0,
            phi: -20.0,
            psi: 1500.0,
            ball_seen: true,
            odometry: [0.0; 3],
            ..RobotState::default()
        }
    }

    /// The high-quality kicking source's far branch: vx 120, vy -0.1 phi, vth gamma.
    fn hq(s: &RobotState) -> [f64; 3] {
        [120.0, -0.1 * s.phi, s.gamma]
    }

    fn core() -> BridgeCore<fn(&RobotState) -> [f64; 3]> {
        BridgeCore::new(
            "nao",
            BridgeParams::default(),
            hq as fn(&RobotState) -> [f64; 3],
            T0,
        )
    }

    #[test]
    fn a_state_gets_the_policy_command() {
        let mut c = core();
        let d = c.on_state(&state(1, 2500), T0 + 5 * MS);
        let Decision::Command(cmd) = d else {
            panic!("{d:?}")
        };
        assert_eq!(cmd.velocity(), [120.0, 2.0, 10.0]);
        // Its first command: seq 1 of the bridge's session, carrying the state's age.
        assert_eq!(
            (cmd.utime, cmd.seq, cmd.session, cmd.age_us, cmd.ttl_ms),
            (T0 + 5 * MS, 1, c.session(), 2500, 600)
        );
        assert_ne!(c.session(), 0);
        assert_eq!(c.stats().accepted, 1);
    }

    #[test]
    fn watchdog_fires_at_the_stated_time_and_not_before() {
        let mut c = core();
        assert!(matches!(c.on_state(&state(1, 0), T0), Decision::Command(_)));
        // 0.8 s after the last fresh state, not 1 us before.
        assert_eq!(c.on_tick(T0 + 800 * MS - 1), Tick::Idle);
        assert!(!c.is_stale());
        let Tick::WatchdogFired(z) = c.on_tick(T0 + 800 * MS) else {
            panic!()
        };
        assert_eq!(z.velocity(), [0.0; 3]);
        assert!(c.is_stale());
        // Repeated once per period while stale, counted once as a trip.
        assert_eq!(c.on_tick(T0 + 900 * MS), Tick::Idle);
        assert!(matches!(c.on_tick(T0 + 1000 * MS), Tick::Zero(_)));
        assert_eq!(c.stats().watchdog_trips, 1);
        assert_eq!(c.stats().watchdog_zeros, 2);
        // A fresh state clears it; the next trip is counted again.
        let now = T0 + 1100 * MS;
        assert!(matches!(
            c.on_state(&state(2, 0), now),
            Decision::Command(_)
        ));
        assert!(!c.is_stale());
        assert_eq!(c.on_tick(now + 799 * MS), Tick::Idle);
        assert!(matches!(c.on_tick(now + 800 * MS), Tick::WatchdogFired(_)));
        assert_eq!(c.stats().watchdog_trips, 2);
    }

    #[test]
    fn watchdog_counts_from_the_start_when_no_state_comes() {
        let mut c = core();
        assert_eq!(c.on_tick(T0 + 799 * MS), Tick::Idle);
        assert!(matches!(c.on_tick(T0 + 800 * MS), Tick::WatchdogFired(_)));
    }

    #[test]
    fn a_watchdog_parameter_of_half_a_second_is_honoured() {
        let params = BridgeParams {
            watchdog_s: 0.5,
            ..BridgeParams::default()
        };
        let mut c = BridgeCore::new("nao", params, hq as fn(&RobotState) -> [f64; 3], T0);
        assert_eq!(c.on_tick(T0 + 499 * MS), Tick::Idle);
        assert!(matches!(c.on_tick(T0 + 500 * MS), Tick::WatchdogFired(_)));
    }

    #[test]
    fn duplicates_out_of_order_and_late_are_dropped_and_counted() {
        let mut c = core();
        assert!(matches!(c.on_state(&state(5, 0), T0), Decision::Command(_)));
        assert_eq!(
            c.on_state(&state(5, 0), T0),
            Decision::Drop(DropReason::Duplicate)
        );
        assert_eq!(
            c.on_state(&state(3, 0), T0),
            Decision::Drop(DropReason::OutOfOrder)
        );
        // Gaps are fine (loss), as long as the sequence moves forward.
        assert!(matches!(
            c.on_state(&state(9, 0), T0 + MS),
            Decision::Command(_)
        ));
        // Late: the robot says its perception is more than 0.8 s old.
        let now = T0 + 2000 * MS;
        assert_eq!(
            c.on_state(&state(10, 800_001), now),
            Decision::Drop(DropReason::Late)
        );
        assert!(matches!(
            c.on_state(&state(11, 800_000), now),
            Decision::Command(_)
        ));
        let s = c.stats();
        assert_eq!(
            (s.duplicates, s.out_of_order, s.late, s.accepted, s.received),
            (1, 1, 1, 3, 6)
        );
        // Dropped states do not feed the watchdog.
        assert_eq!(c.on_tick(now + 799 * MS), Tick::Idle);
    }

    #[test]
    fn the_robots_wall_clock_is_never_compared_with_the_bridges() {
        // 10 s ahead, 10 s behind, or nonsense: every state is answered.
        let mut c = core();
        for (k, utime) in [
            (1, 10_000_000),
            (2, -10_000_000),
            (3, i64::MIN),
            (4, i64::MAX),
        ] {
            let mut s = state(k, 0);
            s.utime = utime;
            assert!(matches!(c.on_state(&s, T0 + k * MS), Decision::Command(_)));
        }
        assert_eq!(c.stats().late, 0);
    }

    #[test]
    fn a_restarted_robot_is_answered_at_once_and_its_old_session_is_not() {
        let mut c = core();
        for k in 1..=100 {
            assert!(matches!(
                c.on_state(&state(k, 0), T0 + k * MS),
                Decision::Command(_)
            ));
        }
        // The robot restarts: a new session, seq 1 again, answered at once.
        let mut fresh = state(1, 0);
        fresh.session = ROBOT + 1;
        let now = T0 + 200 * MS;
        assert!(matches!(c.on_state(&fresh, now), Decision::Command(_)));
        fresh.seq = 2;
        assert!(matches!(c.on_state(&fresh, now + MS), Decision::Command(_)));
        // A straggler of the old session is dropped, not taken for the current one.
        assert_eq!(
            c.on_state(&state(101, 0), now + 2 * MS),
            Decision::Drop(DropReason::StaleSession)
        );
        // A robot that sends no session id (0) restarts: its token coming back lets it in.
        let mut c = core();
        let mut s = state(40, 0);
        s.session = 0;
        assert!(matches!(c.on_state(&s, T0), Decision::Command(_)));
        s.seq = 1;
        assert_eq!(c.on_state(&s, T0), Decision::Drop(DropReason::OutOfOrder));
        c.on_robot_appeared();
        assert!(matches!(c.on_state(&s, T0), Decision::Command(_)));
        let st = c.stats();
        assert_eq!((st.robot_reappeared, st.out_of_order), (1, 1));
    }

    #[test]
    fn without_the_ball_the_safe_command_goes_out_and_the_policy_is_not_asked() {
        #[derive(Default)]
        struct Counting {
            asked: u32,
            interrupted: u32,
        }
        impl CommandPolicy for Counting {
            fn command(&mut self, _: &RobotState) -> [f64; 3] {
                self.asked += 1;
                [100.0, 0.0, 0.0]
            }
            fn interrupt(&mut self) {
                self.interrupted += 1;
            }
        }
        let params = BridgeParams {
            ball_lost: BallLost::Turn { vtheta: 45.0 },
            ..BridgeParams::default()
        };
        let mut c = BridgeCore::new("nao", params, Counting::default(), T0);
        assert!(matches!(c.on_state(&state(1, 0), T0), Decision::Command(_)));
        let mut lost = state(2, 0);
        lost.ball_seen = false;
        // Not seen: the observation is stale and may hold anything.
        lost.rho = f64::NAN;
        let Decision::Command(cmd) = c.on_state(&lost, T0 + MS) else {
            panic!()
        };
        // The search turn, clamped into the kicking walk's 30 deg/s.
        assert_eq!(cmd.velocity(), [0.0, 0.0, 30.0]);
        assert_eq!(c.stats().ball_lost, 1);
        assert!(!c.is_stale());
        assert_eq!((c.policy.asked, c.policy.interrupted), (1, 1));
        // Seen again: the policy answers.
        let Decision::Command(cmd) = c.on_state(&state(3, 0), T0 + 2 * MS) else {
            panic!()
        };
        assert_eq!(cmd.vx, 100.0);
        // The default safe command is zero.
        let mut c = core();
        let Decision::Command(cmd) = c.on_state(&lost, T0) else {
            panic!()
        };
        assert_eq!(cmd.velocity(), [0.0; 3]);
    }

    #[test]
    fn nan_and_out_of_range_states_are_rejected() {
        let mut c = core();
        type Spoil = fn(&mut RobotState);
        let cases: [(Spoil, &str); 9] = [
            (|s| s.rho = f64::NAN, "rho"),
            (|s| s.rho = -1.0, "rho"),
            (|s| s.gamma = 181.0, "gamma"),
            (|s| s.phi = f64::INFINITY, "phi"),
            (|s| s.psi = 1e9, "psi"),
            (|s| s.odometry[2] = f64::NAN, "odometry"),
            (|s| s.velocity[1] = f64::INFINITY, "velocity"),
            (|s| s.reward[2] = f64::NAN, "reward"),
            (|s| s.episode = -1, "episode"),
        ];
        for (i, (spoil, member)) in cases.iter().enumerate() {
            let mut s = state(i as i64 + 1, 0);
            spoil(&mut s);
            assert_eq!(
                c.on_state(&s, T0),
                Decision::Drop(DropReason::Invalid(member))
            );
        }
        assert_eq!(c.stats().invalid, 9);
        assert_eq!(c.stats().accepted, 0);
        let mut other = state(100, 0);
        other.robot_id = "other".into();
        assert_eq!(
            c.on_state(&other, T0),
            Decision::Drop(DropReason::WrongRobot)
        );
    }

    #[test]
    fn commands_are_clamped_and_bad_policy_answers_zeroed() {
        let wild = |_: &RobotState| [500.0, -100.0, 45.0];
        let mut c = BridgeCore::new("nao", BridgeParams::default(), wild, T0);
        let Decision::Command(cmd) = c.on_state(&state(1, 0), T0) else {
            panic!()
        };
        assert_eq!(cmd.velocity(), [120.0, -70.0, 30.0]);
        assert_eq!(c.stats().clamped, 1);
        let mut c = BridgeCore::new(
            "nao",
            BridgeParams::default(),
            |_: &RobotState| [f64::NAN, 0.0, 0.0],
            T0,
        );
        let Decision::Command(cmd) = c.on_state(&state(1, 0), T0) else {
            panic!()
        };
        assert_eq!(cmd.velocity(), [0.0; 3]);
        assert_eq!(c.stats().policy_invalid, 1);
        // Negative forward speed clamps to 0 (kicking walks only forward).
        let back = |_: &RobotState| [-10.0, 0.0, 0.0];
        let mut c = BridgeCore::new("nao", BridgeParams::default(), back, T0);
        let Decision::Command(cmd) = c.on_state(&state(1, 0), T0) else {
            panic!()
        };
        assert_eq!(cmd.vx, 0.0);
    }

    #[test]
    fn malformed_payloads_are_counted() {
        let mut c = core();
        let mut bytes = state(1, 0).encode().unwrap();
        bytes.truncate(20);
        assert!(matches!(
            c.on_payload(&bytes, T0),
            Decision::Drop(DropReason::Malformed(_))
        ));
        assert!(matches!(
            c.on_payload(&[1, 2, 3], T0),
            Decision::Drop(DropReason::Malformed(_))
        ));
        assert_eq!(c.stats().malformed, 2);
        let good = state(2, 0).encode().unwrap();
        assert!(matches!(c.on_payload(&good, T0), Decision::Command(_)));
    }
}
