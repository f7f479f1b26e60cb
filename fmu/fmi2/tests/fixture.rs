//! The fixture FMU built, packaged, loaded and driven through the importer, compared with the
//! native adapter. Modules:
//! - lifecycle and validation (state machine, unknown value references, NaN, ranges);
//! - FMU states (get/set, serialize round trip, reset);
//! - threads, native equivalence, model description round trip, panics, raw C entry points.

mod common;

use fmi2::{
    CallError, Fmu, Instance, ModelDescription, NativeInstance, Phase, Slave, Status, StepOutcome,
};
use fmi2_fixture::{
    Counter, HOLD, K, LABEL, LABEL_OUT, LIMIT, MEAN_U, N, PANIC_AT, STOP_AT_LIMIT, U, X,
};

const H: f64 = 0.1;

fn load(with_resources: bool) -> Fmu {
    Fmu::load(common::fixture_fmu(with_resources)).unwrap()
}

/// An instance of `fmu` in initialization mode, at time 0, logging when `logging`.
fn initializing<'a>(fmu: &'a Fmu, name: &str, logging: bool) -> Instance<'a> {
    let mut i = fmu.instantiate(name, false, logging).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i
}

fn ready<'a>(fmu: &'a Fmu, k: f64) -> Instance<'a> {
    let mut i = initializing(fmu, "fixture", false);
    i.set_real(&[K.0], &[k]).unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn ready_native(k: f64) -> NativeInstance<Counter> {
    let mut i = NativeInstance::<Counter>::new("native", None).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[K.0], &[k]).unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

/// Runs `steps` steps from step index `from` with input u_j = sin(j) * 10, returns (x, mean_u) bits.
fn run(s: &mut impl Slave, from: usize, steps: usize) -> Vec<(u64, u64, i32)> {
    let mut out = Vec::new();
    for j in from..from + steps {
        let u = (j as f64).sin() * 10.0;
        s.set_real(&[U.0], &[u]).unwrap();
        assert_eq!(s.do_step(j as f64 * H, H).unwrap(), StepOutcome::Completed);
        let mut y = [0.0; 2];
        s.get_real(&[X.0, MEAN_U.0], &mut y).unwrap();
        let mut n = [0];
        s.get_integer(&[N.0], &mut n).unwrap();
        out.push((y[0].to_bits(), y[1].to_bits(), n[0]));
    }
    out
}

fn expect_err<T: std::fmt::Debug>(
    r: Result<T, CallError>,
    status: Status,
    text: &str,
) -> CallError {
    let e = r.unwrap_err();
    assert_eq!(e.status, status, "{e}");
    assert!(
        e.mentions(text),
        "expected a message with {text:?}, got {e}"
    );
    e
}

#[test]
fn full_lifecycle_matches_the_hand_computation_and_cleans_up() {
    let fmu = load(true);
    let unpacked = fmu.unpacked_dir().to_path_buf();
    assert!(unpacked.join("resources/notes/readme.txt").is_file());
    {
        let mut i = ready(&fmu, 2.0);
        assert!(
            i.take_log().is_empty(),
            "the resource folder was found, so no warning"
        );
        let mut x = 0.0;
        for j in 0..10 {
            i.set_real(&[U.0], &[3.0]).unwrap();
            i.do_step(j as f64 * H, H).unwrap();
            x += 2.0 * 3.0 * H;
        }
        let mut y = [0.0; 2];
        i.get_real(&[X.0, MEAN_U.0], &mut y).unwrap();
        assert_eq!(y, [x, 3.0]);
        let mut n = [0];
        i.get_integer(&[N.0], &mut n).unwrap();
        assert_eq!(n, [10]);
        assert_eq!(i.get_string(&[LABEL.0]).unwrap(), ["fixture"]);
        i.set_boolean(&[HOLD.0], &[true]).unwrap();
        i.do_step(1.0, H).unwrap();
        let mut held = [0.0];
        i.get_real(&[X.0], &mut held).unwrap();
        assert_eq!(held[0], x, "hold freezes x");
        let mut hold = [false];
        i.get_boolean(&[HOLD.0], &mut hold).unwrap();
        assert_eq!(hold, [true]);
        i.terminate().unwrap();
        expect_err(
            i.do_step(1.1, H),
            Status::Error,
            "not allowed in phase terminated",
        );
    }
    drop(fmu);
    assert!(
        !unpacked.exists(),
        "the unpacked folder is removed with the Fmu"
    );
}

