//! The learner against the authors' own SARSA(lambda) update (`reference/authors-2d/learner`,
//! their code's output on 200 given transitions, fed twice as two episodes): with dense
//! features, raw-activation traces and the per-episode step factor, every update and every Q
//! at the 50 probes equal theirs to 1e-9 of the largest |Q|.

use drl::features::{ActiveSet, FeatureConfig, FeatureMap, Features, Support};
use drl::presets::{kicking_actions, kicking_features};
use drl::sarsa::{Learner, SarsaParams};
use drl::trace::TraceKind;

use crate::reference_data::{table, Table};

/// The kicking grid, dense or with the default sparse support.
fn features(dense: bool) -> Features {
    let FeatureConfig::Rbf(mut c) = kicking_features() else {
        unreachable!("kicking uses RBF features")
    };
    if dense {
        c.support = Support::Dense;
    }
    FeatureConfig::Rbf(c).build()
}

/// The three agents' learners (vx, vy, vtheta).
fn learners(f: &Features, ramp: bool, dense: bool) -> Vec<Learner> {
    let params = SarsaParams {
        alpha: 0.2,
        gamma: 0.99,
        lambda: 0.9,
        trace: TraceKind::Accumulating,
        // Dense: keep every trace entry (their code keeps all); sparse: the default cutoff.
        trace_min: if dense { f64::MIN_POSITIVE } else { 1e-3 },
        initial_q: 0.0,
        raw_trace_activations: true,
        step_ramp: ramp,
    };
    kicking_actions()
        .iter()
        .map(|a| Learner::new(params, f.n_features(), a.count))
        .collect()
}

/// Their observation (already clipped) as our active set.
fn state(f: &Features, t: &Table, row: usize) -> ActiveSet {
    let x = [t.get(row, "rho"), t.get(row, "gamma"), t.get(row, "phi")];
    let mut s = ActiveSet::default();
    f.active(&x, &mut s);
    s
}

/// Their 1-based action index of agent `m` at `row`, 0-based.
fn action(t: &Table, row: usize, m: usize) -> usize {
    t.get(row, ["ax", "ay", "aw"][m]) as usize - 1
}

/// One update of theirs, as logged in `updates-with-ramp.csv`.
struct Logged {
    factor: [f64; 3],
    td: [f64; 3],
    q_before_vx: f64,
    q_after_vx: f64,
    sum_features: f64,
}

/// Runs their two episodes of the 200 transitions; returns our log and the learners.
fn run(ramp: bool, dense: bool) -> (Vec<Logged>, Vec<Learner>, Features) {
    let f = features(dense);
    let t = table("learner/transitions.csv");
    let mut ls = learners(&f, ramp, dense);
    let mut log = Vec::new();
    for _episode in 0..2 {
        ls.iter_mut().for_each(Learner::begin_episode);
        for row in 1..t.len() {
            let (s, s1) = (state(&f, &t, row - 1), state(&f, &t, row));
            let r = t.get(row, "r");
            let mut entry = Logged {
                factor: [0.0; 3],
                td: [0.0; 3],
                q_before_vx: ls[0].q(&s, action(&t, row - 1, 0)),
                q_after_vx: 0.0,
                sum_features: s.norm,
            };
            for (m, l) in ls.iter_mut().enumerate() {
                let (a, a1) = (action(&t, row - 1, m), action(&t, row, m));
                entry.factor[m] = l.step_factor();
                let next = l.q(&s1, a1);
                entry.td[m] = l.update(&s, a, r, Some(next));
            }
            entry.q_after_vx = ls[0].q(&s, action(&t, row - 1, 0));
            log.push(entry);
        }
    }
    (log, ls, f)
}

/// Largest |Q(probe, agent, action) - theirs| over the probes, and their largest |Q|.
fn probe_error(ls: &[Learner], f: &Features, q_file: &str) -> (f64, f64) {
    let probes = table("learner/probes.csv");
    let theirs = table(q_file);
    let (mut worst, mut top) = (0.0f64, 0.0f64);
    for row in 0..theirs.len() {
        let (p, m, a) = (
            theirs.get(row, "probe") as usize,
            theirs.get(row, "agent") as usize,
            theirs.get(row, "action") as usize,
        );
        let ours = ls[m].q(&state(f, &probes, p), a);
        let q = theirs.get(row, "q");
        worst = worst.max((ours - q).abs());
        top = top.max(q.abs());
    }
    assert_eq!(
        theirs.len(),
        50 * (16 + 15 + 17),
        "every probe, agent and action"
    );
    (worst, top)
}

#[test]
fn every_update_equals_theirs_with_the_step_factor() {
    let (log, _, _) = run(true, true);
    let theirs = table("learner/updates-with-ramp.csv");
    assert_eq!(log.len(), theirs.len());
    let top = (0..theirs.len())
        .map(|r| theirs.get(r, "q_after_vx").abs())
        .fold(0.0, f64::max);
    for (row, ours) in log.iter().enumerate() {
        let name = ["vx", "vy", "vth"];
        for (m, agent) in name.iter().enumerate() {
            let ca = theirs.get(row, &format!("ca_{agent}"));
            assert!((ours.factor[m] - ca).abs() < 1e-15, "row {row}: factor {m}");
            let td = theirs.get(row, &format!("td_{agent}"));
            assert!((ours.td[m] - td).abs() <= 1e-9 * top, "row {row}: td {m}");
        }
        for (ours, col) in [
            (ours.q_before_vx, "q_before_vx"),
            (ours.q_after_vx, "q_after_vx"),
        ] {
            let q = theirs.get(row, col);
            assert!(
                (ours - q).abs() <= 1e-9 * top,
                "row {row}: {col} {ours} {q}"
            );
        }
        let sum = theirs.get(row, "sum_features");
        assert!(
            (ours.sum_features - sum).abs() < 1e-12,
            "row {row}: features"
        );
    }
}

#[test]
fn q_at_every_probe_equals_theirs_with_and_without_the_step_factor() {
    for (ramp, file) in [
        (true, "learner/q-with-ramp.csv"),
        (false, "learner/q-without-ramp.csv"),
    ] {
        let (_, ls, f) = run(ramp, true);
        let (worst, top) = probe_error(&ls, &f, file);
        assert!(worst <= 1e-9 * top, "{file}: {worst:e} against |Q| {top}");
    }
}

/// The shipped learner (sparse cores within 3 spacings, traces below 1e-3 dropped) against
/// their dense update: within 1 % of the largest |Q| (measured: about 0.1 %).
#[test]
fn sparse_cores_and_the_trace_cutoff_stay_within_one_percent() {
    let (_, ls, f) = run(true, false);
    let (worst, top) = probe_error(&ls, &f, "learner/q-with-ramp.csv");
    eprintln!("sparse: worst |Q - theirs| {worst:e} of |Q| {top}");
    assert!(worst <= 1e-2 * top, "{worst:e} against |Q| {top}");
}
