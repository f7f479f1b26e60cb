//! FMU states: fmi2GetFMUstate/fmi2SetFMUstate and serialize/deserialize reproduce the same
//! outputs bit for bit, for both FMUs together in a learning loop.

use fmi2::Slave;
use naodrl_integration::{fmu_loop, load_fmus, native_loop, trace, Value};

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

#[test]
fn restored_fmu_state_replays_a_learning_loop_bit_for_bit() {
    let fmus = load_fmus();
    let (cp, pp) = params();
    let mut lp = fmu_loop(&fmus, &cp, &pp);
    trace(&mut lp, 250);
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
    let (cp, pp) = params();
    let mut lp = fmu_loop(&fmus, &cp, &pp);
    trace(&mut lp, 250);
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

#[test]
fn corrupt_serialized_state_is_refused_and_the_instance_keeps_going() {
    let fmus = load_fmus();
    let (cp, pp) = params();
    let mut lp = fmu_loop(&fmus, &cp, &pp);
    trace(&mut lp, 20);
    let mut bytes = lp.controller.save_state().expect("bytes");
    let n = bytes.len();
    bytes.truncate(n / 2);
    assert!(lp.controller.restore_state(&bytes).is_err(), "half a state");
    assert!(
        lp.controller.restore_state(b"not a state").is_err(),
        "garbage"
    );
    assert_eq!(trace(&mut lp, 20).len(), 20 * 13);
}
