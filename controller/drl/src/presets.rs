//! Presets encoding the paper's task models (Tables 1 and 2) and the notes (`docs/notes.md`).
//!
//! - Kicking: three agents (vx, vy, vtheta), each seeing `[rho, gamma, phi]` through the
//!   same RBF grid (rho 0..800 mm x 15, gamma -70..70 deg x 11, phi -90..90 deg x 13 =
//!   2145 features; sigma half a spacing; normalised). Table 1's dec, rho and beta per scheme;
//!   initial Q 0 (Ind, Crl), 3 (NeASh), -3/gamma (CoSh); 2000 episodes.
//! - Dribbling: our choice of states, following the rewards of Eq. 6 (the paper does not list
//!   them): vx sees `[rho, gamma, phi]` (its reward tests all three), vy and vtheta see
//!   `[gamma, phi]` (theirs test only those). Grids: rho 0..500 mm x 11, gamma and phi
//!   -60..60 deg x 13; RBF or tabular. Table 1's dribbling row; 1000 episodes; initial Q 0.
//! - 3D mountain car: agent x sees `(x, xdot)`, agent y `(y, ydot)`, each an RBF grid
//!   x -1.2..0.6 x 9, xdot -0.07..0.07 x 6; actions {-1, 0, 1}. The CRL learner sees
//!   `(x, xdot, y, ydot)` on the product of the two grids (9 x 6 x 9 x 6 = 2916 features,
//!   9 joint actions), so both have the same resolution per axis. alpha 0.2, lambda 0.95,
//!   gamma 0.99, epsilon 0.06 decayed x0.99 per episode.

use serde::{Deserialize, Serialize};

use crate::actions::ActionSet;
use crate::config::{
    AgentConfig, ControllerConfig, CrlConfig, CrlReward, ExplorationParams, Scheme,
};
use crate::features::{Axis, FeatureConfig, TabularConfig};
use crate::sarsa::SarsaParams;
use crate::schedule::Decay;
use crate::source::LinearSource;
use nao_plant::WalkRange;

/// Which kicking source (and Table 1 row) to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceQuality {
    /// SrcHQ.
    #[default]
    High,
    /// SrcLQ.
    Low,
}

/// Which kicking experiment of Table 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Simulator {
    /// The 2D simulator rows.
    #[default]
    TwoD,
    /// The 3D realistic simulator rows (SrcHQ only in the paper).
    ThreeD,
}

/// Feature kind for dribbling.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    /// Gaussian RBF grid.
    #[default]
    Rbf,
    /// Tabular grid (what the authors' code used for dribbling).
    Tabular,
}

fn agent(
    name: &str,
    state: &[usize],
    features: &FeatureConfig,
    actions: ActionSet,
    sarsa: SarsaParams,
    rho: f64,
) -> AgentConfig {
    AgentConfig {
        name: name.into(),
        state: state.to_vec(),
        features: features.clone(),
        actions,
        sarsa,
        rho,
    }
}

fn initial_q(scheme: Scheme, gamma: f64) -> f64 {
    match scheme {
        Scheme::NeASh => 3.0,
        Scheme::CoSh => -3.0 / gamma,
        _ => 0.0,
    }
}

/// The kicking actions: the kicking walk's range, vx 0..120 mm/s x 16, vy -70..70 mm/s x 15,
/// vtheta -30..30 deg/s x 17.
pub fn kicking_actions() -> [ActionSet; 3] {
    spanning(&WalkRange::KICKING, [16, 15, 17])
}

/// One action set a component, each spanning the walk's range with `counts` actions.
fn spanning(range: &WalkRange, counts: [usize; 3]) -> [ActionSet; 3] {
    std::array::from_fn(|i| ActionSet::new(range.min[i], range.max[i], counts[i]))
}

/// The kicking RBF grid over `[rho, gamma, phi]` (2145 features).
pub fn kicking_features() -> FeatureConfig {
    FeatureConfig::rbf(vec![
        Axis::new(0.0, 800.0, 15),
        Axis::new(-70.0, 70.0, 11),
        Axis::new(-90.0, 90.0, 13),
    ])
}

