//! The SARSA(lambda) learner of one agent: a linear Q over features, with sparse traces.
//!
//! Weights are feature-major: row `j` holds the `n_actions` weights of feature `j`, so Q for
//! every action is `sum_j phi_j * row_j` over the active features (one axpy per feature).
//!
//! One update, for the transition `(s, a, r, s', a')` ([`Learner::update`]):
//!
//! ```text
//! delta = r + gamma * Q(s', a') - Q(s, a)     (no gamma term when s' is terminal)
//! e(j, a) <- e(j, a) + phi_j(s)               (accumulating; replacing sets it to phi_j(s))
//! w <- w + alpha * delta * e
//! e <- gamma * lambda * e                     (entries below trace_min dropped)
//! ```
//!
//! `phi_j(s)` in the trace is the feature the Q sum uses (the normalised gradient), or with
//! [`SarsaParams::raw_trace_activations`] the raw RBF activation `phi_j * norm` before the
//! normalisation, as the authors' code does: Q stays the normalised sum, and an update moves
//! it by `alpha delta sum_j phi_j raw_j`, about 1.8 to 2 times the normalised step on the
//! kicking grid (the raw activations of a state sum to about 1.8-2 there).
//!
//! With [`SarsaParams::step_ramp`] the step is also scaled by a factor `c` that starts each
//! episode at `1 / n_actions` and after every period becomes `(c + 1) / 2` (1/16, 0.53,
//! 0.77, ... on the vx agent; above 0.999 from the 11th period), on periods without an
//! update too ([`Learner::hold`]): the authors' code does so (reference data,
//! `updates-with-ramp.csv`).
//!
//! `Q(s, a)` and `Q(s', a')` both use the weights before the update. The step is a pure
//! function of the weights, traces and inputs; a non-finite `delta` leaves the weights
//! untouched (the controller rejects non-finite inputs before they get here).

use serde::{Deserialize, Serialize};
use shortest::Shortest;

use crate::features::ActiveSet;
use crate::trace::{Marks, TraceKind, Traces, Visit};

/// SARSA(lambda) hyperparameters of one learner.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SarsaParams {
    /// Learning rate alpha in (0, 1] (paper: 0.2).
    pub alpha: f64,
    /// Discount factor gamma in [0, 1] (paper: 0.99).
    pub gamma: f64,
    /// Trace decay lambda in [0, 1] (paper: 0.9 soccer, 0.95 mountain car).
    pub lambda: f64,
    /// Accumulating (default) or replacing traces.
    pub trace: TraceKind,
    /// Traces whose magnitude falls below this are dropped (default 1e-3, > 0).
    pub trace_min: f64,
    /// Initial weight of every feature and action. With normalised features this is the
    /// initial Q exactly (paper: 0 Ind, 3 NeASh, -3/gamma CoSh).
    pub initial_q: f64,
    /// Traces accumulate the raw (unnormalised) activations while Q is the normalised sum
    /// (the authors' effective step size); default false: the normalised gradient. Equal
    /// to the default for unnormalised and tabular features (`norm` = 1).
    pub raw_trace_activations: bool,
    /// Scale each episode's k-th update by the factor that starts at `1 / n_actions` and
    /// halves its distance to 1 every period (the authors' code); default false: 1.
    pub step_ramp: bool,
}

impl Default for SarsaParams {
    fn default() -> Self {
        Self {
            alpha: 0.2,
            gamma: 0.99,
            lambda: 0.9,
            trace: TraceKind::Accumulating,
            trace_min: 1e-3,
            initial_q: 0.0,
            raw_trace_activations: false,
            step_ramp: false,
        }
    }
}

impl SarsaParams {
    /// Checks the ranges; `Err` names the parameter.
    pub fn validate(&self) -> Result<(), String> {
        let checks = [
            ("alpha", self.alpha, self.alpha > 0.0 && self.alpha <= 1.0),
            ("gamma", self.gamma, (0.0..=1.0).contains(&self.gamma)),
            ("lambda", self.lambda, (0.0..=1.0).contains(&self.lambda)),
            (
                "trace_min",
                self.trace_min,
                self.trace_min > 0.0 && self.trace_min.is_finite(),
            ),
            ("initial_q", self.initial_q, self.initial_q.is_finite()),
        ];
        match checks.iter().find(|c| !c.2) {
            Some((name, v, _)) => Err(format!("{name} out of range: {}", Shortest(*v))),
            None => Ok(()),
        }
    }
}

