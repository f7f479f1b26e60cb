//! The learning core of naodrl: decentralized SARSA(lambda) learners with RBF features, the
//! centralized (CRL) baseline, and the CoSh and NeASh knowledge-transfer schemes of
//! Leottau et al., "Decentralized reinforcement learning of robot behaviors" (Algorithms 1
//! and 2). Pure code: no FMI, no network, no I/O but policy-file bytes and paths; of ours it
//! imports only the generic `frame` (the framing and checksum of its files).
//!
//! # Brief overview
//!
//! - [`Controller`]: the facade used by the FMU, the experiment runner and the robot bridge:
//!   [`Controller::step`] follows the step protocol of the contract (an [`EpisodeEnd`] tells
//!   a terminal state from a truncation), and
//!   [`Controller::snapshot`] / [`Controller::restore`] save the full run state.
//! - [`ControllerConfig`]: scheme ([`Scheme`]), agents ([`AgentConfig`]), exploration
//!   ([`ExplorationParams`]), source ([`source::LinearSource`], Eq. 5) and the CRL learner
//!   ([`CrlConfig`]); [`presets`] has kicking, dribbling and the 3D mountain car.
//! - [`features`]: Gaussian RBF grids (sparse or dense) and tabular grids behind
//!   [`features::FeatureMap`].
//! - [`sarsa::Learner`]: one SARSA(lambda) learner, feature-major weights and sparse
//!   [`trace::Traces`] (the learners that see the same state share one step's
//!   [`trace::Marks`]).
//! - [`transfer`]: epsilon-greedy or softmax, random greedy ties, CoSh and NeASh selection
//!   (the choices are in [`ExplorationParams`]: [`DrawSharing`], [`ExplorationRule`],
//!   [`NeashExploit`], [`NeashSpread`]); [`schedule::Decay`]: the epsilon, tau and beta
//!   schedules; [`actions`]: action sets and the joint set of CRL.
//! - [`policy_file`]: policies and snapshots as serde values in a checked `frame`.
//! - [`bench`](mod@bench): a synthetic kicking workload for `cargo bench` and `naodrl bench`.
//!
//! # Example
//!
//! ```
//! use drl::presets::{kicking, Simulator, SourceQuality};
//! use drl::{Controller, EpisodeEnd, Scheme};
//!
//! let config = kicking(Scheme::NeASh, SourceQuality::High, Simulator::TwoD);
//! let mut c = Controller::new(config, 42).unwrap();
//! // obs = [rho mm, gamma deg, phi deg, psi mm], one reward per agent.
//! let a = c.step(&[1000.0, 10.0, -20.0, 1500.0], &[0.0; 3], EpisodeEnd::None).to_vec();
//! assert_eq!(a.len(), 3); // [vx mm/s, vy mm/s, vtheta deg/s]
//! let _ = c.step(&[980.0, 9.0, -19.0, 1500.0], &[-0.9; 3], EpisodeEnd::None);
//! // The terminal step: update without bootstrap, next episode, zero action.
//! let end = EpisodeEnd::Terminal;
//! assert_eq!(c.step(&[40.0, 1.0, 2.0, 1400.0], &[50.0; 3], end), &[0.0; 3]);
//! assert_eq!(c.episode(), 1);
//! // A time limit: the update bootstraps on gamma Q(s', a'), then the next episode.
//! let _ = c.step(&[1000.0, 10.0, -20.0, 1500.0], &[0.0; 3], EpisodeEnd::None);
//! let _ = c.step(&[990.0, 10.0, -20.0, 1500.0], &[-1.0; 3], EpisodeEnd::Truncated);
//! assert_eq!(c.episode(), 2);
//! // A policy survives a round trip through its file format.
//! let back = Controller::from_policy(&c.policy_bytes(), 7).unwrap();
//! assert_eq!(back.weights(), c.weights());
//! ```
#![deny(missing_docs)]

pub mod actions;
pub mod bench;
mod config;
mod controller;
pub mod features;
pub mod policy_file;
pub mod presets;
pub mod sarsa;
mod scan;
pub mod schedule;
pub mod source;
mod system;
pub mod trace;
pub mod transfer;

pub use config::{
    AgentConfig, ConfigError, ControllerConfig, CrlConfig, CrlReward, DrawSharing,
    ExplorationParams, ExplorationRule, FirstAction, NeashExploit, NeashSpread, Scheme,
    MAX_WEIGHTS,
};
pub use controller::{Controller, EpisodeEnd, StepError};
pub use policy_file::PolicyError;
