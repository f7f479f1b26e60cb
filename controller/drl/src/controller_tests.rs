use super::*;
use crate::config::ExplorationParams;
use crate::features::{FeatureConfig, Support};
use crate::presets::{dribbling, kicking, mountain_car, FeatureKind, Simulator, SourceQuality};
use crate::schedule::Decay;
use rand::Rng;

type Input = ([f64; 4], [f64; 3], bool);

/// A fixed input sequence (independent of the actions): episodes of 20 to 60 steps.
fn inputs(seed: u64, n: usize) -> Vec<Input> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v = Vec::with_capacity(n);
    let mut left = 0;
    while v.len() < n {
        if left == 0 {
            left = rng.gen_range(20..60);
        }
        left -= 1;
        let obs: [f64; 4] = [
            rng.gen_range(0.0..1000.0),
            rng.gen_range(-80.0..80.0),
            rng.gen_range(-100.0..100.0),
            1500.0,
        ];
        let r = -(obs[0] / 2000.0 + obs[1].abs() / 90.0 + obs[2].abs() / 90.0);
        v.push((obs, [r; 3], left == 0));
    }
    v
}

fn run(c: &mut Controller, xs: &[Input]) -> Vec<f64> {
    xs.iter()
        .flat_map(|(o, r, d)| c.step(o, r, *d).to_vec())
        .collect()
}

