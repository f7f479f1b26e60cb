//! Action selection: epsilon-greedy or softmax, CoSh and NeASh (Algorithm 2), greedy ties,
//! and the random draws.
//!
//! Per step the controller takes one [`Draws`] shared by all agents (synchronized), one per
//! agent (independent), or the transfer part shared and the exploration part per agent (the
//! authors'), in agent order ([`crate::DrawSharing`]). Each scheme draws only what it uses,
//! the transfer draws first: CoSh `u_t`; NeASh `u_t`, `xi_t`, then `xi_e` (nearby greedy);
//! then `u_e` for the exploration rule (Ind, Crl, CoSh, and NeASh when it falls back to the
//! rule). Draws made inside a selection come from the agent's turn, in this order: the
//! random action index when epsilon-greedy explores, or the pick among tied greedy actions
//! (only when there is a tie and random ties are on).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::actions::ActionSet;
use crate::config::{ExplorationRule, NeashExploit, NeashSpread, Scheme};
use crate::scan::{argmax, nth_tie, top_ties};

/// The random numbers of one selection.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Draws {
    /// Uniform in [0, 1): transfer when `u_t < beta`.
    pub u_t: f64,
    /// Uniform in [0, 1): epsilon-greedy explores when `u_e < epsilon`; softmax samples its
    /// action by inverting the cumulative distribution at `u_e`.
    pub u_e: f64,
    /// Standard normal for the shared nearby source action.
    pub xi_t: f64,
    /// Standard normal for the nearby greedy action.
    pub xi_e: f64,
}

/// True when `scheme` without transfer uses the exploration rule (and so `u_e`).
fn uses_rule(scheme: Scheme, exploit: NeashExploit) -> bool {
    match scheme {
        Scheme::Ind | Scheme::Crl | Scheme::CoSh => true,
        Scheme::NeASh => exploit == NeashExploit::Exploration,
        Scheme::SourceOnly => false,
    }
}

impl Draws {
    /// Draws the transfer part that `scheme` uses (see the module doc).
    pub fn draw_transfer(&mut self, scheme: Scheme, exploit: NeashExploit, rng: &mut ChaCha8Rng) {
        match scheme {
            Scheme::CoSh => self.u_t = rng.gen(),
            Scheme::NeASh => {
                self.u_t = rng.gen();
                self.xi_t = rng.sample(StandardNormal);
                if exploit == NeashExploit::Nearby {
                    self.xi_e = rng.sample(StandardNormal);
                }
            }
            Scheme::Ind | Scheme::Crl | Scheme::SourceOnly => {}
        }
    }

    /// Draws `u_e` when `scheme` uses the exploration rule.
    pub fn draw_explore(&mut self, scheme: Scheme, exploit: NeashExploit, rng: &mut ChaCha8Rng) {
        if uses_rule(scheme, exploit) {
            self.u_e = rng.gen();
        }
    }

    /// Both parts, transfer first; the rest stays 0.
    pub fn sample(scheme: Scheme, exploit: NeashExploit, rng: &mut ChaCha8Rng) -> Self {
        let mut d = Draws::default();
        d.draw_transfer(scheme, exploit, rng);
        d.draw_explore(scheme, exploit, rng);
        d
    }
}

/// What one agent's selection needs to know.
#[derive(Clone, Copy, Debug)]
pub struct Selection {
    /// Scheme in force.
    pub scheme: Scheme,
    /// Exploration rule when nothing is transferred.
    pub rule: ExplorationRule,
    /// Current epsilon (epsilon-greedy).
    pub epsilon: f64,
    /// Current softmax temperature, in units of Q (softmax; <= 0 acts greedily).
    pub tau: f64,
    /// Current beta.
    pub beta: f64,
    /// Greedy ties drawn uniformly among the tied actions (else the lowest index).
    pub random_ties: bool,
    /// NeASh without transfer: nearby greedy or the exploration rule.
    pub neash_exploit: NeashExploit,
    /// How `rho` sets NeASh's spread.
    pub neash_spread: NeashSpread,
    /// The agent's NeASh scale factor.
    pub rho: f64,
    /// The source's (unclipped) action for this agent; unused by Ind and Crl.
    pub source: f64,
}