#[test]
fn resource_uri_reaches_the_model() {
    let fmu = load(false);
    // With logging on: the model's warning is not a failed call, so it is filtered otherwise.
    let mut i = initializing(&fmu, "fixture", true);
    i.exit_initialization_mode().unwrap();
    let log = i.take_log();
    assert!(
        log.iter()
            .any(|m| m.status == Status::Warning && m.message.contains("resource folder")),
        "{log:?}"
    );
}

#[test]
fn outputs_read_in_initialization_mode_are_the_initial_values() {
    let fmu = load(true);
    let mut i = initializing(&fmu, "init", false);
    i.set_string(&[LABEL.0], &["abc"]).unwrap();
    assert_eq!(i.get_string(&[LABEL_OUT.0]).unwrap(), ["abc, \"0\""]);
    // A later set is seen by the next read, and by the model that initialization keeps.
    i.set_string(&[LABEL.0], &["xyz"]).unwrap();
    assert_eq!(i.get_string(&[LABEL_OUT.0]).unwrap(), ["xyz, \"0\""]);
    i.exit_initialization_mode().unwrap();
    i.set_real(&[U.0], &[1.0]).unwrap();
    i.do_step(0.0, H).unwrap();
    assert_eq!(i.get_string(&[LABEL_OUT.0]).unwrap(), ["xyz, \"1\""]);
    // Parameters the model refuses make the read an error that says why; the phase stays.
    let mut j = initializing(&fmu, "init-bad", false);
    j.set_string(&[LABEL.0], &[""]).unwrap();
    expect_err(
        j.get_real(&[X.0], &mut [0.0]),
        Status::Error,
        "must not be empty",
    );
    j.set_string(&[LABEL.0], &["ok"]).unwrap();
    j.exit_initialization_mode().unwrap();
}

#[test]
fn a_stop_inside_a_step_reports_the_time_it_reached() {
    let fmu = load(true);
    let mut i = initializing(&fmu, "stop", false);
    i.set_boolean(&[STOP_AT_LIMIT.0], &[true]).unwrap();
    i.exit_initialization_mode().unwrap();
    i.set_real(&[LIMIT.0, U.0], &[0.25, 1.0]).unwrap();
    assert_eq!(i.do_step(0.0, H).unwrap(), StepOutcome::Completed);
    assert_eq!(i.do_step(H, H).unwrap(), StepOutcome::Completed);
    assert_eq!(i.do_step(2.0 * H, H).unwrap(), StepOutcome::Discarded);
    assert!(i.terminate_requested().unwrap());
    let t = i.last_successful_time().unwrap();
    assert!((t - 0.25).abs() < 1e-12, "stopped at {t}, not at 0.3");
    let mut x = [0.0];
    i.get_real(&[X.0], &mut x).unwrap();
    assert_eq!(x, [0.25]);
    i.terminate().unwrap();
}

#[test]
fn wrong_call_order_is_an_error_with_a_message_and_the_instance_lives_on() {
    let fmu = load(true);
    let mut i = fmu.instantiate("order", false, false).unwrap();
    expect_err(
        i.do_step(0.0, H),
        Status::Error,
        "fmi2DoStep: not allowed in phase instantiated",
    );
    expect_err(
        i.get_real(&[X.0], &mut [0.0]),
        Status::Error,
        "not allowed in phase instantiated",
    );
    expect_err(i.exit_initialization_mode(), Status::Error, "not allowed");
    i.enter_initialization_mode().unwrap();
    expect_err(
        i.setup_experiment(None, 0.0, None),
        Status::Error,
        "fmi2SetupExperiment",
    );
    i.exit_initialization_mode().unwrap();
    expect_err(
        i.do_step(5.0, H),
        Status::Error,
        "differs from the instance time",
    );
    expect_err(i.do_step(0.0, -1.0), Status::Error, "must be positive");
    i.set_real(&[U.0], &[1.0]).unwrap();
    assert_eq!(i.do_step(0.0, H).unwrap(), StepOutcome::Completed);
}

