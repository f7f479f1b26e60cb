//! `naodrl export-ssp` (being written).
use std::path::Path;
/// Writes the closed loop as an SSP file.
pub fn export_ssp(_scenario: &Path, _scheme: Option<&str>, _out: &Path) -> anyhow::Result<()> {
    anyhow::bail!("export-ssp is not built yet")
}