/// Inwalk-kicking for `scheme` (Table 1 and 2).
pub fn kicking(scheme: Scheme, quality: SourceQuality, sim: Simulator) -> ControllerConfig {
    let (dec, rho) = match (scheme, sim, quality) {
        (Scheme::NeASh, Simulator::TwoD, SourceQuality::High) => (29.0, 25.0),
        (Scheme::NeASh, Simulator::TwoD, SourceQuality::Low) => (12.0, 16.0),
        (Scheme::NeASh, Simulator::ThreeD, _) => (15.0, 10.0),
        (Scheme::CoSh, Simulator::TwoD, SourceQuality::High) => (19.0, 25.0),
        (Scheme::CoSh, Simulator::TwoD, SourceQuality::Low) => (13.0, 25.0),
        (Scheme::CoSh, Simulator::ThreeD, _) => (15.0, 25.0),
        _ => (30.0, 25.0),
    };
    let sarsa = SarsaParams {
        initial_q: initial_q(scheme, 0.99),
        ..SarsaParams::default()
    };
    let f = kicking_features();
    let [ax, ay, at] = kicking_actions();
    let s = [0, 1, 2];
    ControllerConfig {
        scheme,
        obs_len: 4,
        agents: vec![
            agent("vx", &s, &f, ax, sarsa, rho),
            agent("vy", &s, &f, ay, sarsa, rho),
            agent("vtheta", &s, &f, at, sarsa, rho),
        ],
        exploration: ExplorationParams {
            epsilon0: 1.0,
            beta0: 1.0,
            decay: Decay::Exponential {
                dec,
                max_episodes: 2000,
            },
            ..ExplorationParams::default()
        },
        source: Some(match quality {
            SourceQuality::High => LinearSource::kicking_hq(),
            SourceQuality::Low => LinearSource::kicking_lq(),
        }),
        crl: Some(CrlConfig {
            state: s.to_vec(),
            features: f,
            sarsa,
            reward: CrlReward::Mean,
        }),
    }
}

/// Ball-dribbling for `scheme` (Table 1's dribbling row).
pub fn dribbling(scheme: Scheme, kind: FeatureKind) -> ControllerConfig {
    let (dec, beta0, rho) = match scheme {
        Scheme::NeASh => (10.0, 0.5, 5.0),
        Scheme::CoSh => (30.0, 1.0, 5.0),
        _ => (20.0, 1.0, 5.0),
    };
    let axes = |v: &[Axis]| match kind {
        FeatureKind::Rbf => FeatureConfig::rbf(v.to_vec()),
        FeatureKind::Tabular => FeatureConfig::Tabular(TabularConfig { axes: v.to_vec() }),
    };
    let (rho_ax, gamma_ax, phi_ax) = (
        Axis::new(0.0, 500.0, 11),
        Axis::new(-60.0, 60.0, 13),
        Axis::new(-60.0, 60.0, 13),
    );
    let full = axes(&[rho_ax, gamma_ax, phi_ax]);
    let angles = axes(&[gamma_ax, phi_ax]);
    let sarsa = SarsaParams::default();
    // The dribbling walk's range, 17 actions a component.
    let [ax, ay, at] = spanning(&WalkRange::DRIBBLING, [17; 3]);
    ControllerConfig {
        scheme,
        obs_len: 4,
        agents: vec![
            agent("vx", &[0, 1, 2], &full, ax, sarsa, rho),
            agent("vy", &[1, 2], &angles, ay, sarsa, rho),
            agent("vtheta", &[1, 2], &angles, at, sarsa, rho),
        ],
        exploration: ExplorationParams {
            epsilon0: 1.0,
            beta0,
            decay: Decay::Exponential {
                dec,
                max_episodes: 1000,
            },
            ..ExplorationParams::default()
        },
        source: Some(LinearSource::dribbling()),
        crl: Some(CrlConfig {
            state: vec![0, 1, 2],
            features: full,
            sarsa,
            reward: CrlReward::Mean,
        }),
    }
}

