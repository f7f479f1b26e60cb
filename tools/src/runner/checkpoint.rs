//! A job's checkpoint: the two slaves' serialized FMU states, the step count and the episodes
//! so far, in one checked file.
//!
//! Layout (little-endian): `b"NAODRLCK"`, u32 version, u64 steps, then three length-prefixed
//! blocks (u64 length, bytes): the episodes as CSV, the controller's state, the plant's
//! state; then the FNV-1a 64 hash of everything before it.

use std::io::Write;
use std::path::Path;

use anyhow::{bail, Context};

use crate::report::records::read_episodes_from;
use crate::report::{EpisodeRecord, EpisodeWriter};

const MAGIC: &[u8; 8] = b"NAODRLCK";
const VERSION: u32 = 1;

/// What a checkpoint holds.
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

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Checkpoint {
    /// Writes it atomically.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut csv = EpisodeWriter::new(Vec::new(), true)?;
        csv.write_all(&self.records)?;
        let csv = csv.into_inner()?;
        let mut bytes =
            Vec::with_capacity(64 + csv.len() + self.controller.len() + self.plant.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&VERSION.to_le_bytes());
        bytes.extend_from_slice(&self.steps.to_le_bytes());
        for block in [&csv, &self.controller, &self.plant] {
            bytes.extend_from_slice(&(block.len() as u64).to_le_bytes());
            bytes.extend_from_slice(block);
        }
        let hash = fnv1a(&bytes);
        bytes.extend_from_slice(&hash.to_le_bytes());
        super::write_atomically(path, |f| Ok(f.write_all(&bytes)?))
    }

    /// Reads and checks one.
    pub fn read(path: &Path) -> anyhow::Result<Checkpoint> {
        let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
        Checkpoint::decode(&bytes).with_context(|| format!("checkpoint {}", path.display()))
    }

    fn decode(bytes: &[u8]) -> anyhow::Result<Checkpoint> {
        if bytes.len() < 8 + 4 + 8 + 3 * 8 + 8 || &bytes[..8] != MAGIC {
            bail!("not a naodrl checkpoint");
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
            bail!("checksum mismatch: the file is corrupt");
        }
        let version = u32::from_le_bytes(body[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            bail!("version {version}, this naodrl reads {VERSION}");
        }
        let steps = u64::from_le_bytes(body[12..20].try_into().expect("8 bytes"));
        let mut at = 20;
        let mut blocks = Vec::with_capacity(3);
        for _ in 0..3 {
            let len = body
                .get(at..at + 8)
                .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
                .context("truncated")?;
            let block = body.get(at + 8..at + 8 + len).context("truncated")?;
            blocks.push(block.to_vec());
            at += 8 + len;
        }
        let plant = blocks.pop().expect("three blocks");
        let controller = blocks.pop().expect("three blocks");
        let records = read_episodes_from(blocks[0].as_slice())?;
        Ok(Checkpoint {
            steps,
            records,
            controller,
            plant,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_round_trips_and_corruption_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.ckpt");
        let ck = Checkpoint {
            steps: 42,
            records: Vec::new(),
            controller: vec![1, 2, 3],
            plant: vec![9; 10],
        };
        ck.write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        assert_eq!(
            (back.steps, back.controller, back.plant),
            (42, vec![1, 2, 3], vec![9; 10])
        );
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[30] ^= 1;
        assert!(Checkpoint::decode(&bytes).is_err());
        assert!(Checkpoint::decode(&bytes[..20]).is_err());
    }
}