#[test]
fn unknown_value_references_nan_and_ranges_are_refused_by_name() {
    let fmu = load(true);
    let mut i = ready(&fmu, 1.0);
    expect_err(
        i.set_real(&[99], &[1.0]),
        Status::Error,
        "unknown value reference 99",
    );
    expect_err(
        i.get_real(&[42], &mut [0.0]),
        Status::Error,
        "unknown value reference 42",
    );
    expect_err(
        i.get_integer(&[7], &mut [0]),
        Status::Error,
        "unknown value reference 7 for a Integer",
    );
    expect_err(
        i.set_real(&[LIMIT.0], &[f64::NAN]),
        Status::Error,
        "\"limit\" (vr 4) is not finite",
    );
    expect_err(
        i.set_real(&[U.0], &[1e9]),
        Status::Error,
        "outside [-1e3, 1e3]",
    );
    expect_err(
        i.set_real(&[X.0], &[1.0]),
        Status::Error,
        "\"x\" (vr 2, causality output",
    );
    expect_err(
        i.set_real(&[K.0], &[1.0]),
        Status::Error,
        "after initialization",
    );
    expect_err(
        i.set_integer(&[PANIC_AT.0], &[3]),
        Status::Error,
        "after initialization",
    );
    i.set_real(&[LIMIT.0], &[5.0]).unwrap();
    expect_err(
        i.set_real(&[U.0, X.0], &[1.0, 2.0]),
        Status::Error,
        "causality output",
    );
    let mut u = [0.0];
    i.get_real(&[U.0], &mut u).unwrap();
    assert_eq!(u, [0.0], "a refused set stores nothing");
    assert!(i.set_real(&[U.0], &[1.0, 2.0]).is_err(), "length mismatch");
    assert_eq!(fmu.value_reference("mean_u").unwrap(), MEAN_U.0);
    assert!(fmu.value_reference("nope").is_err());
}

#[test]
fn terminate_request_is_a_discard() {
    let fmu = load(true);
    let mut i = ready(&fmu, 1.0);
    i.set_real(&[LIMIT.0, U.0], &[0.25, 1.0]).unwrap();
    assert_eq!(i.do_step(0.0, H).unwrap(), StepOutcome::Completed);
    assert!(!i.terminate_requested().unwrap());
    assert_eq!(i.do_step(H, H).unwrap(), StepOutcome::Completed);
    assert_eq!(
        i.do_step(2.0 * H, H).unwrap(),
        StepOutcome::Discarded,
        "x = 0.3 passes 0.25"
    );
    assert!(i.terminate_requested().unwrap());
    assert!(i
        .take_log()
        .iter()
        .any(|m| m.message.contains("passed the limit")));
    i.terminate().unwrap();
}

#[test]
fn fmu_state_get_set_reproduces_outputs_bit_for_bit() {
    let fmu = load(true);
    let mut i = ready(&fmu, 1.5);
    run(&mut i, 0, 5);
    let s = i.get_state().unwrap();
    let first = run(&mut i, 5, 7);
    i.set_state(&s).unwrap();
    let second = run(&mut i, 5, 7);
    assert_eq!(first, second);
    assert_eq!(first[0].2, 6);
    i.free_state(s).unwrap();
}

#[test]
fn serialized_state_round_trips_into_another_instance() {
    let fmu = load(true);
    let mut a = ready(&fmu, 0.5);
    run(&mut a, 0, 4);
    let bytes = a.save_state().unwrap();
    let expected = run(&mut a, 4, 6);
    let mut b = ready(&fmu, 9.0);
    b.restore_state(&bytes).unwrap();
    assert_eq!(
        run(&mut b, 4, 6),
        expected,
        "the gain k comes back with the state"
    );
    let s = b.get_state().unwrap();
    let again = b.serialize(&s).unwrap();
    // A corrupt state is refused by fmi2DeSerializeFMUstate with fmi2Error, the format named.
    let flipped = |at: usize, mask: u8| {
        let mut bad = again.clone();
        bad[at] ^= mask;
        bad
    };
    let refusals = [
        (again[..again.len() - 3].to_vec(), "FMU state truncated"),
        (flipped(again.len() / 2, 1), "FMU state is corrupt"),
        (flipped(8, 0x07), "FMU state version"),
        (flipped(0, 0xff), "FMU state expected"),
    ];
    for (bytes, message) in refusals {
        expect_err(b.deserialize(&bytes), Status::Error, message);
    }
    b.free_state(s).unwrap();
}

