//! The policy files of naodrl before the frame (versions 2 and 3), read only so that policies
//! learned then still load: `b"NAODRLPF"`, u32 version, u64 body length, the body, FNV-1a 64
//! of everything before it (all little-endian). The body: u32 length and the configuration as
//! JSON, u64 episode, u32 table count, per table u32 features, u32 actions and the
//! feature-major f64 weights.

use super::{PolicyError, PolicyFile, Table, POLICY};

/// The versions this reader takes.
pub(super) const READS: [u32; 2] = [2, 3];

/// FNV-1a 64: the checksum those files carry (only the tests write it any more).
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A bounds-checked little-endian reader over the body.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], PolicyError> {
        if n > self.0.len() {
            return Err(corrupt("a field runs past the end"));
        }
        let (head, tail) = self.0.split_at(n);
        self.0 = tail;
        Ok(head)
    }
    fn u32(&mut self) -> Result<usize, PolicyError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("4 bytes")) as usize)
    }
    fn u64(&mut self) -> Result<u64, PolicyError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
}

fn corrupt(what: &str) -> PolicyError {
    PolicyError::Corrupt(format!("legacy {}: {what}", POLICY.name))
}

/// Decodes a version 2 or 3 policy file (its configuration's newer settings at their
/// defaults); the caller has checked the magic and the version.
pub(super) fn decode(bytes: &[u8]) -> Result<PolicyFile, PolicyError> {
    let mut r = Reader(bytes);
    r.take(12)?;
    let len = usize::try_from(r.u64()?).map_err(|_| corrupt("length too large"))?;
    let body = r.take(len)?;
    let stored = r.u64()?;
    if !r.0.is_empty() {
        return Err(corrupt("trailing bytes"));
    }
    if stored != fnv1a64(&bytes[..20 + len]) {
        return Err(corrupt("checksum mismatch"));
    }
    let mut r = Reader(body);
    let n = r.u32()?;
    let config =
        serde_json::from_slice(r.take(n)?).map_err(|e| PolicyError::Config(e.to_string()))?;
    let episode = r.u64()?;
    let mut tables = Vec::new();
    for _ in 0..r.u32()? {
        let (n_features, n_actions) = (r.u32()?, r.u32()?);
        let n = n_features
            .checked_mul(n_actions)
            .and_then(|n| n.checked_mul(8))
            .ok_or_else(|| corrupt("table too large"))?;
        let weights = r
            .take(n)?
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        tables.push(Table {
            n_features,
            n_actions,
            weights,
        });
    }
    if !r.0.is_empty() {
        return Err(corrupt("bytes after the last table"));
    }
    Ok(PolicyFile {
        config,
        episode,
        tables,
    })
}

/// A policy file as naodrl wrote it before the frame, for the tests of this reader.
#[cfg(test)]
pub(crate) fn encode(version: u32, file: &PolicyFile) -> Vec<u8> {
    let json = serde_json::to_vec(&file.config).unwrap();
    let mut body = (json.len() as u32).to_le_bytes().to_vec();
    body.extend_from_slice(&json);
    body.extend_from_slice(&file.episode.to_le_bytes());
    body.extend_from_slice(&(file.tables.len() as u32).to_le_bytes());
    for t in &file.tables {
        body.extend_from_slice(&(t.n_features as u32).to_le_bytes());
        body.extend_from_slice(&(t.n_actions as u32).to_le_bytes());
        t.weights
            .iter()
            .for_each(|w| body.extend_from_slice(&w.to_le_bytes()));
    }
    let mut out = b"NAODRLPF".to_vec();
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}
