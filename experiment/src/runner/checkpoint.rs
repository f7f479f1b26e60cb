//! A job's checkpoint: the two slaves' serialized FMU states, the step count and the episodes
//! so far, one serde value in the one frame of naodrl (magic, version, length, postcard
//! payload, CRC-32); and the [`PlanFingerprint`] of the run directory they belong to, so that
//! `--resume` never continues a different experiment.

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context};
use frame::Format;
use serde::{Deserialize, Serialize};

use crate::report::EpisodeRecord;

const CHECKPOINT: Format = Format {
    name: "checkpoint",
    magic: *b"NAODRLCK",
    version: 2,
};

/// What a checkpoint holds.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Communication steps taken.
    pub steps: u64,
    /// Episodes finished.
    pub records: Vec<EpisodeRecord>,
    /// The controller's serialized FMU state.
    pub controller: Vec<u8>,
    /// The plant's serialized FMU state.
    pub plant: Vec<u8>,
}

impl Checkpoint {
    /// Writes it atomically.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let bytes = CHECKPOINT.encode(self);
        super::write_atomically(path, |f| Ok(f.write_all(&bytes)?))
    }

    /// Reads and checks one.
    pub fn read(path: &Path) -> anyhow::Result<Checkpoint> {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        CHECKPOINT
            .decode(&bytes)
            .with_context(|| format!("{} {}", CHECKPOINT.name, path.display()))
    }
}

/// What makes two runs the same experiment: written to `plan.json` in the run directory at
/// the start, and checked by `--resume` before any run file or checkpoint is reused.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFingerprint {
    /// The scenario's name.
    pub scenario: String,
    /// CRC-32 of the parsed scenario (as JSON: comments and layout do not count).
    pub scenario_hash: String,
    /// The schemes run, in order.
    pub schemes: Vec<String>,
    /// The base seed.
    pub seed: u64,
    /// Episodes per run.
    pub episodes: usize,
    /// The naodrl version and a hash of its executable: another build may learn otherwise.
    pub version: String,
}

/// The file of the fingerprint in a run directory.
pub const PLAN_FILE: &str = "plan.json";

/// `CARGO_PKG_VERSION` and the CRC-32 of the running executable (once per process).
pub fn binary_version() -> String {
    static VERSION: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    VERSION
        .get_or_init(|| {
            let exe = std::env::current_exe()
                .and_then(std::fs::read)
                .map(|b| format!("{:08x}", crc32fast::hash(&b)))
                .unwrap_or_else(|e| format!("unknown executable ({e})"));
            format!("{} {exe}", env!("CARGO_PKG_VERSION"))
        })
        .clone()
}

impl PlanFingerprint {
    /// The fingerprint of a plan.
    pub fn of(
        scenario: &crate::scenario::Scenario,
        schemes: Vec<String>,
        seed: u64,
        episodes: usize,
    ) -> anyhow::Result<PlanFingerprint> {
        let text = serde_json::to_string(scenario).context("serializing the scenario")?;
        Ok(PlanFingerprint {
            scenario: scenario.name.clone(),
            scenario_hash: format!("{:08x}", crc32fast::hash(text.as_bytes())),
            schemes,
            seed,
            episodes,
            version: binary_version(),
        })
    }

    /// What differs from `then` (the run directory's), one line per member; empty when
    /// they agree.
    pub fn differences(&self, then: &PlanFingerprint) -> Vec<String> {
        let mut d = Vec::new();
        let mut member = |name: &str, was: String, now: String| {
            if was != now {
                d.push(format!("{name}: {was} there, {now} now"));
            }
        };
        member("scenario", then.scenario.clone(), self.scenario.clone());
        member(
            "scenario content (hash)",
            then.scenario_hash.clone(),
            self.scenario_hash.clone(),
        );
        member("schemes", then.schemes.join(","), self.schemes.join(","));
        member("seed", then.seed.to_string(), self.seed.to_string());
        member(
            "episodes",
            then.episodes.to_string(),
            self.episodes.to_string(),
        );
        member("binary", then.version.clone(), self.version.clone());
        d
    }