#[test]
fn reset_starts_over_with_identical_results() {
    let fmu = load(true);
    let mut i = ready(&fmu, 2.0);
    let first = run(&mut i, 0, 8);
    i.reset().unwrap();
    expect_err(i.do_step(0.0, H), Status::Error, "phase instantiated");
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real(&[K.0], &[2.0]).unwrap();
    i.exit_initialization_mode().unwrap();
    assert_eq!(run(&mut i, 0, 8), first);
}

#[test]
fn two_threads_match_the_sequential_run() {
    let fmu = load(true);
    let seq: Vec<_> = [0.5, 3.0]
        .iter()
        .map(|&k| run(&mut ready(&fmu, k), 0, 200))
        .collect();
    let par: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = [0.5, 3.0]
            .iter()
            .map(|&k| {
                let fmu = &fmu;
                s.spawn(move || run(&mut ready(fmu, k), 0, 200))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(seq, par);
    assert_ne!(seq[0], seq[1]);
}

#[test]
fn native_adapter_and_imported_fmu_are_bit_identical() {
    let fmu = load(true);
    let mut imported = ready(&fmu, 1.25);
    let mut native = ready_native(1.25);
    assert_eq!(run(&mut imported, 0, 300), run(&mut native, 0, 300));
    assert_eq!(
        imported.save_state().unwrap(),
        native.save_state().unwrap(),
        "same serialized bytes"
    );
    // A non-finite input is accepted with a warning and reaches the model (the documented
    // behaviour: the model's own guard handles it, nothing is lost).
    native.set_real(&[U.0], &[f64::INFINITY]).unwrap();
    native.do_step(300.0 * H, H).unwrap();
    let mut mean_u = [0.0];
    native.get_real(&[MEAN_U.0], &mut mean_u).unwrap();
    assert_eq!(mean_u, [f64::INFINITY]);
    assert_eq!(native.get_string(&[LABEL.0]).unwrap(), ["fixture"]);
}

#[test]
fn generated_model_description_parses_back_and_tolerates_extras() {
    let fmu = load(true);
    let xml = fmi2::model_description::<Counter>().unwrap();
    let on_disk = std::fs::read_to_string(fmu.unpacked_dir().join("modelDescription.xml")).unwrap();
    assert_eq!(on_disk, xml);
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, "2.0");
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "Fmi2Fixture");
    assert!(
        cs.can_get_and_set_fmu_state
            && cs.can_serialize_fmu_state
            && cs.can_handle_variable_communication_step_size
    );
    let names: Vec<&str> = md.outputs().iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["x", "mean_u", "n", "label_out"]);
    let iu: Vec<usize> = md
        .model_structure
        .initial_unknowns
        .unknowns
        .iter()
        .map(|u| u.index)
        .collect();
    assert_eq!(iu, [3, 4, 6, 10]);
    let units: Vec<&str> = md
        .unit_definitions
        .units
        .iter()
        .map(|u| u.name.as_str())
        .collect();
    assert_eq!(units, ["1", "mm", "mm/s"]);
    assert_eq!(md.default_experiment.unwrap().step_size, Some(0.01));
    let k = md.variable("k").unwrap();
    assert_eq!(k.attributes().unwrap().start.as_deref(), Some("1.0"));
    assert_eq!(k.causality, "parameter");
    let extra = xml
        .replace("<ModelVariables>", "<VendorAnnotations><Tool name=\"x\"><deep a=\"1\"/></Tool></VendorAnnotations>\n  <ModelVariables>")
        .replace("</ScalarVariable>", "<Annotations><Tool name=\"y\"/></Annotations></ScalarVariable>")
        .replace("<fmiModelDescription ", "<fmiModelDescription unknownAttribute=\"1\" ");
    let again = ModelDescription::parse(&extra).unwrap();
    assert_eq!(again.variables(), md.variables());
}

