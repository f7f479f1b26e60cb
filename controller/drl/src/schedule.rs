//! Decay schedules of the exploration rate epsilon and the transfer probability beta.

use serde::{Deserialize, Serialize};

/// How a probability decays with the episode index.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Decay {
    /// `v = v0 * exp(-dec * episode / max_episodes)`: the paper's Eq. 3 with its lost minus
    /// sign restored (kicking Ind: dec = 30, max_episodes = 2000).
    Exponential {
        /// Decay factor `dec` (unitless, >= 0; 0 means no decay).
        dec: f64,
        /// Episodes per run (`maxEpisodes`, > 0).
        max_episodes: u64,
    },
    /// `v = v0 * factor^episode` (mountain car: 0.99).
    Multiplicative {
        /// Per-episode factor in (0, 1].
        factor: f64,
    },
    /// `v = v0` for ever.
    Constant,
}

impl Default for Decay {
    /// The kicking DRL-Ind schedule: dec 30 over 2000 episodes.
    fn default() -> Self {
        Decay::Exponential {
            dec: 30.0,
            max_episodes: 2000,
        }
    }
}

impl Decay {
    /// The decayed value of `v0` at `episode` (0-based).
    pub fn value(&self, v0: f64, episode: u64) -> f64 {
        match *self {
            Decay::Exponential { dec, max_episodes } => {
                v0 * (-dec * episode as f64 / max_episodes.max(1) as f64).exp()
            }
            Decay::Multiplicative { factor } => {
                v0 * factor.powi(episode.min(i32::MAX as u64) as i32)
            }
            Decay::Constant => v0,
        }
    }

    /// True when the parameters are finite and in range.
    pub fn is_valid(&self) -> bool {
        match *self {
            Decay::Exponential { dec, max_episodes } => {
                dec.is_finite() && dec >= 0.0 && max_episodes > 0
            }
            Decay::Multiplicative { factor } => factor.is_finite() && factor > 0.0 && factor <= 1.0,
            Decay::Constant => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponential_matches_eq3() {
        let d = Decay::Exponential {
            dec: 30.0,
            max_episodes: 2000,
        };
        assert_eq!(d.value(1.0, 0), 1.0);
        assert!((d.value(1.0, 2000) - (-30.0f64).exp()).abs() < 1e-18);
        assert!((d.value(1.0, 1000) - (-15.0f64).exp()).abs() < 1e-12);
        // Decreasing: the sign is the restored minus.
        assert!(d.value(1.0, 11) < d.value(1.0, 10));
        let beta = Decay::Exponential {
            dec: 29.0,
            max_episodes: 2000,
        };
        assert!((beta.value(1.0, 200) - (-2.9f64).exp()).abs() < 1e-15);
    }

    #[test]
    fn multiplicative_and_constant() {
        let d = Decay::Multiplicative { factor: 0.99 };
        assert_eq!(d.value(0.06, 0), 0.06);
        assert!((d.value(0.06, 100) - 0.06 * 0.99f64.powi(100)).abs() < 1e-17);
        assert!((d.value(0.06, 1) - 0.0594).abs() < 1e-15);
        assert_eq!(Decay::Constant.value(0.3, 999), 0.3);
        assert!(!Decay::Multiplicative { factor: 1.5 }.is_valid());
        assert!(!Decay::Exponential {
            dec: 1.0,
            max_episodes: 0
        }
        .is_valid());
    }
}
