//! FMU states: fmi2GetFMUstate/fmi2SetFMUstate and serialize/deserialize reproduce the same
//! outputs bit for bit, for both FMUs together in a learning loop.

use fmi2::{Fmu, Instance, Slave};
use naodrl_integration::{fmu_loop, load_fmus, native_loop, trace, Loop, Value};

/// Named parameter values of one slave.
type Params = Vec<(&'static str, Value)>;

fn params() -> (Params, Params) {
    let c = vec![
        ("scheme", Value::Text("CoSh".into())),
        ("seed", Value::Int(3)),
        ("max_episodes", Value::Int(30)),
    ];
    let p = vec![("seed", Value::Int(8))];
    (c, p)
}

/// The CoSh loop through the FMUs, stepped `steps` times: learning has begun.
fn warmed_loop(fmus: &(Fmu, Fmu), steps: usize) -> Loop<Instance<'_>, Instance<'_>> {
    let (cp, pp) = params();
    let mut lp = fmu_loop(fmus, &cp, &pp);
    trace(&mut lp, steps);
    lp
}

#[test]
fn restored_fmu_state_replays_a_learning_loop_bit_for_bit() {
    let fmus = load_fmus();
    let mut lp = warmed_loop(&fmus, 250);
    let cs = lp.controller.get_state().expect("controller state");
    let ps = lp.plant.get_state().expect("plant state");
    let steps = lp.steps;
    let first = trace(&mut lp, 300);
    lp.controller.set_state(&cs).expect("controller set state");
    lp.plant.set_state(&ps).expect("plant set state");
    lp.steps = steps;
    let again = trace(&mut lp, 300);
    assert!(
        first == again,
        "the restored loop departs from the first pass"
    );
    // The controller learned in between, so the replay had something to reproduce.
    let mut updates = [0];
    lp.controller
        .get_integer(&[drl_controller::vr::UPDATES.0], &mut updates)
        .expect("updates");
    assert!(updates[0] > 500, "updates = {}", updates[0]);
    lp.controller.free_state(cs).expect("free");
    lp.plant.free_state(ps).expect("free");
}

#[test]
fn serialized_state_continues_identically_in_fresh_instances() {
    let fmus = load_fmus();
    let mut lp = warmed_loop(&fmus, 250);
    let cbytes = lp.controller.save_state().expect("controller bytes");
    let pbytes = lp.plant.save_state().expect("plant bytes");
    let reference = trace(&mut lp, 300);

    // Fresh FMU instances, built with other seeds: the state brings its own.
    let other_c = [
        ("scheme", Value::Text("CoSh".into())),
        ("seed", Value::Int(99)),
        ("max_episodes", Value::Int(30)),
    ];
    let other_p = [("seed", Value::Int(77))];
    let mut fresh = fmu_loop(&fmus, &other_c, &other_p);
    fresh
        .controller
        .restore_state(&cbytes)
        .expect("controller restore");
    fresh.plant.restore_state(&pbytes).expect("plant restore");
    fresh.steps = 250;
    assert!(
        trace(&mut fresh, 300) == reference,
        "fresh FMU instances depart"
    );

    // The bytes are the glue's, so the native models take them too.
    let (cp, pp) = params();
    let mut native = native_loop(&cp, &pp);
    native
        .controller
        .restore_state(&cbytes)
        .expect("native controller restore");
    native
        .plant
        .restore_state(&pbytes)
        .expect("native plant restore");
    native.steps = 250;
    assert!(
        trace(&mut native, 300) == reference,
        "native instances depart"
    );
}

/// A flipped byte, a truncation, another version and a foreign file: each refused by
/// fmi2DeSerializeFMUstate with fmi2Error and a message that names the format.
fn corruptions(bytes: &[u8]) -> Vec<(Vec<u8>, &'static str)> {
    let flipped = |at: usize, mask: u8| {
        let mut bad = bytes.to_vec();
        bad[at] ^= mask;
        bad
    };
    vec![
        (flipped(bytes.len() / 2, 1), "FMU state is corrupt"),
        (flipped(bytes.len() - 1, 0x80), "FMU state is corrupt"),
        (bytes[..bytes.len() / 2].to_vec(), "FMU state truncated"),
        (flipped(8, 0x01), "FMU state version 3"),
        (b"not a state at all".to_vec(), "FMU state expected"),
    ]
}

#[test]
fn corrupt_serialized_state_is_refused_and_the_instance_keeps_going() {
    let fmus = load_fmus();
    let mut lp = warmed_loop(&fmus, 20);
    let controller = lp.controller.save_state().expect("bytes");
    let plant = lp.plant.save_state().expect("bytes");
    for (slave, bytes) in [(&mut lp.controller, &controller), (&mut lp.plant, &plant)] {
        for (bad, message) in corruptions(bytes) {
            let e = slave.restore_state(&bad).expect_err(message);
            assert_eq!(e.status, fmi2::Status::Error, "{e}");
            assert!(e.mentions(message), "expected {message:?}, got {e}");
        }
    }
    // Each FMU's state is its own: the plant's bytes are no controller state.
    let e = lp
        .controller
        .restore_state(&plant)
        .expect_err("another model");
    assert!(e.mentions("belongs to another model"), "{e}");
    assert_eq!(trace(&mut lp, 20).len(), 20 * 13);
}

/// `fmi2SetFMUstate` restores the controller and keeps the instance's telemetry session: the
/// hub it publishes to sees one peer, the same one, before and after five restores.
#[test]
fn restoring_a_state_keeps_the_one_telemetry_session() {
    use zenoh::Wait;
    let hub = link::LinkSession::open(&link::SessionConfig::loopback(27481)).expect("hub");
    let peers = || -> Vec<String> {
        let mut z: Vec<String> = hub
            .session()
            .info()
            .peers_zid()
            .wait()
            .map(|z| z.to_string())
            .collect();
        z.sort();
        z
    };
    let dir = tempfile::tempdir().expect("scratch");
    let config = dir.path().join("zenoh.json5");
    std::fs::write(
        &config,
        r#"{ mode: "peer", connect: { endpoints: ["tcp/127.0.0.1:27481"] },
             scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }"#,
    )
    .expect("config file");
    let cp = vec![
        ("telemetry", Value::Bool(true)),
        ("run_id", Value::Text("restore-test".into())),
        ("zenoh_config", Value::Text(config.to_str().unwrap().into())),
    ];
    let mut lp = native_loop(&cp, &[("seed", Value::Int(8))]);
    trace(&mut lp, 20);
    std::thread::sleep(std::time::Duration::from_millis(300));
    let before = peers();
    assert_eq!(before.len(), 1, "{before:?}");
    let state = lp.controller.get_state().expect("controller state");
    let plant = lp.plant.get_state().expect("plant state");
    let steps = lp.steps;
    for _ in 0..5 {
        lp.controller.set_state(&state).expect("set state");
        lp.plant.set_state(&plant).expect("set state");
        lp.steps = steps;
        trace(&mut lp, 5);
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert_eq!(peers(), before);
}
