use super::*;

fn table() -> Vec<Variable> {
    vec![
        Variable::real("k", 0)
            .parameter()
            .start(2.0)
            .min(0.0)
            .max(10.0),
        Variable::real("u", 7).input(),
        Variable::real("y", 3).output(),
        Variable::integer("n", 0).output(),
        Variable::boolean("on", 1).tunable().start(true),
        Variable::string("label", 2).parameter().start("hi"),
    ]
}

#[test]
fn starts_and_model_side_access() {
    let mut v = Values::new(table()).unwrap();
    assert_eq!(v.real(RealRef(0)), 2.0);
    assert!(v.boolean(BooleanRef(1)));
    assert_eq!(v.string(StringRef(2)), "hi");
    assert!(v.real(RealRef(5)).is_nan());
    v.set_real(RealRef(3), 4.5);
    v.set_integer(IntegerRef(0), -3);
    assert_eq!(v.real(RealRef(3)), 4.5);
    let mut out = [0; 1];
    v.get_integers(&[0], &mut out).unwrap();
    assert_eq!(out, [-3]);
    v.reset().unwrap();
    assert_eq!(v.real(RealRef(3)), 0.0);
}

/// Only the master's sets count as given; a reset forgets them; the state keeps them.
#[test]
fn given_tells_a_set_value_from_a_start_value() {
    let mut v = Values::new(table()).unwrap();
    let var = |v: &Values, name: &str| {
        v.variables()
            .iter()
            .find(|x| x.name == name)
            .unwrap()
            .clone()
    };
    let a = var(&v, "k");
    assert_eq!(v.given(&a), None);
    v.set_real(RealRef(a.vr), 7.0);
    assert_eq!(
        v.given(&a),
        None,
        "the model's own write is not the master's"
    );
    v.set_reals_checked(&[a.vr], &[2.0], false).unwrap();
    assert_eq!(
        v.given(&a),
        Some(Start::Real(2.0)),
        "set to its start value, still given"
    );
    let stored = v.stored();
    v.reset().unwrap();
    assert_eq!(v.given(&a), None);
    v.restore_stored(stored).unwrap();
    assert_eq!(
        v.given(&a),
        Some(Start::Real(2.0)),
        "a restored state keeps it"
    );
}

#[test]
fn checked_sets_validate_everything_first() {
    let mut v = Values::new(table()).unwrap();
    let e = v
        .set_reals_checked(&[7, 0], &[1.0, 11.0], false)
        .unwrap_err();
    assert!(e.contains("\"k\" (vr 0)") && e.contains("outside"), "{e}");
    assert_eq!(v.real(RealRef(7)), 0.0, "nothing stored on error");
    let e = v.set_reals_checked(&[0], &[f64::NAN], false).unwrap_err();
    assert!(e.contains("not finite"), "{e}");
    let w = v.set_reals_checked(&[7], &[f64::NAN], false).unwrap();
    assert!(w.is_some_and(|w| w.contains("input \"u\"")));
    assert!(
        v.real(RealRef(7)).is_nan(),
        "an input's NaN reaches the model"
    );
    let e = v.set_reals_checked(&[3], &[1.0], false).unwrap_err();
    assert!(e.contains("causality output"), "{e}");
    let e = v.set_reals_checked(&[0], &[1.0], true).unwrap_err();
    assert!(e.contains("after initialization"), "{e}");
    let e = v.set_reals_checked(&[99], &[1.0], true).unwrap_err();
    assert!(e.contains("unknown value reference 99"), "{e}");
    assert_eq!(v.set_reals_checked(&[7, 0], &[1.5, 3.0], false), Ok(None));
    assert_eq!((v.real(RealRef(7)), v.real(RealRef(0))), (1.5, 3.0));
    v.set_booleans_checked(&[1], |_| false, true).unwrap();
    assert!(!v.boolean(BooleanRef(1)));
}

#[test]
fn stored_values_round_trip_and_another_table_is_refused() {
    let mut v = Values::new(table()).unwrap();
    v.set_real(RealRef(3), -0.125);
    v.set_string(StringRef(2), "déjà vu");
    let mut w = Values::new(table()).unwrap();
    w.restore_stored(v.stored()).unwrap();
    assert_eq!(w.real(RealRef(3)), -0.125);
    assert_eq!(w.string(StringRef(2)), "déjà vu");
    let mut other = Values::new(vec![Variable::real("x", 0).parameter()]).unwrap();
    let e = other.restore_stored(v.stored()).unwrap_err();
    assert!(e.contains("this model has"), "{e}");
}
