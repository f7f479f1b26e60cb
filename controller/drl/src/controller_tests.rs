use super::*;
use crate::config::{DrawSharing, ExplorationParams};
use crate::features::{FeatureConfig, Support};
use crate::presets::{dribbling, kicking, mountain_car, FeatureKind, Simulator, SourceQuality};
use crate::schedule::Decay;
use frame::FrameError;
use rand::Rng;

type Input = ([f64; 4], [f64; 3], bool);

const N: EpisodeEnd = EpisodeEnd::None;
const T: EpisodeEnd = EpisodeEnd::Terminal;

/// A `done` flag of the inputs as a terminal end.
fn end(done: bool) -> EpisodeEnd {
    EpisodeEnd::from_flags(done, false)
}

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
        .flat_map(|(o, r, d)| c.step(o, r, end(*d)).to_vec())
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

/// The agents that share a state share their update's marks, so a snapshot whose shared
/// pending states differ (valid for each agent alone) is refused, and one that agrees loads.
#[test]
fn restore_refuses_shared_agents_with_other_pending_states() {
    let xs = inputs(4, 600);
    let mut a = Controller::new(hq(Scheme::Ind), 3).unwrap();
    run(&mut a, &xs[..317]);
    let snap = a.snapshot();
    let (file, mut state) = crate::policy_file::decode_snapshot(&snap).unwrap();
    assert!(!state.units[2].prev_phi.is_empty());
    let mut c = Controller::new(hq(Scheme::Ind), 3).unwrap();
    let same =
        crate::policy_file::encode_snapshot(&file.config, file.episode, &a.weights(), &state);
    c.restore(&same).unwrap();
    state.units[2].prev_phi[0] *= 0.5;
    let other =
        crate::policy_file::encode_snapshot(&file.config, file.episode, &a.weights(), &state);
    let e = c.restore(&other).unwrap_err();
    assert!(matches!(e, PolicyError::Corrupt(_)), "{e}");
    assert!(
        e.to_string().contains("agent 2 differs from agent 0"),
        "{e}"
    );
    assert_eq!(c.snapshot(), snap, "a refused restore changes nothing");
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

    // Bit flips anywhere (header, config, weights, checksum), truncation, a foreign file,
    // a snapshot given as a policy, a newer version: refused, the format named.
    let named = |e: PolicyError, format: &str| {
        assert!(e.to_string().contains(format), "{e}");
        e
    };
    for &pos in &[
        0,
        9,
        13,
        25,
        200,
        bytes.len() / 2,
        bytes.len() - 5,
        bytes.len() - 1,
    ] {
        let mut bad = bytes.clone();
        bad[pos] ^= 0x10;
        named(c.load_policy(&bad).unwrap_err(), "policy file");
    }
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    let e = named(c.load_policy(&flipped).unwrap_err(), "policy file");
    assert!(
        matches!(e, PolicyError::Frame(FrameError::Checksum { .. })),
        "{e}"
    );
    for &len in &[0, 5, 19, 27, 100, bytes.len() - 1] {
        let e = named(c.load_policy(&bytes[..len]).unwrap_err(), "policy file");
        assert!(
            matches!(e, PolicyError::Frame(FrameError::Truncated { .. })),
            "{e}"
        );
    }
    let mut foreign = bytes.clone();
    foreign[..8].copy_from_slice(b"PK\x03\x04abcd");
    let e = named(c.load_policy(&foreign).unwrap_err(), "policy file expected");
    assert!(
        matches!(e, PolicyError::Frame(FrameError::Magic { .. })),
        "{e}"
    );
    named(
        c.load_policy(&a.snapshot()).unwrap_err(),
        "policy file expected",
    );
    named(c.restore(&bytes).unwrap_err(), "learner snapshot expected");
    let mut newer = bytes.clone();
    newer[8] = 5;
    let e = named(c.load_policy(&newer).unwrap_err(), "policy file version 5");
    assert!(
        matches!(e, PolicyError::Frame(FrameError::Version { found: 5, .. })),
        "{e}"
    );
    // The learner snapshot: the same refusals under its own name, and its older versions.
    // A byte flipped in the middle, and the bytes without their last `cut`.
    let damaged = |bytes: &[u8], cut: usize| {
        let mut flipped = bytes.to_vec();
        flipped[bytes.len() / 2] ^= 1;
        (flipped, bytes[..bytes.len() - cut].to_vec())
    };
    let snap = a.snapshot();
    let (bad, short) = damaged(&snap, 3);
    named(c.restore(&bad).unwrap_err(), "learner snapshot is corrupt");
    named(c.restore(&short).unwrap_err(), "learner snapshot truncated");
    for version in [2, 3, 5] {
        let mut other = snap.clone();
        other[8] = version;
        named(c.restore(&other).unwrap_err(), "learner snapshot version");
    }
    // Version 2 and 3 policies (before the frame) still load, with their own checksum; a
    // version 1 file (before draw sharing, softmax, NeASh and raw-trace settings) is refused.
    for version in [2, 3] {
        let old = crate::policy_file::legacy::encode(version, &file);
        c.load_policy(&old).unwrap();
        assert_eq!(c.weights(), a.weights());
        let (bad, short) = damaged(&old, 1);
        named(c.load_policy(&bad).unwrap_err(), "legacy policy file");
        named(c.load_policy(&short).unwrap_err(), "legacy policy file");
    }
    let e = named(
        c.load_policy(&crate::policy_file::legacy::encode(1, &file))
            .unwrap_err(),
        "policy file version 1",
    );
    assert!(e.to_string().contains("older"), "{e}");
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
        c.try_step(&nan_obs, &[0.0; 3], N),
        Err(StepError::NonFiniteObs { index: 0, .. })
    ));
    assert!(matches!(
        c.try_step(&xs[0].0, &[0.0, f64::INFINITY, 0.0], N),
        Err(StepError::NonFiniteReward { index: 1, .. })
    ));
    assert!(matches!(
        c.try_step(&[0.0; 3], &[0.0; 3], N),
        Err(StepError::ObsLength { .. })
    ));
    assert_eq!(c.snapshot(), snap, "try_step rejections change nothing");
    assert_eq!(c.step(&xs[1].0, &[f64::NAN; 3], N), &[0.0; 3]);
    assert_eq!(c.step(&xs[1].0, &[0.0; 3], T), &[0.0; 3]);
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
    c.step(&o, &[5.0; 3], N);
    assert_eq!(c.weights()[0], &w0[..], "the first step only selects");
    c.step(&o, &[5.0; 3], N);
    assert_ne!(c.weights()[0], &w0[..]);
    assert_eq!(c.step(&o, &[1.0; 3], T), &[0.0; 3]);
    assert_eq!(c.episode(), 1);
    assert_eq!(c.epsilon(), (-30.0f64 / 2000.0).exp());
    for _ in 0..999 {
        c.step(&o, &[0.0; 3], T);
    }
    assert!((c.epsilon() - (-15.0f64).exp()).abs() < 1e-15);
    let mut n = Controller::new(hq(Scheme::NeASh), 3).unwrap();
    for _ in 0..200 {
        n.step(&o, &[0.0; 3], T);
    }
    assert!((n.beta() - (-29.0f64 * 0.1).exp()).abs() < 1e-15);
}