/// One SARSA(lambda) learner: weights (the policy) and traces (run state).
#[derive(Clone, Debug, PartialEq)]
pub struct Learner {
    params: SarsaParams,
    n_features: usize,
    n_actions: usize,
    weights: Vec<f64>,
    traces: Traces,
    /// The step factor of [`SarsaParams::step_ramp`] (1 when off): run state, like the traces.
    factor: f64,
}

impl Learner {
    /// A learner with every weight at `params.initial_q`.
    pub fn new(params: SarsaParams, n_features: usize, n_actions: usize) -> Self {
        Self {
            params,
            n_features,
            n_actions,
            weights: written(params.initial_q, n_features * n_actions),
            traces: Traces::new(n_features, n_actions),
            factor: first_factor(&params, n_actions),
        }
    }

    /// Hyperparameters.
    pub fn params(&self) -> &SarsaParams {
        &self.params
    }

    /// Number of features.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The weights, feature-major (`n_features * n_actions`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Replaces the weights; `false` (and nothing changed) on a length mismatch.
    pub fn set_weights(&mut self, w: &[f64]) -> bool {
        if w.len() != self.weights.len() {
            return false;
        }
        self.weights.copy_from_slice(w);
        true
    }

    /// The eligibility traces.
    pub fn traces(&self) -> &Traces {
        &self.traces
    }

    /// Replaces the traces (snapshot restore).
    pub fn set_traces(&mut self, t: Traces) {
        self.traces = t;
    }

    /// Drops every trace (an interrupted episode: no update bridges the gap).
    pub fn clear_traces(&mut self) {
        self.traces.clear();
    }

    /// A new episode: no traces, and the step factor back at its first value.
    pub fn begin_episode(&mut self) {
        self.traces.clear();
        self.factor = first_factor(&self.params, self.n_actions);
    }

    /// The step factor the next update uses.
    pub fn step_factor(&self) -> f64 {
        self.factor
    }

    /// Sets the step factor (snapshot restore); `false` (nothing changed) unless in (0, 1].
    pub fn set_step_factor(&mut self, f: f64) -> bool {
        let ok = f > 0.0 && f <= 1.0;
        if ok {
            self.factor = f;
        }
        ok
    }

    /// A period without an update (the authors' roll-out): only the step factor moves on.
    pub fn hold(&mut self) {
        self.advance_factor();
    }

    fn advance_factor(&mut self) {
        if self.params.step_ramp {
            self.factor = (self.factor + 1.0) / 2.0;
        }
    }

