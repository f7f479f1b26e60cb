//! Placeholder until the zenoh commands land (helper-7 replaces this whole directory).
use std::path::Path;
/// naodrl robot
pub fn bridge(_a: &crate::cli::RobotArgs) -> anyhow::Result<()> { anyhow::bail!("not yet") }
/// naodrl robot-sim
pub fn robot_sim(_a: &crate::cli::RobotSimArgs) -> anyhow::Result<()> { anyhow::bail!("not yet") }
/// naodrl record
pub fn record(_o: &Path, _k: &str, _d: Option<f64>, _z: Option<&Path>) -> anyhow::Result<()> { anyhow::bail!("not yet") }
/// naodrl msg
pub fn msg(_d: &str, _k: &str) -> anyhow::Result<()> { anyhow::bail!("not yet") }