/// Beta is the probability of taking the source's action: the schemes that share nothing
/// (Ind, CRL, the source alone) report 0 in every episode, CoSh and NeASh its decay.
#[test]
fn beta_is_zero_for_the_schemes_that_share_nothing() {
    let o = [500.0, 10.0, 20.0, 1500.0];
    for scheme in [Scheme::Ind, Scheme::Crl, Scheme::SourceOnly] {
        let mut c = Controller::new(hq(scheme), 3).unwrap();
        assert_eq!(c.beta(), 0.0, "{scheme:?}");
        c.step(&o, &[0.0; 3], T);
        assert_eq!(c.beta(), 0.0, "{scheme:?}");
    }
    for scheme in [Scheme::CoSh, Scheme::NeASh] {
        assert_eq!(Controller::new(hq(scheme), 3).unwrap().beta(), 1.0);
    }
}

/// Synchronized CoSh: one draw for all agents, so the three agents take the source's
/// action together or not at all; independent draws mix them; the authors' sharing shares
/// the transfer draw like synchronized. (Ties off: greedy is (0, -70, -30), never a source
/// action.)
#[test]
fn synchronized_transfer_is_shared() {
    let mut cfg = hq(Scheme::CoSh);
    cfg.exploration = ExplorationParams {
        epsilon0: 0.0,
        beta0: 0.5,
        decay: Decay::Constant,
        random_ties: false,
        ..ExplorationParams::default()
    };
    for a in &mut cfg.agents {
        a.sarsa.initial_q = 0.0;
    }
    let o = [500.0, 10.0, 20.0, 1500.0];
    let src = [120.0, 0.0, 11.25]; // nearest actions to (120, -2, 10); greedy gives (0, -70, -30)
    for draws in [
        DrawSharing::Synchronized,
        DrawSharing::Independent,
        DrawSharing::Authors,
    ] {
        let shared = draws != DrawSharing::Independent;
        cfg.exploration.draws = draws;
        let mut c = Controller::new(cfg.clone(), 8).unwrap();
        let (mut mixed, mut all) = (0, 0);
        for _ in 0..2000 {
            let a = c.step(&o, &[0.0; 3], N).to_vec();
            let k = (0..3).filter(|&m| a[m] == src[m]).count();
            assert!(k == 0 || k == 3 || !shared, "{a:?}");
            mixed += (k == 1 || k == 2) as usize;
            all += (k == 3) as usize;
        }
        if shared {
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

/// The authors' sharing draws each agent's exploration draw on its own: DRL-Ind has no
/// transfer draw, so it runs exactly as with independent draws, and unlike synchronized.
#[test]
fn authors_draws_explore_per_agent() {
    let xs = inputs(9, 1500);
    let with = |draws: DrawSharing| {
        let mut cfg = hq(Scheme::Ind);
        cfg.exploration.draws = draws;
        let mut c = Controller::new(cfg, 5).unwrap();
        run(&mut c, &xs)
    };
    let authors = with(DrawSharing::Authors);
    assert_eq!(authors, with(DrawSharing::Independent));
    assert_ne!(authors, with(DrawSharing::Synchronized));
}

/// One agent, tabular cells {x < 1, x >= 1}, two actions, Q0 = 1, alpha 0.5, gamma 0.9,
/// lambda 0.8, greedy with ties to the lowest index. By hand:
/// - episode 0: s = cell 0, a = 0 (tie); terminal into cell 1 with r = 2:
///   delta = 2 - 1 = 1, e(c0, a0) = 1, w(c0, a0) = 1 + 0.5 = 1.5.
/// - episode 1: s = cell 0, a = 0 (1.5 > 1); truncated into cell 1 with r = 2: a' = 0
///   (tie at cell 1, Q = 1), delta = 2 + 0.9 * 1 - 1.5 = 1.4, w(c0, a0) = 1.5 + 0.7 = 2.2.
///
/// The same steps marked terminal would give delta = 0.5, w = 1.75.
#[test]
fn terminal_and_truncated_updates_by_hand() {
    use crate::actions::ActionSet;
    use crate::features::{Axis, TabularConfig};
    use crate::sarsa::SarsaParams;
    let agent = crate::config::AgentConfig {
        name: "x".into(),
        state: vec![0],
        features: FeatureConfig::Tabular(TabularConfig {
            axes: vec![Axis::new(0.0, 2.0, 2)],
        }),
        actions: ActionSet::new(0.0, 1.0, 2),
        sarsa: SarsaParams {
            alpha: 0.5,
            gamma: 0.9,
            lambda: 0.8,
            trace_min: 1e-9,
            initial_q: 1.0,
            ..SarsaParams::default()
        },
        rho: 25.0,
    };
    let cfg = ControllerConfig {
        scheme: Scheme::Ind,
        obs_len: 1,
        agents: vec![agent],
        exploration: ExplorationParams {
            epsilon0: 0.0,
            decay: Decay::Constant,
            random_ties: false,
            ..ExplorationParams::default()
        },
        source: None,
        crl: None,
    };
    let episode = |last: EpisodeEnd| {
        let mut c = Controller::new(cfg.clone(), 1).unwrap();
        assert_eq!(c.step(&[0.5], &[0.0], N), &[0.0]);
        assert_eq!(c.step(&[1.5], &[2.0], T), &[0.0]);
        assert_eq!(c.weights()[0], &[1.5, 1.0, 1.0, 1.0]);
        assert_eq!(c.step(&[0.5], &[0.0], N), &[0.0]);
        assert_eq!(c.step(&[1.5], &[2.0], last), &[0.0]);
        assert_eq!((c.episode(), c.updates()), (2, 2));
        assert!(c.sys.units[0].learner.traces().is_empty());
        c.weights()[0].to_vec()
    };
    let w = episode(EpisodeEnd::Truncated);
    assert!((w[0] - 2.2).abs() < 1e-15 && w[1..] == [1.0; 3], "{w:?}");
    assert_eq!(episode(T), [1.75, 1.0, 1.0, 1.0]);
    // CRL follows the same protocol: a truncation bootstraps, a terminal state does not.
    let xs = inputs(10, 400);
    let ends = |trunc: bool| {
        let mut c = Controller::new(mountain_car(Scheme::Crl), 3).unwrap();
        for (o, r, d) in &xs {
            c.step(o, &r[..2], EpisodeEnd::from_flags(*d, trunc));
        }
        (c.episode(), c.weights()[0].to_vec())
    };
    let (a, b) = (ends(false), ends(true));
    assert_eq!(a.0, b.0);
    assert_ne!(a.1, b.1);
}

/// With epsilon = 1 the actions depend only on the random stream, so sparse and dense
/// features see the same transitions: after 2000 learning steps the weights agree to within
/// 1e-3 of their largest magnitude (stated tolerance).
#[test]
fn sparse_learning_stays_close_to_dense() {
    let xs = inputs(5, 2000);
    for raw in [false, true] {
        let mut cfg = hq(Scheme::Ind);
        cfg.exploration.decay = Decay::Constant;
        for a in &mut cfg.agents {
            a.sarsa.raw_trace_activations = raw;
        }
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
            eprintln!("sparse vs dense learning (raw traces {raw}): max weight error {err:e}, scale {scale}");
            assert!(
                scale > 0.1 && err < 1e-3 * scale,
                "err {err}, scale {scale}"
            );
        }
    }
}

/// DRL's three learners stay within 1 MiB; CRL's traces take no more than its weights.
#[test]
fn memory_budgets() {
    for (scheme, steps, actions) in [(Scheme::NeASh, 20_000, 48), (Scheme::Crl, 2_000, 4080)] {
        let mut w = crate::bench::Workload::kicking(scheme, 1).unwrap();
        for _ in 0..steps {
            w.step();
        }
        let (weights, traces) = w.controller().memory_bytes();
        assert_eq!(weights, 2145 * actions * 8);
        let budget = if scheme == Scheme::Crl {
            2 * weights
        } else {
            1 << 20
        };
        assert!(
            weights + traces <= budget,
            "{scheme:?} {weights} + {traces} bytes"
        );
    }
}

#[test]
fn crl_and_source_only_act_in_range() {
    let xs = inputs(6, 300);
    let mut c = Controller::new(hq(Scheme::Crl), 2).unwrap();
    let sets = crate::presets::kicking_actions();
    for (o, r, d) in &xs {
        let a = c.step(o, r, end(*d));
        for (v, s) in a.iter().zip(&sets) {
            assert_eq!(*v, s.value(s.nearest(*v)));
        }
    }
    let mut s = Controller::new(hq(Scheme::SourceOnly), 2).unwrap();
    assert!(!s.learning());
    assert_eq!(
        s.step(&[50.0, 10.0, 20.0, 0.0], &[0.0; 3], N),
        &[120.0, -20.0, -18.75]
    );
    // phi 200 is clipped to the learners' box (90) before the source sees it, as the
    // authors' code does: vy = -0.1 * 90 snaps to -10.
    assert_eq!(
        s.step(&[500.0, 10.0, 200.0, 0.0], &[0.0; 3], N),
        &[120.0, -10.0, 11.25]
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
        let a = c.step(&[x, 0.0, 0.0, 0.0], &[0.0], N)[0];
        c.step(&[x, 0.0, 0.0, 0.0], &[-(a - 80.0).abs() / 100.0], T);
    }
    c.set_learning(false);
    for x0 in [0.0, 40.0, 120.0] {
        assert_eq!(c.step(&[x0, 0.0, 0.0, 0.0], &[0.0], N), &[80.0]);
    }
}
