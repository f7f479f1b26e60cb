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
        BridgeParams::with_limits(crate::bridge::kicking()),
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
        ..BridgeParams::with_limits(crate::bridge::kicking())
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
        ..BridgeParams::with_limits(crate::bridge::kicking())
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
    // The first command of a bridge whose policy always answers `v`, and its stats.
    let first = |v: [f64; 3]| {
        let params = BridgeParams::with_limits(crate::bridge::kicking());
        let mut c = BridgeCore::new("nao", params, move |_: &RobotState| v, T0);
        let Decision::Command(cmd) = c.on_state(&state(1, 0), T0) else {
            panic!()
        };
        (cmd.velocity(), c.stats())
    };
    let (v, stats) = first([500.0, -100.0, 45.0]);
    assert_eq!((v, stats.clamped), ([120.0, -70.0, 30.0], 1));
    let (v, stats) = first([f64::NAN, 0.0, 0.0]);
    assert_eq!((v, stats.policy_invalid), ([0.0; 3], 1));
    // Negative forward speed clamps to 0 (kicking walks only forward).
    assert_eq!(first([-10.0, 0.0, 0.0]).0[0], 0.0);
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
