//! Our importer against the two packed FMUs: descriptions, stepping, and misuse.

use drl_controller::{vr as cvr, ControllerModel};
use fmi2::{Fmu, Model, Slave, Start, VarType};
use naodrl_integration::{fmu_loop, load_fmus, native_loop, plant_fmu, trace, Value};
use plant_fmu::fmu::vr as pvr;
use plant_fmu::PlantModel;

fn same_table<M: Model>(fmu: &Fmu) {
    let md = fmu.model_description();
    let info = M::info();
    assert_eq!(md.model_name, info.name);
    assert_eq!(md.guid, info.guid);
    let table = M::variables();
    assert_eq!(md.variables().len(), table.len());
    for v in &table {
        let x = md
            .variable(&v.name)
            .unwrap_or_else(|| panic!("{} missing from the description", v.name));
        assert_eq!(x.value_reference, v.vr, "{}", v.name);
        assert_eq!(x.var_type(), Some(v.var_type), "{}", v.name);
    }
}

#[test]
fn importer_loads_both_packed_fmus_with_the_models_variable_tables() {
    let (c, p) = load_fmus();
    same_table::<ControllerModel>(&c);
    same_table::<PlantModel>(&p);
}

/// Every variable of the table, read back by value reference from an initialized instance of
/// the binary, as its start value (or as a readable output).
fn binary_knows_every_variable<M: Model>(fmu: &Fmu) {
    let mut inst = fmu.instantiate("table", false, false).expect("instantiate");
    Slave::setup_experiment(&mut inst, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter");
    inst.exit_initialization_mode().expect("exit");
    for v in M::variables() {
        let vr = [v.vr];
        let start = v.start.as_ref();
        let read = match v.var_type {
            VarType::Real => {
                let mut x = [0.0];
                inst.get_real(&vr, &mut x).map(|()| match start {
                    Some(Start::Real(s)) => assert_eq!(x[0], *s, "{}", v.name),
                    _ => assert!(x[0].is_finite(), "{}", v.name),
                })
            }
            VarType::Integer => {
                let mut x = [0];
                inst.get_integer(&vr, &mut x).map(|()| {
                    if let Some(Start::Integer(s)) = start {
                        assert_eq!(x[0], *s, "{}", v.name);
                    }
                })
            }
            VarType::Boolean => {
                let mut x = [false];
                inst.get_boolean(&vr, &mut x).map(|()| {
                    if let Some(Start::Boolean(s)) = start {
                        assert_eq!(x[0], *s, "{}", v.name);
                    }
                })
            }
            VarType::String => inst.get_string(&vr).map(|x| {
                if let Some(Start::String(s)) = start {
                    assert_eq!(&x[0], s, "{}", v.name);
                }
            }),
        };
        read.unwrap_or_else(|e| panic!("{} (vr {}): {e:?}", v.name, v.vr));
    }
}

/// Guards against packing a fresh modelDescription.xml around a stale cdylib (the description
/// comes from the models compiled into `naodrl`, the binary from the last build of the export
/// crates): every variable of the table must be readable, with its start value, from the binary.
#[test]
fn regression_packed_binary_matches_its_description() {
    let (c, p) = load_fmus();
    binary_knows_every_variable::<ControllerModel>(&c);
    binary_knows_every_variable::<PlantModel>(&p);
}

fn learning_params() -> Vec<(&'static str, Value)> {
    vec![
        ("scheme", Value::Text("NeASh".into())),
        ("seed", Value::Int(11)),
        ("max_episodes", Value::Int(40)),
    ]
}

#[test]
fn fmu_loop_steps_bit_for_bit_like_the_native_loop() {
    let fmus = load_fmus();
    let plant = [("seed", Value::Int(5))];
    let a = trace(&mut fmu_loop(&fmus, &learning_params(), &plant), 600);
    let b = trace(&mut native_loop(&learning_params(), &plant), 600);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the FMU loop departs from the native loop");
    // The trace covers episode ends and a moving schedule, not a constant signal.
    let dones = a.chunks(13).filter(|s| s[7] == 1).count();
    assert!(dones >= 2, "only {dones} episodes in 600 steps");
}

#[test]
fn misuse_through_the_importer_is_an_error_and_the_library_lives_on() {
    let fmu = Fmu::load(plant_fmu()).expect("load");
    let mut p = fmu.instantiate("misuse", false, true).expect("instantiate");
    assert!(
        Slave::do_step(&mut p, 0.0, 0.2).is_err(),
        "doStep before initialization"
    );
    Slave::setup_experiment(&mut p, 0.0, None).expect("setup");
    p.enter_initialization_mode().expect("enter");
    assert!(
        p.enter_initialization_mode().is_err(),
        "enterInitializationMode twice"
    );
    p.exit_initialization_mode().expect("exit");
    // A NaN command reaches the plant (fmi2Warning), which runs it as 0 and flags a fault.
    p.set_real(&[pvr::VX.0], &[f64::NAN])
        .expect("a NaN input is accepted with a warning");
    assert!(
        p.set_real(&[pvr::OBS[0].0], &[1.0]).is_err(),
        "setReal of an output"
    );
    assert!(
        p.set_real(&[9999], &[1.0]).is_err(),
        "unknown value reference"
    );
    let mut x = [0.0];
    assert!(
        p.get_real(&[9999], &mut x).is_err(),
        "getReal of an unknown reference"
    );
    p.terminate().expect("terminate");
    assert!(
        Slave::do_step(&mut p, 0.0, 0.2).is_err(),
        "doStep after terminate"
    );
    drop(p);
    // A fresh instance of the same loaded library still works.
    let mut q = fmu.instantiate("fresh", false, false).expect("instantiate");
    Slave::setup_experiment(&mut q, 0.0, None).expect("setup");
    q.enter_initialization_mode().expect("enter");
    q.exit_initialization_mode().expect("exit");
    q.set_real(&[pvr::VX.0], &[100.0]).expect("set vx");
    Slave::do_step(&mut q, 0.0, 0.2).expect("step");
    q.get_real(&[pvr::OBS[0].0], &mut x).expect("rho");
    assert!((900.0..1100.0).contains(&x[0]), "rho = {}", x[0]);
}

#[test]
fn controller_rejects_a_wrong_scheme_at_initialization() {
    let fmu = Fmu::load(naodrl_integration::controller_fmu()).expect("load");
    let mut c = fmu.instantiate("bad", false, true).expect("instantiate");
    Slave::setup_experiment(&mut c, 0.0, None).expect("setup");
    c.enter_initialization_mode().expect("enter");
    // The scheme is an Enumeration: a value that is not one of its items is refused at once.
    let err = c
        .set_integer(&[cvr::SCHEME.0], &[9])
        .expect_err("no scheme has the value 9");
    assert!(
        err.mentions("\"scheme\" (vr 21) is outside [1, 5]"),
        "{err}"
    );
    c.exit_initialization_mode()
        .expect("the instance lives on with its default scheme");
}