    /// `q[a] = sum_j phi_j w[j, a]` for every action (`q.len() == n_actions`; a longer `q`
    /// keeps its tail, a shorter one gets the first actions).
    ///
    /// The features are taken four at a time, `q += (p0 r0 + p1 r1) + (p2 r2 + p3 r3)`,
    /// the rest one at a time, `q += p r`: four weight rows stream through each pass over
    /// `q`. [`q`](Self::q) adds in the same order, so `q(s, a) == q_all(s)[a]` bit for bit.
    /// The actions go in blocks of [`Q_BLOCK`] so that a block of `q` stays in the L1 cache
    /// over all the passes (CRL's 4080 values do not), and the first pass writes
    /// `0 + (...)` instead of a separate zero fill; each value's sum is the same.
    pub fn q_all(&self, s: &ActiveSet, q: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.n_actions >= AVX2_ACTIONS && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            return unsafe { self.q_all_avx2(s, q) };
        }
        self.q_all_impl(s, q)
    }

    /// [`q_all`](Self::q_all) compiled for AVX2: four lanes instead of SSE2's two. The
    /// same adds and multiplies in the same order per value (Rust never fuses a multiply
    /// and an add), so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn q_all_avx2(&self, s: &ActiveSet, q: &mut [f64]) {
        self.q_all_impl(s, q)
    }

    #[inline(always)]
    fn q_all_impl(&self, s: &ActiveSet, q: &mut [f64]) {
        let n = self.n_actions.min(q.len());
        let (idx4, phi4) = (s.idx.chunks_exact(4), s.phi.chunks_exact(4));
        let (idx1, phi1) = (idx4.remainder(), phi4.remainder());
        for (b, qb) in q[..n].chunks_mut(Q_BLOCK).enumerate() {
            let lo = b * Q_BLOCK;
            let m = qb.len();
            let row = |j: u32| &self.weights[j as usize * self.n_actions + lo..][..m];
            let mut first = true;
            for (j, p) in idx4.clone().zip(phi4.clone()) {
                let rows = [row(j[0]), row(j[1]), row(j[2]), row(j[3])];
                // Lanes of four with the rows zipped in: no bounds checks, one vector each;
                // then the last `m % 4` actions one by one.
                let (q4, qt) = qb.as_chunks_mut::<4>();
                let [a, b, c, d] = rows.map(|r| r.as_chunks::<4>());
                let lanes = q4.iter_mut().zip(a.0).zip(b.0).zip(c.0).zip(d.0);
                for ((((v, a), b), c), d) in lanes {
                    for l in 0..4 {
                        let g = (p[0] * a[l] + p[1] * b[l]) + (p[2] * c[l] + p[3] * d[l]);
                        v[l] = if first { 0.0 + g } else { v[l] + g };
                    }
                }
                let tails = qt.iter_mut().zip(a.1).zip(b.1).zip(c.1).zip(d.1);
                for ((((v, a), b), c), d) in tails {
                    let g = (p[0] * a + p[1] * b) + (p[2] * c + p[3] * d);
                    *v = if first { 0.0 + g } else { *v + g };
                }
                first = false;
            }
            if first {
                qb.fill(0.0);
            }
            for (&j, &p) in idx1.iter().zip(phi1) {
                axpy(qb, p, row(j));
            }
        }
    }

    /// `Q(s, a)`, summed in the order of [`q_all`](Self::q_all).
    pub fn q(&self, s: &ActiveSet, a: usize) -> f64 {
        let w = |j: u32| self.weights[j as usize * self.n_actions + a];
        let (idx4, phi4) = (s.idx.chunks_exact(4), s.phi.chunks_exact(4));
        let (idx1, phi1) = (idx4.remainder(), phi4.remainder());
        let mut q = 0.0;
        for (j, p) in idx4.zip(phi4) {
            q += (p[0] * w(j[0]) + p[1] * w(j[1])) + (p[2] * w(j[2]) + p[3] * w(j[3]));
        }
        for (&j, &p) in idx1.iter().zip(phi1) {
            q += p * w(j);
        }
        q
    }

    /// One SARSA(lambda) update for `(s, a, r)` with `next_q = Some(Q(s', a'))`, or `None`
    /// for a terminal `s'`. Returns the TD error; a non-finite one changes nothing but the
    /// trace decay.
    pub fn update(&mut self, s: &ActiveSet, a: usize, r: f64, next_q: Option<f64>) -> f64 {
        self.update_sharing(None, s, a, r, next_q)
    }

    /// [`update`](Self::update) reusing `marks`, the marks another learner's update of the
    /// same `s` left ([`Traces::marks`]), when they were made with this learner's trace scale
    /// and `trace_min` (else it marks `s` itself). The caller vouches that they are of `s`.
    pub(crate) fn update_sharing(
        &mut self,
        marks: Option<&Marks>,
        s: &ActiveSet,
        a: usize,
        r: f64,
        next_q: Option<f64>,
    ) -> f64 {
        let p = self.params;
        let delta = r + next_q.map_or(0.0, |q| p.gamma * q) - self.q(s, a);
        let scale = if p.raw_trace_activations { s.norm } else { 1.0 };
        let step = if delta.is_finite() {
            self.factor * p.alpha * delta
        } else {
            0.0
        };
        let decay = p.gamma * p.lambda;
        match marks.filter(|m| m.fit(scale, p.trace_min)) {
            Some(m) => {
                self.traces
                    .step_marked(m, a as u32, p.trace, &mut self.weights, step, decay)
            }
            None => {
                let visit = Visit {
                    idx: &s.idx,
                    phi: &s.phi,
                    scale,
                    action: a as u32,
                    kind: p.trace,
                };
                self.traces
                    .step(visit, &mut self.weights, step, decay, p.trace_min)
            }
        }
        self.advance_factor();
        delta
    }

    /// Bytes held by the weights and by the traces.
    pub fn memory_bytes(&self) -> (usize, usize) {
        (self.weights.capacity() * 8, self.traces.memory_bytes())
    }
}

/// Actions per block of [`Learner::q_all`]: 512 values are 4 kB of the L1 cache.
pub const Q_BLOCK: usize = 512;

/// The step factor at an episode's start: `1 / n_actions` under the ramp, else 1.
fn first_factor(p: &SarsaParams, n_actions: usize) -> f64 {
    if p.step_ramp {
        1.0 / n_actions.max(1) as f64
    } else {
        1.0
    }
}

