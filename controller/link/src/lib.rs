//! The messaging layer of naodrl: LCM-encoded messages, the zenoh transport, telemetry, a
//! recorder, and the robot bridge.
//!
//! Messages are defined as LCM types in `controller/link/lcm/*.lcm` (package `naodrl`); the
//! Rust types and their codecs are generated from those files at build time (`build.rs`,
//! `lcmgen/`), in LCM's wire format, so any LCM tool decodes them (`lcm-gen -p --ppath OUT controller/link/lcm/*.lcm` for Python,
//! `-c`, `-j` for C and Java). Zenoh carries them; the embedded default configuration keeps
//! every packet on this machine (see [`session`]).
//!
//! # Brief overview
//!
//! - Messages: [`RobotState`], [`WalkCommand`], [`StepTelemetry`], [`EpisodeSummary`],
//!   [`ControllerEpisode`], all [`LcmMessage`]s; decoding errors are [`LcmError`] values,
//!   never panics.
//! - [`lcm`]: the wire format the generated codecs call; their fingerprints are lcm-gen's,
//!   computed by the generator.
//! - [`session`]: [`LinkSession::open`] with a [`SessionConfig`] (meshed loopback peers that
//!   meet at `tcp/127.0.0.1:7447` and survive any one leaving, 1 s lease, or a JSON5 file).
//! - [`keys`]: the key expressions:
//!   - `naodrl/robot/<robot>/state` ([`RobotState`]), `naodrl/robot/<robot>/cmd/walk`
//!     ([`WalkCommand`]);
//!   - `naodrl/run/<run>/telemetry` ([`StepTelemetry`]), `naodrl/run/<run>/episode`
//!     ([`EpisodeSummary`]), `naodrl/run/<run>/controller` ([`ControllerEpisode`]);
//!   - liveliness tokens `naodrl/robot/<robot>/alive/bridge` and `.../alive/robot`.
//! - [`telemetry::TelemetryPublisher`]: decimated step telemetry and episode summaries.
//! - [`recorder::Recorder`]: `naodrl/**` into an LCM log file ([`eventlog`]).
//! - [`bridge`]: [`bridge::BridgeCore`], the pure state machine (policy, clamping to
//!   [`bridge::WalkLimits`], session and sequence checks, the ball-lost safe command,
//!   watchdog on the monotonic clock, [`bridge::BridgeStats`]), and
//!   [`bridge::Bridge`], its zenoh wiring.
//! - [`presence::PresenceWatch`]: each side sees the other's liveliness token come and go.
//! - [`peer::PeerOrder`]: sessions and sequence numbers, so that either side may restart.
//! - [`gate::RobotCommandGate`]: the robot side stops by itself when commands stop or expire.
//! - [`impair::Impairer`]: seeded loss, delay, jitter, duplication and reordering for tests.
//! - [`twist`]: a walk command as a ROS 2 `geometry_msgs/Twist` in CDR.
//! - [`rtt::measure_bridge_rtt`]: state -> bridge -> command round trips for the bench, and
//!   [`rtt::measure_restart_to_walk`]: how soon a restarted robot walks again.
//!
//! # Example
//!
//! ```
//! use link::bridge::{BridgeCore, BridgeParams, Decision, WalkLimits};
//! use link::{LcmMessage, RobotState, WalkCommand};
//!
//! // A state as the robot sends it, through the wire format and back.
//! let state = RobotState {
//!     utime: 1_000_000,
//!     seq: 1,
//!     robot_id: "nao".into(),
//!     rho: 600.0,
//!     gamma: 12.0,
//!     phi: -30.0,
//!     psi: 1500.0,
//!     ball_seen: true,
//!     odometry: [0.0; 3],
//!     ..RobotState::default()
//! };
//! let bytes = state.encode()?;
//! assert_eq!(&bytes[..8], &RobotState::FINGERPRINT.to_be_bytes());
//!
//! // The bridge's logic: the policy's answer, clamped to the walk's limits (a bridge takes
//! // them from its policy's action sets; here the kicking walk's).
//! let policy = |s: &RobotState| [150.0, -0.1 * s.phi, s.gamma];
//! let range = nao_plant::WalkRange::KICKING;
//! let limits = WalkLimits::new(range.min, range.max);
//! let mut core = BridgeCore::new("nao", BridgeParams::with_limits(limits), policy, 1_000_000);
//! let Decision::Command(cmd) = core.on_payload(&bytes, 1_010_000) else { unreachable!() };
//! assert_eq!(cmd.velocity(), [120.0, 3.0, 12.0]);
//! assert_eq!(WalkCommand::decode(&cmd.encode()?)?, cmd);
//! # Ok::<(), link::LcmError>(())
//! ```

#![deny(missing_docs)]

pub mod bridge;
mod error;
pub mod eventlog;
pub mod gate;
pub mod impair;
pub mod keys;
pub mod lcm;
pub mod messages;
pub mod peer;
pub mod presence;
pub mod recorder;
pub mod rtt;
pub mod session;
pub mod telemetry;
pub mod twist;

#[cfg(test)]
#[path = "../lcmgen/mod.rs"]
mod lcmgen;
#[cfg(test)]
mod zenoh_tests;

pub use error::LinkError;
pub use lcm::{LcmError, LcmMessage};
pub use messages::{ControllerEpisode, EpisodeSummary, RobotState, StepTelemetry, WalkCommand};
pub use session::{LinkSession, SessionConfig, SessionRole};
