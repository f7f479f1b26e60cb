//! The naodrl message types, one per `.lcm` file in `controller/link/lcm/`.
//!
//! Each struct is written by hand beside its definition; its member table
//! ([`fingerprint::Member`](crate::lcm::fingerprint::Member) list) gives the fingerprint at
//! compile time, and a test parses the `.lcm` text and checks that both agree, member by member
//! and byte by byte.

mod controller_episode;
mod episode_summary;
mod robot_state;
mod step_telemetry;
mod walk_command;

#[cfg(test)]
mod fuzz_tests;
#[cfg(test)]
mod schema_tests;

pub use controller_episode::ControllerEpisode;
pub use episode_summary::EpisodeSummary;
pub use robot_state::RobotState;
pub use step_telemetry::StepTelemetry;
pub use walk_command::WalkCommand;