fn hq(scheme: Scheme) -> ControllerConfig {
    kicking(scheme, SourceQuality::High, Simulator::TwoD)
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let xs = inputs(1, 3000);
    for scheme in [Scheme::Ind, Scheme::CoSh, Scheme::NeASh] {
        let mut a = Controller::new(hq(scheme), 42).unwrap();
        let mut b = Controller::new(hq(scheme), 42).unwrap();
        let mut c = Controller::new(hq(scheme), 43).unwrap();
        let (ra, rb, rc) = (run(&mut a, &xs), run(&mut b, &xs), run(&mut c, &xs));
        assert_eq!(
            ra.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            rb.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(a.snapshot(), b.snapshot());
        assert_ne!(ra, rc, "{scheme:?}: another seed gives another run");
        assert!(a.episode() > 40);
    }
}

#[test]
fn snapshot_restore_continues_bit_for_bit() {
    let xs = inputs(2, 2000);
    for cfg in [
        hq(Scheme::NeASh),
        hq(Scheme::CoSh),
        mountain_car(Scheme::Crl),
    ] {
        let mut a = Controller::new(cfg.clone(), 7).unwrap();
        run(&mut a, &xs[..1013]); // mid-episode: pending pair and traces live
        let snap = a.snapshot();
        let tail_a = run(&mut a, &xs[1013..]);
        let mut b = Controller::new(dribbling(Scheme::Ind, FeatureKind::Tabular), 99).unwrap();
        b.restore(&snap).unwrap();
        assert_eq!(b.snapshot(), snap);
        let tail_b = run(&mut b, &xs[1013..]);
        assert_eq!(tail_a, tail_b);
        assert_eq!(a.snapshot(), b.snapshot());
    }
}

#[test]
fn policy_round_trip_and_rejections() {
    let xs = inputs(3, 1500);
    let mut a = Controller::new(hq(Scheme::Ind), 1).unwrap();
    run(&mut a, &xs);
    let bytes = a.policy_bytes();
    let b = Controller::from_policy(&bytes, 5).unwrap();
    assert_eq!(b.weights(), a.weights());
    assert_eq!(b.episode(), a.episode());
    assert_eq!(b.epsilon(), a.epsilon());
    let mut c = Controller::new(hq(Scheme::Ind), 9).unwrap();
    c.load_policy(&bytes).unwrap();
    assert_eq!(c.weights(), a.weights());
    let file = PolicyFile::decode(&bytes).unwrap();
    assert_eq!(&file.config, a.config());

    // Bit flips anywhere (header, config, weights, checksum).
    for &pos in &[
        0,
        9,
        13,
        25,
        200,
        bytes.len() / 2,
        bytes.len() - 9,
        bytes.len() - 1,
    ] {
        let mut bad = bytes.clone();
        bad[pos] ^= 0x10;
        assert!(c.load_policy(&bad).is_err(), "flip at {pos}");
    }
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    assert!(matches!(
        c.load_policy(&flipped),
        Err(PolicyError::Checksum { .. })
    ));
    // Truncation.
    for &len in &[0, 5, 19, 27, 100, bytes.len() - 1] {
        assert!(
            matches!(
                c.load_policy(&bytes[..len]),
                Err(PolicyError::Truncated { .. }) | Err(PolicyError::Magic { .. })
            ),
            "len {len}"
        );
    }
    assert!(matches!(
        c.load_policy(&bytes[..100]),
        Err(PolicyError::Truncated { .. })
    ));
    // Foreign magic, snapshot given as policy, newer version.
    let mut foreign = bytes.clone();
    foreign[..8].copy_from_slice(b"PK\x03\x04abcd");
    assert!(matches!(
        c.load_policy(&foreign),
        Err(PolicyError::Magic { .. })
    ));
    assert!(matches!(
        c.load_policy(&a.snapshot()),
        Err(PolicyError::Magic { .. })
    ));
    assert!(matches!(c.restore(&bytes), Err(PolicyError::Magic { .. })));
    let mut newer = bytes.clone();
    newer[8] = 2;
    assert!(matches!(
        c.load_policy(&newer),
        Err(PolicyError::Version { found: 2 })
    ));
    // Wrong shape: a dribbling policy into a kicking controller.
    let d = Controller::new(dribbling(Scheme::Ind, FeatureKind::Rbf), 1).unwrap();
    assert!(matches!(
        c.load_policy(&d.policy_bytes()),
        Err(PolicyError::Shape { .. })
    ));
    // Nothing was loaded by the failures.
    assert_eq!(c.weights(), a.weights());
}

#[test]
fn nan_inputs_do_not_corrupt_weights() {
    let xs = inputs(4, 500);
    let mut c = Controller::new(hq(Scheme::Ind), 3).unwrap();
    run(&mut c, &xs[..250]);
    let before: Vec<Vec<f64>> = c.weights().iter().map(|w| w.to_vec()).collect();
    let snap = c.snapshot();
    let nan_obs = [f64::NAN, 0.0, 0.0, 0.0];
    assert!(matches!(
        c.try_step(&nan_obs, &[0.0; 3], false),
        Err(StepError::NonFiniteObs { index: 0, .. })
    ));
    assert!(matches!(
        c.try_step(&xs[0].0, &[0.0, f64::INFINITY, 0.0], false),
        Err(StepError::NonFiniteReward { index: 1, .. })
    ));
    assert!(matches!(
        c.try_step(&[0.0; 3], &[0.0; 3], false),
        Err(StepError::ObsLength { .. })
    ));
    assert_eq!(c.snapshot(), snap, "try_step rejections change nothing");
    assert_eq!(c.step(&xs[1].0, &[f64::NAN; 3], false), &[0.0; 3]);
    assert_eq!(c.step(&xs[1].0, &[0.0; 3], true), &[0.0; 3]);
    assert_eq!(c.rejected_steps(), 1);
    let after: Vec<Vec<f64>> = c.weights().iter().map(|w| w.to_vec()).collect();
    assert_eq!(before, after, "no update bridged the rejected step");
    run(&mut c, &xs[250..]);
    assert!(c.weights().iter().all(|w| w.iter().all(|v| v.is_finite())));
}

#[test]
fn protocol_first_step_done_and_schedule() {
    let mut c = Controller::new(hq(Scheme::Ind), 3).unwrap();
    let o = [500.0, 10.0, 20.0, 1500.0];
    let w0: Vec<f64> = c.weights()[0].to_vec();
    c.step(&o, &[5.0; 3], false);
    assert_eq!(c.weights()[0], &w0[..], "the first step only selects");
    c.step(&o, &[5.0; 3], false);
    assert_ne!(c.weights()[0], &w0[..]);
    assert_eq!(c.step(&o, &[1.0; 3], true), &[0.0; 3]);
    assert_eq!(c.episode(), 1);
    assert_eq!(c.epsilon(), (-30.0f64 / 2000.0).exp());
    for _ in 0..999 {
        c.step(&o, &[0.0; 3], true);
    }
    assert!((c.epsilon() - (-15.0f64).exp()).abs() < 1e-15);
    let mut n = Controller::new(hq(Scheme::NeASh), 3).unwrap();
    for _ in 0..200 {
        n.step(&o, &[0.0; 3], true);
    }
    assert!((n.beta() - (-29.0f64 * 0.1).exp()).abs() < 1e-15);
}

/// Synchronized CoSh: one draw for all agents, so the three agents take the source's
/// action together or not at all; independent draws mix them.
#[test]
fn synchronized_transfer_is_shared() {
    let mut cfg = hq(Scheme::CoSh);
    cfg.exploration = ExplorationParams {
        epsilon0: 0.0,
        beta0: 0.5,
        decay: Decay::Constant,
        synchronized: true,
    };
    for a in &mut cfg.agents {
        a.sarsa.initial_q = 0.0;
    }
    let o = [500.0, 10.0, 20.0, 1500.0];
    let src = [120.0, 0.0, 11.25]; // nearest actions to (120, -2, 10); greedy gives (0, -70, -30)
    for sync in [true, false] {
        cfg.exploration.synchronized = sync;
        let mut c = Controller::new(cfg.clone(), 8).unwrap();
        let (mut mixed, mut all) = (0, 0);
        for _ in 0..2000 {
            let a = c.step(&o, &[0.0; 3], false).to_vec();
            let k = (0..3).filter(|&m| a[m] == src[m]).count();
            assert!(k == 0 || k == 3 || !sync, "{a:?}");
            mixed += (k == 1 || k == 2) as usize;
            all += (k == 3) as usize;
        }
        if sync {
            assert!((all as f64 - 1000.0).abs() < 4.0 * 500f64.sqrt(), "{all}");
        } else {
            // P(all three) = 1/8, P(mixed) = 3/4.
            assert!(
                (all as f64 - 250.0).abs() < 4.0 * (2000.0 * 0.125 * 0.875f64).sqrt(),
                "{all}"
            );
            assert!(
                (mixed as f64 - 1500.0).abs() < 4.0 * (2000.0 * 0.25 * 0.75f64).sqrt(),
                "{mixed}"
            );
        }
    }
}

/// With epsilon = 1 the actions depend only on the random stream, so sparse and dense
/// features see the same transitions: after 2000 learning steps the weights agree to within
/// 1e-3 of their largest magnitude (stated tolerance).
#[test]
fn sparse_learning_stays_close_to_dense() {
    let xs = inputs(5, 2000);
    let mut cfg = hq(Scheme::Ind);
    cfg.exploration.decay = Decay::Constant;
    let mut dense = cfg.clone();
    for a in &mut dense.agents {
        if let FeatureConfig::Rbf(r) = &mut a.features {
            r.support = Support::Dense;
        }
    }
    let mut s = Controller::new(cfg, 11).unwrap();
    let mut d = Controller::new(dense, 11).unwrap();
    assert_eq!(run(&mut s, &xs), run(&mut d, &xs));
    for (ws, wd) in s.weights().iter().zip(d.weights()) {
        let scale = wd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = ws
            .iter()
            .zip(wd)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        eprintln!("sparse vs dense learning: max weight error {err:e}, scale {scale}");
        assert!(
            scale > 0.1 && err < 1e-3 * scale,
            "err {err}, scale {scale}"
        );
    }
}

#[test]
fn memory_budgets() {
    let mut w = crate::bench::Workload::kicking(Scheme::NeASh, 1).unwrap();
    for _ in 0..20_000 {
        w.step();
    }
    let (weights, traces) = w.controller().memory_bytes();
    assert_eq!(weights, 2145 * 48 * 8);
    assert!(
        weights + traces <= 1 << 20,
        "DRL {weights} + {traces} bytes"
    );
    let mut w = crate::bench::Workload::kicking(Scheme::Crl, 1).unwrap();
    for _ in 0..2_000 {
        w.step();
    }
    let (weights, traces) = w.controller().memory_bytes();
    assert_eq!(weights, 2145 * 4080 * 8);
    assert!(
        weights + traces <= 2 * weights,
        "CRL {weights} + {traces} bytes"
    );
}

#[test]
fn crl_and_source_only_act_in_range() {
    let xs = inputs(6, 300);
    let mut c = Controller::new(hq(Scheme::Crl), 2).unwrap();
    let sets = crate::presets::kicking_actions();
    for (o, r, d) in &xs {
        let a = c.step(o, r, *d);
        for (v, s) in a.iter().zip(&sets) {
            assert_eq!(*v, s.value(s.nearest(*v)));
        }
    }
    let mut s = Controller::new(hq(Scheme::SourceOnly), 2).unwrap();
    assert!(!s.learning());
    assert_eq!(
        s.step(&[50.0, 10.0, 20.0, 0.0], &[0.0; 3], false),
        &[120.0, -20.0, -18.75]
    );
    assert_eq!(
        s.step(&[500.0, 10.0, 200.0, 0.0], &[0.0; 3], false),
        &[120.0, -20.0, 11.25]
    );
}

/// Learning sanity through the facade: one-step episodes over a 1-D state where the
/// terminal reward is -|a - 80| / 100: the greedy policy learns to pick 80 mm/s everywhere.
#[test]
fn learns_a_one_dimensional_task() {
    let mut cfg = hq(Scheme::Ind);
    cfg.agents.truncate(1);
    cfg.agents[0].state = vec![0];
    cfg.agents[0].features = FeatureConfig::rbf(vec![crate::features::Axis::new(0.0, 120.0, 7)]);
    cfg.exploration.decay = Decay::Exponential {
        dec: 5.0,
        max_episodes: 3000,
    };
    let mut c = Controller::new(cfg, 4).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..3000 {
        let x = rng.gen_range(0.0..120.0);
        let a = c.step(&[x, 0.0, 0.0, 0.0], &[0.0], false)[0];
        c.step(&[x, 0.0, 0.0, 0.0], &[-(a - 80.0).abs() / 100.0], true);
    }
    c.set_learning(false);
    for x0 in [0.0, 40.0, 120.0] {
        assert_eq!(c.step(&[x0, 0.0, 0.0, 0.0], &[0.0], false), &[80.0]);
    }
}