/// An action index, and whether the Q values were evaluated into the scratch on the way
/// (then `q[action]` is `Q(s, action)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Choice {
    /// The action index.
    pub action: usize,
    /// `q` holds Q of every action.
    pub evaluated: bool,
}

/// Index of the largest value; ties drawn uniformly from `rng` when `random_ties` (one draw,
/// only when there is a tie), else the lowest index.
pub fn greedy(q: &[f64], random_ties: bool, rng: &mut ChaCha8Rng) -> usize {
    let (best, ties) = top_ties(q);
    if !random_ties || ties == 1 {
        return best;
    }
    nth_tie(q, best, rng.gen_range(0..ties))
}

/// Softmax over `q` at temperature `tau`: the action where the cumulative distribution of
/// `exp((q - max q) / tau)` first exceeds `u` (uniform in [0, 1)). A `tau` that is not > 0
/// (or so small that only the maxima keep weight) leaves the maxima alone.
pub fn softmax(q: &[f64], tau: f64, u: f64, random_ties: bool, rng: &mut ChaCha8Rng) -> usize {
    if tau.is_nan() || tau <= 0.0 {
        return greedy(q, random_ties, rng);
    }
    let top = q[argmax(q)];
    let w = |v: f64| ((v - top) / tau).exp();
    let total: f64 = q.iter().map(|&v| w(v)).sum();
    let target = u * total;
    let (mut sum, mut last) = (0.0, 0);
    for (i, &v) in q.iter().enumerate() {
        let p = w(v);
        if p > 0.0 {
            sum += p;
            last = i;
            if sum > target {
                return i;
            }
        }
    }
    last
}

/// The exploration rule over `n` actions: `fill` writes Q of every action into `q` (called
/// only when needed).
pub fn explore(
    sel: &Selection,
    u_e: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
    q: &mut [f64],
    fill: impl FnOnce(&mut [f64]),
) -> Choice {
    match sel.rule {
        ExplorationRule::EpsilonGreedy if u_e < sel.epsilon => Choice {
            action: rng.gen_range(0..n),
            evaluated: false,
        },
        ExplorationRule::EpsilonGreedy => {
            fill(q);
            Choice {
                action: greedy(&q[..n], sel.random_ties, rng),
                evaluated: true,
            }
        }
        ExplorationRule::Softmax => {
            fill(q);
            Choice {
                action: softmax(&q[..n], sel.tau, u_e, sel.random_ties, rng),
                evaluated: true,
            }
        }
    }
}

