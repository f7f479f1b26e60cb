//! The FMU's parameters reach the configuration both ways: a switch turned off over a
//! `config` string, the walk's substeps, each reading switch.

use super::*;

/// The parameter values of a fresh instance, with `set` applied.
fn values(set: impl FnOnce(&mut Values)) -> Values {
    let mut v = Values::new(PlantModel::variables()).expect("a valid table");
    set(&mut v);
    v
}

/// The value of `item` in the Enumeration parameter `name`.
fn code(name: &str, item: &str) -> i32 {
    let var = PlantModel::variables()
        .into_iter()
        .find(|v| v.name == name)
        .expect("a parameter");
    var.enumeration
        .and_then(|e| e.value_of(item))
        .unwrap_or_else(|| panic!("{name} has no item {item}"))
}

#[test]
fn a_realism_switch_turns_off_over_the_config_string() {
    let on = "[realism]\nlatency = true\nhold_walk_step = true\n";
    let c = read_config(&values(|v| v.set_string(CONFIG, on))).unwrap();
    assert!(
        c.realism.latency && c.realism.hold_walk_step,
        "the config's"
    );
    let c = read_config(&values(|v| {
        v.set_string(CONFIG, on);
        v.set_integer(LATENCY, code("latency", "off"));
    }))
    .unwrap();
    assert!(!c.realism.latency && c.realism.hold_walk_step);
    let c = read_config(&values(|v| v.set_integer(LATENCY, code("latency", "on")))).unwrap();
    assert!(c.realism.latency);
}

#[test]
fn substeps_and_each_reading_switch_go_both_ways() {
    let authors = code("model", "authors-2d");
    let c = read_config(&values(|v| v.set_integer(MODEL, authors))).unwrap();
    assert_eq!(
        c.walk.substeps, 1,
        "the authors' model: one contact test a period"
    );
    let c = read_config(&values(|v| {
        v.set_integer(MODEL, authors);
        v.set_integer(SUBSTEPS, 16);
    }))
    .unwrap();
    assert_eq!(c.walk.substeps, 16);
    // Each authors' switch back to the other reading, and the eq2 model's to the authors'.
    let TaskConfig::Kicking(k) = read_config(&values(|v| {
        v.set_integer(MODEL, authors);
        v.set_integer(ROLL_OUT, code("roll_out", "instant"));
        v.set_integer(ROLL_SPEED, code("roll_speed", "linear"));
        v.set_integer(GOAL_TEST, code("goal_test", "crossing"));
        v.set_integer(PUSH_HEADING, code("push_heading", "contact"));
        v.set_integer(PERCEPTION, code("perception", "per-component"));
    }))
    .unwrap()
    .task
    else {
        panic!("kicking")
    };
    assert_eq!(
        (k.roll_out, k.roll_speed, k.goal_test),
        (RollOut::Instant, RollSpeed::Linear, GoalTest::Crossing)
    );
    assert_eq!(
        (k.soccer.push_heading, k.soccer.perception),
        (PushHeading::Contact, PerceptionNoise::PerComponent)
    );
    let TaskConfig::Kicking(k) = read_config(&values(|v| {
        v.set_integer(MODEL, code("model", "eq2"));
        v.set_integer(ROLL_OUT, code("roll_out", "per-period"));
        v.set_integer(PERCEPTION, code("perception", "shared"));
    }))
    .unwrap()
    .task
    else {
        panic!("kicking")
    };
    assert_eq!(k.roll_out, RollOut::PerPeriod);
    assert_eq!(k.soccer.perception, PerceptionNoise::Shared);
}