    /// Writes it to `dir/plan.json`.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(self)? + "\n";
        super::write_atomically(&dir.join(PLAN_FILE), |f| Ok(f.write_all(text.as_bytes())?))
    }

    /// Checks that `dir` may be resumed with this plan: its `plan.json` must agree, or, when
    /// there is none, the directory must hold no run files and no checkpoints yet.
    pub fn check_resume(&self, dir: &Path) -> anyhow::Result<()> {
        let path = dir.join(PLAN_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let holds = |sub: &str| {
                    std::fs::read_dir(dir.join(sub)).is_ok_and(|mut d| d.next().is_some())
                };
                if holds("runs") || holds("checkpoints") {
                    bail!(
                        "--resume refused: {} holds runs or checkpoints but no {PLAN_FILE}, so \
                         nothing says which experiment they belong to; use a new --out, or \
                         drop --resume to start over",
                        dir.display()
                    );
                }
                return Ok(());
            }
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let then: PlanFingerprint = serde_json::from_str(&text)
            .with_context(|| format!("--resume: {} is malformed", path.display()))?;
        let diff = self.differences(&then);
        if !diff.is_empty() {
            bail!(
                "--resume refused: {} holds a different experiment:\n  {}\nuse a new --out, \
                 or drop --resume to start over",
                dir.display(),
                diff.join("\n  ")
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_round_trips_and_corruption_is_refused_by_name() {
        let file = tempfile::Builder::new()
            .suffix("a.ckpt")
            .tempfile()
            .unwrap();
        let path = file.path();
        let ck = Checkpoint {
            steps: 42,
            records: Vec::new(),
            controller: vec![1, 2, 3],
            plant: vec![9; 10],
        };
        ck.write(path).unwrap();
        assert_eq!(Checkpoint::read(path).unwrap(), ck);
        let bytes = std::fs::read(path).unwrap();
        let mut flipped = bytes.clone();
        flipped[30] ^= 1;
        let mut older = bytes.clone();
        older[8] = 1;
        let refused = [
            (flipped, "checkpoint is corrupt"),
            (bytes[..20].to_vec(), "checkpoint truncated"),
            (older, "checkpoint version 1"),
            (b"PK\x03\x04".to_vec(), "checkpoint expected"),
        ];
        for (bad, message) in refused {
            std::fs::write(path, bad).unwrap();
            let e = format!("{:#}", Checkpoint::read(path).unwrap_err());
            assert!(e.contains(message) && e.contains("a.ckpt"), "{e}");
        }
    }

    fn fingerprint(seed: u64) -> PlanFingerprint {
        PlanFingerprint {
            scenario: "kicking-2d".into(),
            scenario_hash: "00ff".into(),
            schemes: vec!["Ind".into()],
            seed,
            episodes: 400,
            version: "0.1.0 abc".into(),
        }
    }

    #[test]
    fn resume_refuses_a_different_plan_and_says_what_differs() {
        let dir = tempfile::tempdir().unwrap();
        fingerprint(3).write(dir.path()).unwrap();
        fingerprint(3).check_resume(dir.path()).unwrap();
        let mut other = fingerprint(4);
        other.episodes = 500;
        let err = format!("{:#}", other.check_resume(dir.path()).unwrap_err());
        assert!(err.contains("seed: 3 there, 4 now"), "{err}");
        assert!(err.contains("episodes: 400 there, 500 now"), "{err}");
        assert!(!err.contains("schemes"), "{err}");
        // Runs without a fingerprint cannot be vouched for.
        let bare = tempfile::tempdir().unwrap();
        fingerprint(3).check_resume(bare.path()).unwrap();
        std::fs::create_dir_all(bare.path().join("runs/Ind")).unwrap();
        assert!(fingerprint(3).check_resume(bare.path()).is_err());
        // A corrupt fingerprint is an error, not a pass.
        std::fs::write(dir.path().join(PLAN_FILE), "{").unwrap();
        assert!(fingerprint(3).check_resume(dir.path()).is_err());
    }
}