#[test]
fn a_panic_in_do_step_becomes_fmi2_error() {
    let fmu = load(true);
    let mut i = fmu.instantiate("panics", false, false).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_integer(&[PANIC_AT.0], &[2]).unwrap();
    i.exit_initialization_mode().unwrap();
    i.do_step(0.0, H).unwrap();
    i.do_step(H, H).unwrap();
    expect_err(
        i.do_step(2.0 * H, H),
        Status::Error,
        "the model panicked: fixture panics at step 2",
    );
    expect_err(
        i.do_step(3.0 * H, H),
        Status::Error,
        "not allowed in phase error",
    );
    let mut n = [0];
    i.get_integer(&[N.0], &mut n).unwrap();
    assert_eq!(n, [2]);
    i.reset().unwrap();
    assert_eq!(i.take_log(), []);

    let mut native = NativeInstance::<Counter>::new("panics", None).unwrap();
    native.enter_initialization_mode().unwrap();
    native.set_integer(&[PANIC_AT.0], &[0]).unwrap();
    native.exit_initialization_mode().unwrap();
    expect_err(native.do_step(0.0, H), Status::Error, "panicked");
    assert_eq!(native.phase(), Phase::Error);
}

#[test]
fn raw_entry_points_refuse_null_pointers_and_wrong_guids() {
    use fmi2::export as e;
    use std::ffi::c_char;
    // SAFETY: the test passes either valid pointers or null, as a master might.
    unsafe {
        let guid = std::ffi::CString::new(<Counter as fmi2::Model>::info().guid).unwrap();
        let name = c"raw".as_ptr();
        let res = c"file:///nonexistent%20dir".as_ptr();
        assert!(e::instantiate::<Counter>(
            name,
            1,
            c"{wrong}".as_ptr(),
            res,
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        assert!(
            e::instantiate::<Counter>(name, 0, guid.as_ptr(), res, std::ptr::null(), 0, 0)
                .is_null(),
            "ME refused"
        );
        let c = e::instantiate::<Counter>(name, 1, guid.as_ptr(), res, std::ptr::null(), 0, 0);
        assert!(!c.is_null());
        assert_eq!(
            e::do_step::<Counter>(std::ptr::null_mut(), 0.0, 0.1, 0),
            Status::Error
        );
        assert_eq!(
            e::set_real::<Counter>(c, std::ptr::null(), 1, [1.0].as_ptr()),
            Status::Error
        );
        assert_eq!(
            e::set_real::<Counter>(c, [1u32].as_ptr(), 1, std::ptr::null()),
            Status::Error
        );
        assert_eq!(
            e::set_real::<Counter>(c, std::ptr::null(), 0, std::ptr::null()),
            Status::Ok,
            "empty arrays"
        );
        assert_eq!(
            e::get_fmu_state::<Counter>(c, std::ptr::null_mut()),
            Status::Error
        );
        assert_eq!(
            e::set_fmu_state::<Counter>(c, 0x1234 as *mut _),
            Status::Error,
            "foreign state pointer"
        );
        let mut s = std::ptr::null_mut();
        assert_eq!(e::get_fmu_state::<Counter>(c, &mut s), Status::Ok);
        assert_eq!(e::free_fmu_state::<Counter>(c, &mut s), Status::Ok);
        assert!(s.is_null());
        assert_eq!(
            e::not_supported::<Counter>(c, fmi2::Call::ModelExchange("fmi2SetTime")),
            Status::Error
        );
        let mut out: *const c_char = std::ptr::null();
        assert_eq!(
            e::get_string::<Counter>(c, [0u32].as_ptr(), 1, &mut out),
            Status::Error,
            "not yet initialized"
        );
        let declared = [c"logModel".as_ptr()];
        assert_eq!(
            e::set_debug_logging::<Counter>(c, 1, 1, declared.as_ptr()),
            Status::Ok
        );
        let undeclared = [c"logEverything".as_ptr()];
        assert_eq!(
            e::set_debug_logging::<Counter>(c, 1, 1, undeclared.as_ptr()),
            Status::Error,
            "a category that <LogCategories> does not declare"
        );
        assert_eq!(std::ffi::CStr::from_ptr(e::version()), c"2.0");
        assert_eq!(std::ffi::CStr::from_ptr(e::types_platform()), c"default");
        e::free_instance::<Counter>(c);
    }
}
