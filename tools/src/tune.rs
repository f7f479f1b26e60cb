//! `naodrl tune` (being written).
use std::path::PathBuf;
/// Arguments of `naodrl tune`.
#[allow(missing_docs)]
pub struct TuneArgs { pub scenario: PathBuf, pub scheme: String, pub params: Vec<String>, pub runs: usize, pub episodes: Option<usize>, pub passes: usize, pub jobs: Option<usize>, pub seed: Option<u64>, pub out: PathBuf }
/// Hill climbing.
pub fn tune(_args: &TuneArgs) -> anyhow::Result<()> {
    anyhow::bail!("tune is not built yet")
}
