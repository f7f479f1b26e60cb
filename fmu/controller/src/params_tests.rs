use fmi2::{Model, NativeInstance, Slave, Start, VarType};

use super::*;
use crate::ControllerModel;
use drl::presets::{self, Simulator, SourceQuality};
use drl::schedule::Decay;

/// A parameter as a master sets it: by name, an Enumeration by item.
enum P<'a> {
    R(f64),
    I(i32),
    B(bool),
    S(&'a str),
    E(&'a str),
}

/// An initialized controller with `params` set, after one terminal step: epsilon and beta of
/// episode 1.
fn after_one_episode(params: &[(&str, P)]) -> Result<(f64, f64), String> {
    let vars = ControllerModel::variables();
    let mut c = NativeInstance::<ControllerModel>::new("c", None).map_err(|e| e.to_string())?;
    c.setup_experiment(0.0, None).unwrap();
    c.enter_initialization_mode().unwrap();
    for (name, value) in params {
        let v = vars.iter().find(|v| v.name == *name).expect(name);
        let set = match value {
            P::R(x) => c.set_real(&[v.vr], &[*x]),
            P::I(i) => c.set_integer(&[v.vr], &[*i]),
            P::B(b) => c.set_boolean(&[v.vr], &[*b]),
            P::S(s) => c.set_string(&[v.vr], &[s]),
            P::E(item) => {
                let e = v.enumeration.as_ref().expect("an Enumeration");
                c.set_integer(&[v.vr], &[e.value_of(item).expect(item)])
            }
        };
        set.map_err(|e| e.to_string())?;
    }
    c.exit_initialization_mode().map_err(|e| e.to_string())?;
    c.set_boolean(&[DONE.0], &[true]).unwrap();
    c.do_step(0.0, 0.2).unwrap();
    let mut out = [0.0; 2];
    c.get_real(&[EPSILON.0, BETA.0], &mut out).unwrap();
    Ok((out[0], out[1]))
}

fn epsilon(dec: f64, max_episodes: f64) -> f64 {
    (-dec / max_episodes).exp()
}

/// A scenario that names no `dec` runs Table 1's: 30 Ind, 19 CoSh-SrcHQ, 13 CoSh-SrcLQ,
/// 29 NeASh-SrcHQ, 12 NeASh-SrcLQ (kicking, 2000 episodes); dribbling NeASh 10.
#[test]
fn table1_preset_reaches_the_fmu_when_no_dec_is_set() {
    for (task, scheme, source, dec, max) in [
        ("kicking", "Ind", "kicking-hq", 30.0, 2000.0),
        ("kicking", "CoSh", "kicking-hq", 19.0, 2000.0),
        ("kicking", "CoSh", "kicking-lq", 13.0, 2000.0),
        ("kicking", "NeASh", "kicking-hq", 29.0, 2000.0),
        ("kicking", "NeASh", "kicking-lq", 12.0, 2000.0),
        ("dribbling", "NeASh", "dribbling", 10.0, 1000.0),
    ] {
        let params = [
            ("task", P::E(task)),
            ("scheme", P::E(scheme)),
            ("source", P::E(source)),
        ];
        let (e, _) = after_one_episode(&params).unwrap();
        assert_eq!(e, epsilon(dec, max), "{task} {scheme} {source}");
    }
    // A dec the scenario names wins over the preset's.
    let params = [("scheme", P::E("CoSh")), ("dec", P::R(7.0))];
    assert_eq!(after_one_episode(&params).unwrap().0, epsilon(7.0, 2000.0));
}

/// The preset is the start value tune reads: Table 1's per scheme, through the table.
#[test]
fn start_values_are_the_preset_s() {
    let dec = |scheme, source| {
        let s = Settings::preset(Task::Kicking, scheme, source).unwrap();
        value_of("dec", &s)
    };
    assert_eq!(dec(Scheme::Ind, Source::KickingHq), Some(Start::Real(30.0)));
    assert_eq!(
        dec(Scheme::CoSh, Source::KickingHq),
        Some(Start::Real(19.0))
    );
    assert_eq!(
        dec(Scheme::NeASh, Source::KickingLq),
        Some(Start::Real(12.0))
    );
    let rho = Settings::preset(Task::Kicking, Scheme::NeASh, Source::KickingLq).unwrap();
    assert_eq!(value_of("neash_rho", &rho), Some(Start::Real(16.0)));
}

/// The `config` string replaces the preset, and a parameter set beside it applies over it.
#[test]
fn parameters_apply_over_a_config_string() {
    let mut config = presets::kicking(Scheme::Ind, SourceQuality::High, Simulator::TwoD);
    config.exploration.decay = Decay::Exponential {
        dec: 40.0,
        max_episodes: 100,
    };
    let text = toml::to_string(&config).unwrap();
    let (e, _) = after_one_episode(&[("config", P::S(&text))]).unwrap();
    assert_eq!(
        e,
        epsilon(40.0, 100.0),
        "the config's decay, not the preset's"
    );
    let (e, _) = after_one_episode(&[("config", P::S(&text)), ("dec", P::R(10.0))]).unwrap();
    assert_eq!(e, epsilon(10.0, 100.0), "dec over the config");
    let (e, _) = after_one_episode(&[("max_episodes", P::I(50)), ("config", P::S(&text))]).unwrap();
    assert_eq!(e, epsilon(40.0, 50.0));
}

/// Beta, the transfer probability, is 0 for Ind, which shares nothing; CoSh's decays.
#[test]
fn ind_reports_beta_zero() {
    let (_, beta) = after_one_episode(&[("scheme", P::E("Ind"))]).unwrap();
    assert_eq!(beta, 0.0);
    let (_, beta) = after_one_episode(&[("scheme", P::E("CoSh"))]).unwrap();
    assert_eq!(beta, epsilon(19.0, 2000.0));
}

/// Every choice is an Enumeration whose items are drl's own names (its serde names), and
/// a switch set either way applies.
#[test]
fn every_choice_is_an_enumeration_with_drl_s_names() {
    let vars = ControllerModel::variables();
    let items = |name: &str| {
        let v = vars.iter().find(|v| v.name == name).unwrap();
        assert_eq!(v.var_type, VarType::Integer);
        v.enumeration.as_ref().expect(name).items.clone()
    };
    assert_eq!(items("scheme"), ["Ind", "CoSh", "NeASh", "CRL", "Src"]);
    assert_eq!(items("draws"), ["synchronized", "independent", "authors"]);
    assert_eq!(items("exploration"), ["epsilon-greedy", "softmax"]);
    assert_eq!(items("neash_spread"), ["range-over-rho", "rho"]);
    assert_eq!(items("neash_exploit"), ["nearby", "exploration"]);
    assert_eq!(items("first_action"), ["select", "fixed"]);
    assert_eq!(items("source").len(), 5);
    for (text, scheme) in [
        ("NeASh", Scheme::NeASh),
        ("neash", Scheme::NeASh),
        ("Src", Scheme::SourceOnly),
    ] {
        let s: Scheme = serde_json::from_value(serde_json::json!(text)).unwrap();
        assert_eq!(s, scheme, "{text}");
    }
    let (e, _) =
        after_one_episode(&[("exploration", P::E("softmax")), ("tau0", P::R(5.0))]).unwrap();
    assert_eq!(e, epsilon(30.0, 2000.0));
    after_one_episode(&[("random_ties", P::B(false)), ("learning", P::B(false))]).unwrap();
}

/// A wrong-type or out-of-range set is an error at the set; an unfit source at
/// initialization, naming it.
#[test]
fn bad_parameters_are_errors() {
    assert!(after_one_episode(&[("dec", P::I(3))]).is_err());
    assert!(after_one_episode(&[("alpha", P::R(2.0))]).is_err());
    let e = after_one_episode(&[
        ("task", P::E("mountain-car-3d")),
        ("source", P::E("kicking-hq")),
    ])
    .unwrap_err();
    assert!(e.contains("kicking-hq"), "{e}");
}

fmi2::readme_table_tests!(ControllerModel, "naodrl-controller-fmu");