/// `n` copies of `v`, every page written now. `vec![0.0; n]` would map untouched zero
/// pages, and a learner would then take a page fault on the first read and another on the
/// first write of each 4 kB of weights during its first episodes (CRL's 70 MB: about 17,000
/// read faults and 17,000 write faults, most of its early steps' time); one pass now costs
/// less.
fn written(v: f64, n: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(n);
    w.resize(n, v);
    w
}

/// Learners with at least this many actions take the AVX2 [`Learner::q_all`]: CRL's 4080,
/// and DRL's 15 to 17 since the lanes go in fours (half the vector instructions of SSE2).
const AVX2_ACTIONS: usize = 8;

/// `y += a x` over `min(y.len(), x.len())` entries, four lanes at a time (vectorised).
#[inline(always)]
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    let n = y.len().min(x.len());
    let (y, x) = (&mut y[..n], &x[..n]);
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (y4, x4) in (&mut yc).zip(&mut xc) {
        for (v, &w) in y4.iter_mut().zip(x4) {
            *v += a * w;
        }
    }
    for (v, &w) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *v += a * w;
    }
}

pub use crate::scan::argmax;

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn one_hot(j: u32) -> ActiveSet {
        let mut s = ActiveSet::default();
        s.set(&[j], &[1.0], 1.0);
        s
    }

    fn params(trace: TraceKind) -> SarsaParams {
        SarsaParams {
            alpha: 0.5,
            gamma: 0.9,
            lambda: 0.8,
            trace,
            trace_min: 1e-9,
            initial_q: 0.0,
            raw_trace_activations: false,
            step_ramp: false,
        }
    }

    /// A 3-state chain s0 -> s1 -> s2 (terminal), one action, r = 0, 0, then 1.
    /// Hand computation with alpha 0.5, gamma 0.9, lambda 0.8 (gamma lambda = 0.72):
    /// step 1: delta = 0 -> no change; e(s0) = 0.72.
    /// step 2 (s1 -> terminal, r = 1): delta = 1; e(s1) = 1, e(s0) = 0.72;
    ///   w(s1) = 0.5, w(s0) = 0.5 * 0.72 = 0.36.
    #[test]
    fn chain_update_by_hand() {
        for kind in [TraceKind::Accumulating, TraceKind::Replacing] {
            let mut l = Learner::new(params(kind), 3, 1);
            let (s0, s1) = (one_hot(0), one_hot(1));
            assert_eq!(l.update(&s0, 0, 0.0, Some(l.q(&s1, 0))), 0.0);
            assert!((l.traces().triples().next().unwrap().2 - 0.72).abs() < 1e-15);
            let d = l.update(&s1, 0, 1.0, None);
            assert_eq!(d, 1.0);
            let w = l.weights();
            assert!(
                (w[0] - 0.36).abs() < 1e-15 && w[1] == 0.5 && w[2] == 0.0,
                "{w:?}"
            );
        }
    }

    /// Revisiting a state: s0 -> s0 (r = 1) -> terminal (r = 0), w0 = 0 initially.
    /// step 1: delta = 1 + 0.9 * 0 - 0 = 1; e = 1; w = 0.5; e = 0.72.
    /// step 2 (terminal, r = 0): delta = 0 - 0.5 = -0.5;
    ///   accumulating e = 1.72, w = 0.5 - 0.25 * 1.72 = 0.07;
    ///   replacing    e = 1,    w = 0.5 - 0.25       = 0.25.
    #[test]
    fn revisit_distinguishes_trace_kinds() {
        for (kind, want) in [
            (TraceKind::Accumulating, 0.07),
            (TraceKind::Replacing, 0.25),
        ] {
            let mut l = Learner::new(params(kind), 1, 1);
            let s = one_hot(0);
            let d1 = l.update(&s, 0, 1.0, Some(l.q(&s, 0)));
            assert_eq!(d1, 1.0);
            assert_eq!(l.weights()[0], 0.5);
            let d2 = l.update(&s, 0, 0.0, None);
            assert_eq!(d2, -0.5);
            assert!(
                (l.weights()[0] - want).abs() < 1e-15,
                "{kind:?}: {}",
                l.weights()[0]
            );
        }
    }

    /// Raw trace activations: phi = [0.25, 0.75] normalised from raw [0.5, 1.5] (norm 2),
    /// alpha 0.5, r = 1 terminal from Q = 0, so delta = 1. Normalised gradient:
    /// w = 0.5 [0.25, 0.75], Q = 0.5 (0.0625 + 0.5625) = 0.3125. Raw: w = 0.5 [0.5, 1.5],
    /// Q = 0.625: the step is `norm` times larger.
    #[test]
    fn raw_trace_activations_scale_the_step_by_norm() {
        let mut s = ActiveSet::default();
        s.set(&[0, 1], &[0.25, 0.75], 2.0);
        for (raw, w, q) in [(false, [0.125, 0.375], 0.3125), (true, [0.25, 0.75], 0.625)] {
            let p = SarsaParams {
                alpha: 0.5,
                raw_trace_activations: raw,
                ..SarsaParams::default()
            };
            let mut l = Learner::new(p, 2, 1);
            assert_eq!(l.update(&s, 0, 1.0, None), 1.0);
            assert_eq!(l.weights(), &w[..], "raw {raw}");
            assert_eq!(l.q(&s, 0), q);
        }
    }

    #[test]
    fn q_all_is_sum_of_rows() {
        let mut l = Learner::new(SarsaParams::default(), 3, 2);
        assert!(l.set_weights(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        let mut s = ActiveSet::default();
        s.set(&[0, 2], &[0.25, 0.75], 1.0);
        let mut q = [0.0; 2];
        l.q_all(&s, &mut q);
        assert_eq!(q, [0.25 + 3.75, 0.5 + 4.5]);
        assert_eq!(l.q(&s, 1), q[1]);
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
        assert!(!l.set_weights(&[0.0]));
    }

    /// Seven features (one block of four and three single rows) over 5 actions (one lane
    /// block and a remainder): q_all is the sum of the scaled rows (small integers and
    /// halves, so exact), and q agrees with it bit for bit on random values.
    #[test]
    fn q_all_blocks_and_remainders() {
        let (nf, na) = (9, 5);
        let mut l = Learner::new(SarsaParams::default(), nf, na);
        let w: Vec<f64> = (0..nf * na).map(|i| (i % 7) as f64 - 3.0).collect();
        assert!(l.set_weights(&w));
        let idx = [8u32, 0, 3, 5, 1, 7, 2];
        let phi = [0.5, 1.0, 2.0, 0.25, 1.5, 3.0, 0.75];
        let mut s = ActiveSet::default();
        s.set(&idx, &phi, 1.0);
        let mut q = [0.0; 5];
        l.q_all(&s, &mut q);
        for (a, &qa) in q.iter().enumerate() {
            let want: f64 = idx
                .iter()
                .zip(&phi)
                .map(|(&j, &p)| p * w[j as usize * na + a])
                .sum();
            assert_eq!(qa, want, "action {a}");
            assert_eq!(l.q(&s, a), qa);
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let w: Vec<f64> = (0..nf * na).map(|_| rng.gen_range(-1.0..1.0)).collect();
        assert!(l.set_weights(&w));
        let phi: Vec<f64> = (0..7).map(|_| rng.gen_range(0.0..1.0)).collect();
        s.set(&idx, &phi, 1.0);
        l.q_all(&s, &mut q);
        for (a, &qa) in q.iter().enumerate() {
            assert_eq!(l.q(&s, a).to_bits(), qa.to_bits(), "action {a}");
        }
    }

    #[test]
    fn nan_reward_leaves_weights() {
        let mut l = Learner::new(SarsaParams::default(), 2, 2);
        let s = one_hot(1);
        let before = l.weights().to_vec();
        let d = l.update(&s, 1, f64::NAN, None);
        assert!(d.is_nan());
        assert_eq!(l.weights(), &before[..]);
    }

    /// Learning sanity: a 5-state corridor, actions left/right, -1 per step, terminal at the
    /// right end. Greedy SARSA(lambda) with optimistic initial Q 0 learns "right" everywhere.
    #[test]
    fn learns_corridor() {
        let mut l = Learner::new(
            SarsaParams {
                initial_q: 0.0,
                ..SarsaParams::default()
            },
            5,
            2,
        );
        let mut q = [0.0; 2];
        for _ in 0..50 {
            let mut s = 0usize;
            l.q_all(&one_hot(s as u32), &mut q);
            let mut a = argmax(&q);
            for _ in 0..200 {
                let s2 = if a == 1 { s + 1 } else { s.saturating_sub(1) };
                if s2 == 4 {
                    l.update(&one_hot(s as u32), a, -1.0, None);
                    break;
                }
                l.q_all(&one_hot(s2 as u32), &mut q);
                let a2 = argmax(&q);
                l.update(&one_hot(s as u32), a, -1.0, Some(q[a2]));
                s = s2;
                a = a2;
            }
            l.clear_traces();
        }
        for s in 0..4 {
            l.q_all(&one_hot(s), &mut q);
            assert_eq!(argmax(&q), 1, "state {s}: {q:?}");
        }
    }
}
