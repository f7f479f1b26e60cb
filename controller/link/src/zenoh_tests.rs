//! In-process zenoh tests, each on its own loopback port so that tests run in parallel.

use std::sync::mpsc;
use std::time::Duration;

use zenoh::sample::SampleKind;
use zenoh::Wait;

use crate::bridge::{now_us, Bridge, BridgeConfig, BridgeParams};
use crate::eventlog::read_events;
use crate::recorder::Recorder;
use crate::telemetry::TelemetryPublisher;
use crate::twist::decode_twist_cdr;
use crate::*;

const WAIT: Duration = Duration::from_secs(3);

fn subscribe(
    s: &LinkSession,
    key: &str,
) -> (
    zenoh::pubsub::Subscriber<()>,
    mpsc::Receiver<(String, Vec<u8>)>,
) {
    let (tx, rx) = mpsc::channel();
    let sub = s
        .session()
        .declare_subscriber(key.to_owned())
        .callback(move |sample| {
            let _ = tx.send((
                sample.key_expr().to_string(),
                sample.payload().to_bytes().to_vec(),
            ));
        })
        .wait()
        .unwrap();
    (sub, rx)
}

/// `from` puts `byte` on `key`, and each receiver hears exactly that.
fn put_is_heard(
    from: &LinkSession,
    key: &str,
    byte: u8,
    by: &[&mpsc::Receiver<(String, Vec<u8>)>],
) {
    from.session().put(key, vec![byte]).wait().unwrap();
    for rx in by {
        assert_eq!(rx.recv_timeout(WAIT).unwrap(), (key.to_owned(), vec![byte]));
    }
}

/// Three sessions opened one after the other on one meeting point.
fn three_sessions(cfg: &SessionConfig) -> (LinkSession, LinkSession, LinkSession) {
    let open = || LinkSession::open(cfg).unwrap();
    (open(), open(), open())
}

fn settle() {
    std::thread::sleep(Duration::from_millis(300));
}

#[test]
fn first_listens_others_connect_and_all_hear_each_other() {
    let (a, b, c) = three_sessions(&SessionConfig::loopback(27447));
    assert_eq!(a.role(), SessionRole::Listening);
    assert_eq!(b.role(), SessionRole::Connected);
    assert_eq!(c.role(), SessionRole::Connected);
    let (_sa, ra) = subscribe(&a, keys::ALL);
    let (_sc, rc) = subscribe(&c, keys::ALL);
    settle();
    put_is_heard(&b, "naodrl/x/state", 7, &[&ra, &rc]);
}

#[test]
fn the_others_stay_meshed_when_the_first_leaves() {
    let cfg = SessionConfig::loopback(27448);
    let (first, b, c) = three_sessions(&cfg);
    assert_eq!(first.role(), SessionRole::Listening);
    let (_sc, rc) = subscribe(&c, keys::ALL);
    // Gossip: b and c learn each other's own listeners through the first and connect.
    std::thread::sleep(Duration::from_millis(1000));
    first.close().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    put_is_heard(&b, "naodrl/robot/x/state", 9, &[&rc]);
    // A newcomer takes the free meeting point, and the two that stayed join it.
    let d = LinkSession::open(&cfg).unwrap();
    assert_eq!(d.role(), SessionRole::Listening);
    let (_sd, rd) = subscribe(&d, keys::ALL);
    std::thread::sleep(Duration::from_millis(1500));
    put_is_heard(&c, "naodrl/robot/x/state", 10, &[&rd]);
}

#[test]
fn endpoints_are_checked_and_never_break_the_configuration() {
    for bad in ["nonsense", "", "tcp"] {
        let cfg = SessionConfig {
            endpoint: bad.into(),
            ..SessionConfig::default()
        };
        assert!(
            matches!(
                cfg.loopback_config(true),
                Err(LinkError::Config { path: None, .. })
            ),
            "{bad:?}"
        );
    }
    // A quote in an endpoint stays inside its string: the configuration holds exactly it,
    // not a second endpoint smuggled in.
    let tricky = r#"tcp/127.0.0.1:7447"], connect: ["tcp/10.0.0.1:1"#;
    let cfg = SessionConfig {
        endpoint: tricky.into(),
        ..SessionConfig::default()
    };
    if let Ok(c) = cfg.loopback_config(false) {
        let connect = c.get_json("connect/endpoints").unwrap();
        let eps: Vec<String> = serde_json::from_str(&connect).unwrap();
        assert_eq!(eps.len(), 1);
    }
    let c = SessionConfig::loopback(17001)
        .loopback_config(false)
        .unwrap();
    assert_eq!(
        c.get_json("connect/endpoints").unwrap(),
        r#"["tcp/127.0.0.1:17001"]"#
    );
    assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
}

