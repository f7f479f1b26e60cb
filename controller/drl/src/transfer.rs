//! Action selection: epsilon-greedy, CoSh and NeASh (Algorithm 2), and the random draws.
//!
//! Per step the controller takes one [`Draws`] (synchronized: shared by all agents) or one per
//! agent (independent), in agent order. Each scheme draws only what it uses:
//! Ind and Crl `u_e`; CoSh `u_t` then `u_e`; NeASh `u_t`, `xi_t`, `xi_e`. A random action
//! index, when epsilon-greedy explores, is drawn per agent right after its decision. Greedy
//! ties go to the lowest action index (deterministic, no draw).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::actions::ActionSet;
use crate::config::Scheme;

/// The random numbers of one selection.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Draws {
    /// Uniform in [0, 1): transfer when `u_t < beta`.
    pub u_t: f64,
    /// Uniform in [0, 1): explore when `u_e < epsilon`.
    pub u_e: f64,
    /// Standard normal for the shared nearby source action.
    pub xi_t: f64,
    /// Standard normal for the nearby greedy action.
    pub xi_e: f64,
}

impl Draws {
    /// Draws what `scheme` uses (see the module doc); the rest stays 0.
    pub fn sample(scheme: Scheme, rng: &mut ChaCha8Rng) -> Self {
        let mut d = Draws::default();
        match scheme {
            Scheme::Ind | Scheme::Crl => d.u_e = rng.gen(),
            Scheme::CoSh => {
                d.u_t = rng.gen();
                d.u_e = rng.gen();
            }
            Scheme::NeASh => {
                d.u_t = rng.gen();
                d.xi_t = rng.sample(StandardNormal);
                d.xi_e = rng.sample(StandardNormal);
            }
            Scheme::SourceOnly => {}
        }
        d
    }
}

/// What one agent's selection needs to know.
#[derive(Clone, Copy, Debug)]
pub struct Selection {
    /// Scheme in force.
    pub scheme: Scheme,
    /// Current epsilon.
    pub epsilon: f64,
    /// Current beta.
    pub beta: f64,
    /// The agent's NeASh scale factor (sigma up to `range / rho`).
    pub rho: f64,
    /// The source's (unclipped) action for this agent; unused by Ind and Crl.
    pub source: f64,
}

/// Epsilon-greedy over `n` actions.
pub fn epsilon_greedy(
    u_e: f64,
    epsilon: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
    greedy: impl FnOnce() -> usize,
) -> usize {
    if u_e < epsilon {
        rng.gen_range(0..n)
    } else {
        greedy()
    }
}

/// One agent's action index under `sel.scheme`. `greedy` computes argmax Q (called only
/// when needed).
pub fn select(
    sel: &Selection,
    d: &Draws,
    set: &ActionSet,
    rng: &mut ChaCha8Rng,
    greedy: impl FnOnce() -> usize,
) -> usize {
    match sel.scheme {
        Scheme::Ind | Scheme::Crl => epsilon_greedy(d.u_e, sel.epsilon, set.count, rng, greedy),
        Scheme::CoSh => {
            if d.u_t < sel.beta {
                set.nearest(set.clip(sel.source))
            } else {
                epsilon_greedy(d.u_e, sel.epsilon, set.count, rng, greedy)
            }
        }
        Scheme::NeASh => {
            let sigma_max = set.range() / sel.rho;
            if d.u_t < sel.beta {
                let mu = set.clip(sel.source);
                set.nearest(set.clip(mu + d.xi_t * sigma_max * (1.0 - sel.beta)))
            } else {
                let mu = set.value(greedy());
                set.nearest(set.clip(mu + d.xi_e * sigma_max * sel.beta))
            }
        }
        Scheme::SourceOnly => set.nearest(set.clip(sel.source)),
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
            epsilon: 0.0,
            beta,
            rho: 10.0,
            source: 37.0,
        }
    }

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
                    let d = Draws::sample(Scheme::CoSh, &mut rng);
                    select(&sel(Scheme::CoSh, beta), &d, &set, &mut rng, || 15) == src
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
            let d = Draws::sample(Scheme::CoSh, &mut rng);
            counts[select(&s, &d, &set, &mut rng, || 0)] += 1;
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
            scheme: Scheme::NeASh,
            epsilon: 0.0,
            beta,
            rho: 25.0,
            source: 10.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut src, mut tgt) = (Vec::new(), Vec::new());
        for _ in 0..N {
            let d = Draws::sample(Scheme::NeASh, &mut rng);
            let a = set.value(select(&s, &d, &set, &mut rng, || set.nearest(-200.0)));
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
            scheme: Scheme::NeASh,
            epsilon: 0.0,
            beta: 1.0,
            rho: 25.0,
            source: 500.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        // beta = 1: sigma 0 on the source branch: the clipped source exactly.
        for _ in 0..100 {
            let d = Draws::sample(Scheme::NeASh, &mut rng);
            assert_eq!(select(&s, &d, &set, &mut rng, || 0), 15);
        }
        let only = Selection {
            scheme: Scheme::SourceOnly,
            ..s
        };
        assert_eq!(select(&only, &Draws::default(), &set, &mut rng, || 0), 15);
    }
}
