//! A seeded link-impairment injector for tests: loss, delay with jitter, duplication and
//! reordering of any message type.
//!
//! Push each message with the time it was sent; pop what is due at a later time. Every draw
//! comes from one ChaCha8 generator seeded by [`ImpairParams::seed`], so a test sees the same
//! impairments on every run.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Impairment parameters (probabilities in 0..=1, times in s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpairParams {
    /// Probability that a message is lost.
    pub loss: f64,
    /// Base one-way delay, s.
    pub delay_s: f64,
    /// Extra delay drawn uniformly in 0..jitter_s, s.
    pub jitter_s: f64,
    /// Probability that a message is delivered twice (the copy gets its own delay).
    pub duplicate: f64,
    /// Probability that a message is held back by `reorder_hold_s` extra, so that later ones
    /// overtake it.
    pub reorder: f64,
    /// The hold of a reordered message, s.
    pub reorder_hold_s: f64,
    /// The generator's seed.
    pub seed: u64,
}

impl Default for ImpairParams {
    /// A perfect link (no loss, no delay).
    fn default() -> Self {
        Self {
            loss: 0.0,
            delay_s: 0.0,
            jitter_s: 0.0,
            duplicate: 0.0,
            reorder: 0.0,
            reorder_hold_s: 0.1,
            seed: 0,
        }
    }
}

/// Counters of an injector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct ImpairStats {
    /// Messages pushed.
    pub pushed: u64,
    /// Messages lost.
    pub lost: u64,
    /// Extra copies made.
    pub duplicated: u64,
    /// Messages held back.
    pub reordered: u64,
    /// Messages delivered (copies included).
    pub delivered: u64,
}

/// The injector: a queue of messages with delivery times.
#[derive(Debug, Clone)]
pub struct Impairer<T> {
    params: ImpairParams,
    rng: ChaCha8Rng,
    queue: Vec<(i64, u64, T)>,
    order: u64,
    stats: ImpairStats,
}

impl<T: Clone> Impairer<T> {
    /// An injector with an empty queue.
    pub fn new(params: ImpairParams) -> Self {
        Self {
            params,
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            queue: Vec::new(),
            order: 0,
            stats: ImpairStats::default(),
        }
    }

    /// The counters.
    pub fn stats(&self) -> ImpairStats {
        self.stats
    }

    /// Messages in flight.
    pub fn in_flight(&self) -> usize {
        self.queue.len()
    }

    fn draw(&mut self, p: f64) -> bool {
        p > 0.0 && self.rng.gen::<f64>() < p
    }

    fn schedule(&mut self, msg: T, now_us: i64) {
        let mut delay = self.params.delay_s;
        if self.params.jitter_s > 0.0 {
            delay += self.rng.gen::<f64>() * self.params.jitter_s;
        }
        if self.draw(self.params.reorder) {
            self.stats.reordered += 1;
            delay += self.params.reorder_hold_s;
        }
        let at = now_us.saturating_add((delay * 1e6).round() as i64);
        self.queue.push((at, self.order, msg));
        self.order += 1;
    }

    /// Sends `msg` at `now_us` through the impaired link.
    pub fn push(&mut self, msg: T, now_us: i64) {
        self.stats.pushed += 1;
        if self.draw(self.params.loss) {
            self.stats.lost += 1;
            return;
        }
        if self.draw(self.params.duplicate) {
            self.stats.duplicated += 1;
            self.schedule(msg.clone(), now_us);
        }
        self.schedule(msg, now_us);
    }

    /// The messages due by `now_us`, in delivery order (ties in sending order).
    pub fn pop_due(&mut self, now_us: i64) -> Vec<T> {
        let mut due: Vec<(i64, u64, T)> = Vec::new();
        let mut i = 0;
        while i < self.queue.len() {
            if self.queue[i].0 <= now_us {
                due.push(self.queue.swap_remove(i));
            } else {
                i += 1;
            }
        }
        due.sort_by_key(|(at, order, _)| (*at, *order));
        self.stats.delivered += due.len() as u64;
        due.into_iter().map(|(_, _, m)| m).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_link_delivers_everything_in_order_at_once() {
        let mut imp = Impairer::new(ImpairParams::default());
        for i in 0..10 {
            imp.push(i, 0);
        }
        assert_eq!(imp.pop_due(0), (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn loss_rate_matches_at_a_fixed_seed() {
        let params = ImpairParams {
            loss: 0.2,
            seed: 7,
            ..ImpairParams::default()
        };
        let mut imp = Impairer::new(params);
        let n = 20_000;
        for i in 0..n {
            imp.push(i, 0);
        }
        let got = imp.pop_due(0).len() as f64;
        // Binomial(20000, 0.8): sd = 56.6; 5 sd = 283.
        assert!((got - 16_000.0).abs() < 283.0, "{got}");
        assert_eq!(imp.stats().lost + imp.stats().delivered, n as u64);
    }

    #[test]
    fn delay_and_jitter_bound_the_delivery_time() {
        let params = ImpairParams {
            delay_s: 0.010,
            jitter_s: 0.005,
            seed: 1,
            ..ImpairParams::default()
        };
        let mut imp = Impairer::new(params);
        for i in 0..1000 {
            imp.push(i, 0);
        }
        assert!(imp.pop_due(9_999).is_empty());
        let early = imp.pop_due(12_500).len();
        let late = imp.pop_due(15_000).len();
        assert_eq!(early + late, 1000);
        // Uniform jitter: about half within the first half of the window.
        assert!((400..600).contains(&early), "{early}");
    }

    #[test]
    fn duplication_and_reordering_happen_and_are_seeded() {
        let params = ImpairParams {
            duplicate: 0.1,
            reorder: 0.1,
            reorder_hold_s: 0.05,
            seed: 3,
            ..ImpairParams::default()
        };
        let run = || {
            let mut imp = Impairer::new(params);
            let mut out = Vec::new();
            for i in 0..1000i64 {
                imp.push(i, i * 1000);
                out.extend(imp.pop_due(i * 1000));
            }
            out.extend(imp.pop_due(i64::MAX));
            (out, imp.stats())
        };
        let (a, sa) = run();
        let (b, _) = run();
        assert_eq!(a, b, "same seed, same impairments");
        assert_eq!(a.len() as u64, 1000 + sa.duplicated);
        assert!((60..140).contains(&sa.duplicated), "{sa:?}");
        assert!((60..140).contains(&sa.reordered), "{sa:?}");
        let inversions = a.windows(2).filter(|w| w[1] < w[0]).count();
        assert!(inversions > 50, "{inversions}");
    }
}