#[test]
fn bridge_answers_states_and_announces_itself() {
    let cfg = SessionConfig::loopback(27451);
    let robot_side = LinkSession::open(&cfg).unwrap();
    let bridge_side = LinkSession::open(&cfg).unwrap();

    let (tx, alive) = mpsc::channel();
    let _live = robot_side
        .session()
        .liveliness()
        .declare_subscriber(keys::alive_bridge("nao").unwrap())
        .callback(move |s| {
            let _ = tx.send(s.kind());
        })
        .wait()
        .unwrap();
    let (_cmd_sub, cmds) = subscribe(&robot_side, &keys::walk_command("nao").unwrap());
    let (_tw_sub, twists) = subscribe(&robot_side, "cmd_vel");
    settle();

    let config = BridgeConfig {
        ros2_twist: Some("cmd_vel".into()),
        ..BridgeConfig::new("nao", crate::bridge::kicking())
    };
    let bridge = Bridge::start(&bridge_side, &config, |s: &RobotState| {
        [100.0, 0.0, s.gamma]
    })
    .unwrap();
    assert_eq!(alive.recv_timeout(WAIT).unwrap(), SampleKind::Put);
    settle();

    let state = RobotState {
        utime: now_us(),
        seq: 1,
        robot_id: "nao".into(),
        rho: 500.0,
        gamma: 20.0,
        psi: 1000.0,
        ball_seen: true,
        ..RobotState::default()
    };
    let key = keys::state("nao").unwrap();
    robot_side
        .session()
        .put(&key, state.encode().unwrap())
        .wait()
        .unwrap();
    let (k, bytes) = cmds.recv_timeout(WAIT).unwrap();
    assert_eq!(k, "naodrl/robot/nao/cmd/walk");
    let cmd = WalkCommand::decode(&bytes).unwrap();
    assert_eq!(cmd.velocity(), [100.0, 0.0, 20.0]);
    let (_, tw) = twists.recv_timeout(WAIT).unwrap();
    let v = decode_twist_cdr(&tw).unwrap();
    assert_eq!(v[0], 0.1);
    assert!((v[5] - 20f64.to_radians()).abs() < 1e-15);

    // A duplicate and a malformed payload get no answer, and are counted.
    robot_side
        .session()
        .put(&key, state.encode().unwrap())
        .wait()
        .unwrap();
    robot_side
        .session()
        .put(&key, vec![1u8, 2, 3])
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(200));
    assert!(cmds.try_recv().is_err());
    let s = bridge.stats();
    assert_eq!((s.accepted, s.duplicates, s.malformed), (1, 1, 1));

    bridge.stop();
    assert_eq!(alive.recv_timeout(WAIT).unwrap(), SampleKind::Delete);
}

#[test]
fn bridge_watchdog_commands_zero_over_zenoh() {
    let cfg = SessionConfig::loopback(27452);
    let robot_side = LinkSession::open(&cfg).unwrap();
    let bridge_side = LinkSession::open(&cfg).unwrap();
    let (_cmd_sub, cmds) = subscribe(&robot_side, &keys::walk_command("w").unwrap());
    settle();
    let config = BridgeConfig {
        params: BridgeParams {
            period_s: 0.05,
            watchdog_s: 0.3,
            ..BridgeParams::with_limits(crate::bridge::kicking())
        },
        ..BridgeConfig::new("w", crate::bridge::kicking())
    };
    let bridge = Bridge::start(&bridge_side, &config, |_: &RobotState| [80.0, 0.0, 0.0]).unwrap();
    // Zeros come first (no state yet); send states until one is answered.
    let mut seq = 0;
    let t0 = loop {
        seq += 1;
        let state = RobotState {
            utime: now_us(),
            seq,
            robot_id: "w".into(),
            ball_seen: true,
            ..RobotState::default()
        };
        let t0 = std::time::Instant::now();
        robot_side
            .session()
            .put(keys::state("w").unwrap(), state.encode().unwrap())
            .wait()
            .unwrap();
        let answered = std::iter::from_fn(|| cmds.recv_timeout(Duration::from_millis(100)).ok())
            .any(|(_, b)| WalkCommand::decode(&b).unwrap().vx == 80.0);
        if answered {
            break t0;
        }
        assert!(seq < 30, "the bridge never answered");
    };
    let zero = WalkCommand::decode(&cmds.recv_timeout(WAIT).unwrap().1).unwrap();
    let waited = t0.elapsed().as_secs_f64();
    assert_eq!(zero.velocity(), [0.0; 3]);
    // Fires 0.3 s after the state, detected within a tick (period / 4) plus scheduling slack.
    assert!((0.3..0.6).contains(&waited), "{waited}");
    assert_eq!(bridge.stats().watchdog_trips, 1);
}

