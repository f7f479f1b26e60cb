//! The FMU's parameters reach the configuration both ways: a switch turned off over a
//! `config` string, the walk's substeps by their own key, each reading switch, `k`, `psi0`
//! and `alpha0` only when set.

use fmi2::Start;
use nao_plant::{
    GoalTest, KickModel, KickingParams, PerceptionNoise, PlantConfig, PushHeading, RollOut,
    RollSpeed,
};

use super::*;

/// The configuration of a fresh instance with `params` set as a master sets them (an
/// Enumeration by item name).
fn config(params: &[(&str, &str)]) -> Result<PlantConfig, String> {
    let mut v = Values::new(PlantModel::variables()).expect("a valid table");
    for (name, text) in params {
        let var = v
            .variables()
            .iter()
            .find(|x| x.name == *name)
            .unwrap()
            .clone();
        let value = match (&var.enumeration, var.var_type) {
            (Some(e), _) => Start::Integer(e.value_of(text).unwrap_or(0)),
            (None, fmi2::VarType::Real) => Start::Real(text.parse().unwrap()),
            (None, fmi2::VarType::Integer) => Start::Integer(text.parse().unwrap()),
            (None, _) => Start::String((*text).into()),
        };
        v.set_by_name(name, value)?;
    }
    read_config(&v)
}

fn kicking(params: &[(&str, &str)]) -> KickingParams {
    match config(params).unwrap().task {
        TaskConfig::Kicking(k) => k,
        other => panic!("{other:?}"),
    }
}

/// Nothing set: the eq2 preset, the configuration the plant always defaulted to.
#[test]
fn nothing_set_is_the_default_configuration() {
    assert_eq!(config(&[]).unwrap(), PlantConfig::default());
    assert_eq!(PlantConfig::kicking(KickModel::Eq2), PlantConfig::default());
}

#[test]
fn a_realism_switch_turns_off_over_the_config_string() {
    let on = "[realism]\nlatency = true\nhold_walk_step = true\n";
    let c = config(&[("config", on)]).unwrap();
    assert!(
        c.realism.latency && c.realism.hold_walk_step,
        "the config's"
    );
    let c = config(&[("config", on), ("latency", "off")]).unwrap();
    assert!(!c.realism.latency && c.realism.hold_walk_step);
    let c = config(&[
        ("config", on),
        ("hold_walk_step", "off"),
        ("latency", "off"),
    ])
    .unwrap();
    assert!(!c.realism.latency && !c.realism.hold_walk_step);
    assert!(config(&[("latency", "on")]).unwrap().realism.latency);
    assert!(
        !config(&[("bhuman_perception", "off")])
            .unwrap()
            .realism
            .bhuman_perception
    );
}

/// `walk.substeps` by its own key, over the model's and over a config string.
#[test]
fn substeps_by_a_scenario_key() {
    let authors = [("model", "authors-2d")];
    assert_eq!(
        config(&authors).unwrap().walk.substeps,
        1,
        "the authors' model"
    );
    let c = config(&[("model", "authors-2d"), ("substeps", "16")]).unwrap();
    assert_eq!(c.walk.substeps, 16);
    let c = config(&[("config", "[walk]\nsubsteps = 3\n"), ("substeps", "7")]).unwrap();
    assert_eq!(c.walk.substeps, 7);
    assert_eq!(
        config(&[("config", "[walk]\nsubsteps = 3\n")])
            .unwrap()
            .walk
            .substeps,
        3
    );
    assert!(config(&[("substeps", "0")]).is_err(), "below its min");
}

/// `k`, `psi0` and `alpha0` keep a config string's values unless set.
#[test]
fn eq2_constants_do_not_override_the_config_string() {
    let text = toml::to_string(&PlantConfig::with_task(TaskConfig::Kicking(
        KickingParams {
            k: 600.0,
            psi0: 300.0,
            alpha0: 20.0,
            ..KickingParams::default()
        },
    )))
    .unwrap();
    let k = kicking(&[("config", &text)]);
    assert_eq!((k.k, k.psi0, k.alpha0), (600.0, 300.0, 20.0));
    let k = kicking(&[("config", &text), ("psi0", "150")]);
    assert_eq!((k.k, k.psi0, k.alpha0), (600.0, 150.0, 20.0));
}

#[test]
fn each_reading_switch_goes_both_ways() {
    let k = kicking(&[
        ("model", "authors-2d"),
        ("roll_out", "instant"),
        ("roll_speed", "linear"),
        ("goal_test", "crossing"),
        ("push_heading", "contact"),
        ("perception", "per-component"),
    ]);
    assert_eq!(
        (k.roll_out, k.roll_speed, k.goal_test),
        (RollOut::Instant, RollSpeed::Linear, GoalTest::Crossing)
    );
    assert_eq!(
        (k.soccer.push_heading, k.soccer.perception),
        (PushHeading::Contact, PerceptionNoise::PerComponent)
    );
    let k = kicking(&[
        ("model", "eq2"),
        ("roll_out", "per-period"),
        ("perception", "shared"),
    ]);
    assert_eq!(k.roll_out, RollOut::PerPeriod);
    assert_eq!(k.soccer.perception, PerceptionNoise::Shared);
    let c = config(&[("model", "authors-2d"), ("goal_half_width", "750")]).unwrap();
    assert_eq!(c.field.goal_half_width, 750.0);
}

/// A parameter that does not fit the task, a model of another task, or a model beside a
/// config string is an error naming it.
#[test]
fn misfits_are_errors_that_name_the_parameter() {
    let e = config(&[("task", "dribbling"), ("roll_out", "instant")]).unwrap_err();
    assert!(e.contains("roll_out") && e.contains("kicking only"), "{e}");
    let e = config(&[("task", "dribbling"), ("model", "eq2")]).unwrap_err();
    assert!(e.contains("eq6, authors-2d"), "{e}");
    let e = config(&[("task", "mountain-car-3d"), ("noise", "0.1")]).unwrap_err();
    assert!(e.contains("noise"), "{e}");
    let e = config(&[("config", "[walk]\nsubsteps = 3\n"), ("model", "eq2")]).unwrap_err();
    assert!(e.contains("model"), "{e}");
    let e = config(&[("task", "dribbling"), ("reward", "eq2")]).unwrap_err();
    assert!(e.contains("reward"), "{e}");
    assert!(config(&[("task", "dribbling"), ("reward", "graded")]).is_ok());
}

fmi2::readme_table_tests!(PlantModel, "naodrl-plant-fmu");