/// One agent's action index under `sel.scheme` (`fill` as in [`explore`]).
pub fn select(
    sel: &Selection,
    d: &Draws,
    set: &ActionSet,
    rng: &mut ChaCha8Rng,
    q: &mut [f64],
    fill: impl FnOnce(&mut [f64]),
) -> Choice {
    let shared = |a: usize| Choice {
        action: a,
        evaluated: false,
    };
    match sel.scheme {
        Scheme::Ind | Scheme::Crl => explore(sel, d.u_e, set.count, rng, q, fill),
        Scheme::CoSh if d.u_t < sel.beta => shared(set.nearest(set.clip(sel.source))),
        Scheme::CoSh => explore(sel, d.u_e, set.count, rng, q, fill),
        Scheme::NeASh => {
            let s = match sel.neash_spread {
                NeashSpread::RangeOverRho => set.range() / sel.rho,
                NeashSpread::Rho => sel.rho,
            };
            if d.u_t < sel.beta {
                let mu = set.clip(sel.source);
                shared(set.nearest(set.clip(mu + d.xi_t * s * (1.0 - sel.beta))))
            } else if sel.neash_exploit == NeashExploit::Exploration {
                explore(sel, d.u_e, set.count, rng, q, fill)
            } else {
                fill(q);
                let mu = set.value(greedy(&q[..set.count], sel.random_ties, rng));
                Choice {
                    action: set.nearest(set.clip(mu + d.xi_e * s * sel.beta)),
                    evaluated: true,
                }
            }
        }
        Scheme::SourceOnly => shared(set.nearest(set.clip(sel.source))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    const N: usize = 20_000;

    fn sel(scheme: Scheme, beta: f64) -> Selection {
        Selection {
            scheme,
            rule: ExplorationRule::EpsilonGreedy,
            epsilon: 0.0,
            tau: 1.0,
            beta,
            random_ties: true,
            neash_exploit: NeashExploit::Nearby,
            neash_spread: NeashSpread::RangeOverRho,
            rho: 10.0,
            source: 37.0,
        }
    }

    /// A Q fill whose single maximum is action `at`.
    fn peak(at: usize) -> impl FnOnce(&mut [f64]) {
        move |q: &mut [f64]| {
            for (i, v) in q.iter_mut().enumerate() {
                *v = -(i as f64 - at as f64).abs();
            }
        }
    }

    const EX: NeashExploit = NeashExploit::Nearby;

    /// |k - n p| <= 4 sqrt(n p (1 - p)): a 4-sigma binomial bound.
    fn binomial_ok(k: usize, n: usize, p: f64) -> bool {
        (k as f64 - n as f64 * p).abs() <= 4.0 * (n as f64 * p * (1.0 - p)).sqrt()
    }

    #[test]
    fn cosh_shares_with_probability_beta() {
        let set = ActionSet::new(0.0, 120.0, 16);
        let src = set.nearest(37.0);
        for (seed, beta) in [(1u64, 0.3), (2, 0.7)] {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            // Greedy is action 15, never the source's 5.
            let k = (0..N)
                .filter(|_| {
                    let d = Draws::sample(Scheme::CoSh, EX, &mut rng);
                    let mut q = [0.0; 16];
                    select(
                        &sel(Scheme::CoSh, beta),
                        &d,
                        &set,
                        &mut rng,
                        &mut q,
                        peak(15),
                    )
                    .action
                        == src
                })
                .count();
            assert!(binomial_ok(k, N, beta), "beta {beta}: {k}/{N}");
        }
        // Epsilon 1 and beta 0: uniform over the 16 actions.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let s = Selection {
            epsilon: 1.0,
            ..sel(Scheme::CoSh, 0.0)
        };
        let mut counts = [0usize; 16];
        for _ in 0..N {
            let d = Draws::sample(Scheme::CoSh, EX, &mut rng);
            counts[select(&s, &d, &set, &mut rng, &mut [0.0; 16], peak(0)).action] += 1;
        }
        let e = N as f64 / 16.0;
        let chi2: f64 = counts.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
        // 15 degrees of freedom: P(chi2 > 37.7) = 0.001.
        assert!(chi2 < 37.7, "chi2 {chi2}");
    }

    /// NeASh with a fine action set: the source branch is taken with frequency beta, and the
    /// spread of the shared action around the source has sigma = range / rho * (1 - beta);
    /// the greedy branch spreads with range / rho * beta. Checked by a chi-square test of the
    /// sample variance: (n - 1) s^2 / sigma^2 ~ chi2(n - 1), within 4 standard deviations.
    #[test]
    fn neash_spreads_with_the_right_sigma() {
        let set = ActionSet::new(-1000.0, 1000.0, 20001); // step 0.1
        let beta = 0.4;
        let s = Selection {
            rho: 25.0,
            source: 10.0,
            ..sel(Scheme::NeASh, beta)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut src, mut tgt) = (Vec::new(), Vec::new());
        let mut q = vec![0.0; set.count];
        for _ in 0..N {
            let d = Draws::sample(Scheme::NeASh, EX, &mut rng);
            let g = peak(set.nearest(-200.0));
            let a = set.value(select(&s, &d, &set, &mut rng, &mut q, g).action);
            if d.u_t < beta {
                src.push(a - 10.0)
            } else {
                tgt.push(a + 200.0)
            }
        }
        assert!(binomial_ok(src.len(), N, beta), "{}", src.len());
        for (xs, sigma) in [(&src, 80.0 * (1.0 - beta)), (&tgt, 80.0 * beta)] {
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            // Rounding to 0.1 adds 0.1^2 / 12 of variance.
            let stat = (n - 1.0) * var / (sigma * sigma + 0.01 / 12.0);
            assert!(
                (stat - (n - 1.0)).abs() < 4.0 * (2.0 * (n - 1.0)).sqrt(),
                "sigma {sigma}: {stat}"
            );
            assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "mean {mean}");
        }
    }

    #[test]
    fn neash_clips_and_snaps() {
        let set = ActionSet::new(0.0, 120.0, 16);
        let s = Selection {
            rho: 25.0,
            source: 500.0,
            ..sel(Scheme::NeASh, 1.0)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut q = [0.0; 16];
        // beta = 1: sigma 0 on the source branch: the clipped source exactly.
        for _ in 0..100 {
            let d = Draws::sample(Scheme::NeASh, EX, &mut rng);
            assert_eq!(select(&s, &d, &set, &mut rng, &mut q, peak(0)).action, 15);
        }
        let only = Selection {
            scheme: Scheme::SourceOnly,
            ..s
        };
        let d = Draws::default();
        assert_eq!(
            select(&only, &d, &set, &mut rng, &mut q, peak(0)).action,
            15
        );
    }

    /// k tied maxima: each is chosen with probability 1/k (4-sigma binomial bound per
    /// action), the others never; with random ties off the first is chosen, with no draw.
    #[test]
    fn greedy_ties_are_broken_uniformly() {
        let q = [1.0, 3.0, -2.0, 3.0, 3.0, 0.5, 3.0];
        let tied = [1, 3, 4, 6];
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut counts = [0usize; 7];
        for _ in 0..N {
            counts[greedy(&q, true, &mut rng)] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            if tied.contains(&i) {
                assert!(binomial_ok(c, N, 0.25), "action {i}: {c}/{N}");
            } else {
                assert_eq!(c, 0, "action {i}");
            }
        }
        let before = rng.clone();
        assert_eq!(greedy(&q, false, &mut rng), 1);
        assert_eq!(greedy(&[0.0, 2.0, 1.0], true, &mut rng), 1, "one maximum");
        assert_eq!(rng, before, "no draw without a tie or with ties off");
        // All-equal Q in kicking: ties off give the first index of every agent, a spin.
        let zeros = [0.0; 17];
        assert_eq!(greedy(&zeros, false, &mut rng), 0);
        let spread: std::collections::BTreeSet<usize> =
            (0..200).map(|_| greedy(&zeros, true, &mut rng)).collect();
        assert_eq!(spread.len(), 17);
    }

    /// Softmax at tau 1 over Q = [0, 1, 2, 2]: frequencies exp(Q) / sum (chi-square, 3
    /// degrees of freedom); a temperature of 0 is greedy.
    #[test]
    fn softmax_follows_the_boltzmann_distribution() {
        let q = [0.0, 1.0, 2.0, 2.0];
        let w: Vec<f64> = q.iter().map(|v: &f64| v.exp()).collect();
        let total: f64 = w.iter().sum();
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let mut counts = [0usize; 4];
        for _ in 0..N {
            let u = rng.gen();
            counts[softmax(&q, 1.0, u, true, &mut rng)] += 1;
        }
        let chi2: f64 = counts
            .iter()
            .zip(&w)
            .map(|(&c, &p)| {
                let e = N as f64 * p / total;
                (c as f64 - e).powi(2) / e
            })
            .sum();
        // P(chi2(3) > 16.3) = 0.001.
        assert!(chi2 < 16.3, "chi2 {chi2}: {counts:?}");
        assert_eq!(softmax(&q, 0.0, 0.99, false, &mut rng), 2);
        assert_eq!(softmax(&q, 1e-300, 0.99, false, &mut rng), 3, "ties share");
        // Through select: the rule evaluates Q, so q[action] is Q(s, action).
        let set = ActionSet::new(0.0, 3.0, 4);
        let s = Selection {
            rule: ExplorationRule::Softmax,
            ..sel(Scheme::Ind, 0.0)
        };
        let d = Draws {
            u_e: 0.0,
            ..Draws::default()
        };
        let mut qq = [0.0; 4];
        let c = select(&s, &d, &set, &mut rng, &mut qq, |x| x.copy_from_slice(&q));
        assert_eq!(
            c,
            Choice {
                action: 0,
                evaluated: true
            }
        );
    }

    /// NeASh without transfer: nearby greedy (greedy + xi_e s beta) or the exploration rule
    /// (Algorithm 2 line 2.28); the spread read as range / rho or as rho in action units.
    #[test]
    fn neash_exploit_and_spread_readings() {
        let set = ActionSet::new(-1000.0, 1000.0, 2001); // step 1
        let base = Selection {
            rho: 25.0, // range / rho = 80
            source: 10.0,
            random_ties: false,
            ..sel(Scheme::NeASh, 0.5)
        };
        let d = Draws {
            u_t: 0.9,
            u_e: 0.0,
            xi_t: 1.0,
            xi_e: -2.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(41);
        let mut q = vec![0.0; set.count];
        let greedy_at = set.nearest(-200.0);
        let mut pick = |s: &Selection, d: &Draws| {
            set.value(select(s, d, &set, &mut rng, &mut q, peak(greedy_at)).action)
        };
        assert_eq!(pick(&base, &d), -200.0 - 2.0 * 80.0 * 0.5);
        let fallback = Selection {
            neash_exploit: NeashExploit::Exploration,
            ..base
        };
        assert_eq!(pick(&fallback, &d), -200.0, "epsilon 0: greedy, no spread");
        let explore = Selection {
            epsilon: 1.0,
            ..fallback
        };
        let spread: std::collections::BTreeSet<i64> =
            (0..50).map(|_| pick(&explore, &d) as i64).collect();
        assert!(spread.len() > 40, "epsilon 1: uniform over the set");
        let shared = Draws { u_t: 0.1, ..d };
        assert_eq!(pick(&base, &shared), 10.0 + 80.0 * 0.5);
        let paper = Selection {
            neash_spread: NeashSpread::Rho,
            rho: 30.0,
            ..base
        };
        assert_eq!(pick(&paper, &shared), 10.0 + 30.0 * 0.5);
        assert_eq!(pick(&paper, &d), -200.0 - 2.0 * 30.0 * 0.5);
        let cosh_like = Selection { rho: 0.0, ..paper };
        assert_eq!(pick(&cosh_like, &shared), 10.0, "rho = 0: CoSh");
    }

    /// The draw order of each scheme (module doc), and the transfer/exploration split.
    #[test]
    fn draws_come_in_the_documented_order() {
        let seq = |n: usize| {
            let mut r = ChaCha8Rng::seed_from_u64(51);
            (0..n).map(|_| r.gen::<f64>()).collect::<Vec<_>>()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let d = Draws::sample(Scheme::CoSh, EX, &mut rng);
        assert_eq!([d.u_t, d.u_e], seq(2)[..]);
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let mut d = Draws::default();
        d.draw_transfer(Scheme::Ind, EX, &mut rng);
        d.draw_explore(Scheme::Ind, EX, &mut rng);
        assert_eq!((d.u_t, d.u_e), (0.0, seq(1)[0]));
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let d = Draws::sample(Scheme::NeASh, EX, &mut rng);
        assert_eq!(d.u_t, seq(1)[0]);
        assert!(d.xi_t != 0.0 && d.xi_e != 0.0 && d.u_e == 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let d = Draws::sample(Scheme::NeASh, NeashExploit::Exploration, &mut rng);
        assert!(d.xi_e == 0.0 && d.u_e != 0.0);
    }
}