#[test]
fn recorder_writes_an_lcm_log_of_the_telemetry() {
    let cfg = SessionConfig::loopback(27453);
    let hub = LinkSession::open(&cfg).unwrap();
    let learner = LinkSession::open(&cfg).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.lcmlog");
    let rec = Recorder::start(&hub, &path, keys::ALL).unwrap();
    settle();
    let mut tp = TelemetryPublisher::new(&learner, "r1", 3).unwrap();
    let mut step = StepTelemetry {
        scheme: "DRL-Ind".into(),
        state: vec![1.0, 2.0, 3.0, 4.0],
        action: vec![120.0, 0.0, 0.0],
        reward: vec![-1.0; 3],
        ..StepTelemetry::default()
    };
    let mut published = Vec::new();
    for k in 0..9 {
        step.step = k;
        published.push(tp.step(&step).unwrap());
    }
    assert_eq!(
        published,
        [true, false, false, true, false, false, true, false, false]
    );
    assert_eq!(tp.counts(), (9, 3));
    let summary = EpisodeSummary {
        run: "r1".into(),
        scheme: "DRL-Ind".into(),
        steps: 9,
        end_cause: "goal".into(),
        goal: true,
        ..EpisodeSummary::default()
    };
    tp.episode(&summary).unwrap();
    let deadline = std::time::Instant::now() + WAIT;
    while rec.events() < 4 && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(rec.finish().unwrap(), 4);
    let events = read_events(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(events.len(), 4);
    // Steps go at a lower priority than episodes, so the episode may overtake them.
    let (step_events, episode_events): (Vec<_>, Vec<_>) = events
        .iter()
        .partition(|e| e.channel == "naodrl/run/r1/telemetry");
    let steps: Vec<i64> = step_events
        .iter()
        .map(|e| StepTelemetry::decode(&e.data).unwrap().step)
        .collect();
    assert_eq!(steps, [0, 3, 6]);
    assert_eq!(episode_events.len(), 1);
    assert_eq!(episode_events[0].channel, "naodrl/run/r1/episode");
    assert_eq!(
        EpisodeSummary::decode(&episode_events[0].data).unwrap(),
        summary
    );
    assert_eq!(
        events.iter().map(|e| e.number).collect::<Vec<_>>(),
        [0, 1, 2, 3]
    );
    assert!(events
        .windows(2)
        .all(|w| w[0].timestamp_us <= w[1].timestamp_us));
}

#[test]
fn a_config_file_replaces_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("zenoh.json5");
    std::fs::write(
        &path,
        r#"{ mode: "peer", listen: { endpoints: ["tcp/127.0.0.1:27455"] },
             scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }"#,
    )
    .unwrap();
    let cfg = SessionConfig {
        config_file: Some(path.clone()),
        ..SessionConfig::default()
    };
    let s = LinkSession::open(&cfg).unwrap();
    assert_eq!(s.role(), SessionRole::FromFile);
    // The loopback default on that port now finds it taken and connects.
    let other = LinkSession::open(&SessionConfig::loopback(27455)).unwrap();
    assert_eq!(other.role(), SessionRole::Connected);
    std::fs::write(&path, "{ mode: ").unwrap();
    assert!(matches!(
        LinkSession::open(&cfg),
        Err(LinkError::Config { path: Some(_), .. })
    ));
}

#[test]
fn step_with_builds_only_the_steps_it_publishes() {
    let s = LinkSession::open(&SessionConfig::loopback(27469)).unwrap();
    let mut tp = TelemetryPublisher::new(&s, "r2", 4).unwrap();
    let mut built = 0;
    let published: Vec<bool> = (0..8)
        .map(|_| {
            tp.step_with(|| {
                built += 1;
                Ok::<_, LinkError>(StepTelemetry::default())
            })
            .unwrap()
        })
        .collect();
    assert_eq!(
        published,
        [true, false, false, false, true, false, false, false]
    );
    assert_eq!((built, tp.counts()), (2, (8, 2)));
}