/// 3D mountain car for `scheme` (Ind or Crl; there is no source).
pub fn mountain_car(scheme: Scheme) -> ControllerConfig {
    let (xa, va) = (Axis::new(-1.2, 0.6, 9), Axis::new(-0.07, 0.07, 6));
    let pair = FeatureConfig::rbf(vec![xa, va]);
    let sarsa = SarsaParams {
        lambda: 0.95,
        ..SarsaParams::default()
    };
    let set = ActionSet::new(-1.0, 1.0, 3);
    ControllerConfig {
        scheme,
        obs_len: 4,
        agents: vec![
            agent("fx", &[0, 1], &pair, set, sarsa, 1.0),
            agent("fy", &[2, 3], &pair, set, sarsa, 1.0),
        ],
        exploration: ExplorationParams {
            epsilon0: 0.06,
            beta0: 0.0,
            decay: Decay::Multiplicative { factor: 0.99 },
            ..ExplorationParams::default()
        },
        source: None,
        crl: Some(CrlConfig {
            state: vec![0, 1, 2, 3],
            features: FeatureConfig::rbf(vec![xa, va, xa, va]),
            sarsa,
            reward: CrlReward::Min,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_round_trip_toml() {
        let mut all = Vec::new();
        for s in [
            Scheme::Ind,
            Scheme::CoSh,
            Scheme::NeASh,
            Scheme::Crl,
            Scheme::SourceOnly,
        ] {
            for q in [SourceQuality::High, SourceQuality::Low] {
                all.push(kicking(s, q, Simulator::TwoD));
            }
            all.push(kicking(s, SourceQuality::High, Simulator::ThreeD));
            all.push(dribbling(s, FeatureKind::Rbf));
            all.push(dribbling(s, FeatureKind::Tabular));
        }
        all.push(mountain_car(Scheme::Ind));
        all.push(mountain_car(Scheme::Crl));
        for c in &all {
            c.validate().unwrap_or_else(|e| panic!("{c:?}: {e}"));
            let text = toml::to_string(c).unwrap();
            let back: ControllerConfig = toml::from_str(&text).unwrap();
            assert_eq!(&back, c);
        }
        assert!(mountain_car(Scheme::CoSh).validate().is_err());
        let k = kicking(Scheme::NeASh, SourceQuality::High, Simulator::TwoD);
        assert_eq!(k.agents[0].features.n_features(), Some(2145));
        assert_eq!(k.agents[1].rho, 25.0);
        assert_eq!(k.agents[2].sarsa.initial_q, 3.0);
        assert_eq!(
            k.exploration.decay,
            Decay::Exponential {
                dec: 29.0,
                max_episodes: 2000
            }
        );
        assert_eq!(
            kicking(Scheme::CoSh, SourceQuality::High, Simulator::TwoD).agents[0]
                .sarsa
                .initial_q,
            -3.0 / 0.99
        );
    }

    #[test]
    fn scenario_override_in_toml() {
        let text = r#"
            scheme = "ind"
            obs_len = 4
            [exploration]
            epsilon0 = 0.5
            decay = { exponential = { dec = 10.0, max_episodes = 100 } }
            [[agents]]
            name = "vx"
            state = [0]
            actions = { min = 0.0, max = 120.0, count = 16 }
            features = { rbf = { axes = [{ min = 0.0, max = 800.0, count = 15 }] } }
            sarsa = { alpha = 0.1 }
        "#;
        let c: ControllerConfig = toml::from_str(text).unwrap();
        c.validate().unwrap();
        assert_eq!(c.agents[0].sarsa.alpha, 0.1);
        assert_eq!(c.agents[0].sarsa.gamma, 0.99);
        assert_eq!(c.exploration.draws, crate::DrawSharing::Synchronized);
        let typo = text.replace("alpha", "alhpa");
        assert!(toml::from_str::<ControllerConfig>(&typo).is_err());
    }
}
