//! Policy files and learner snapshots: serde values in the one [`frame`] of naodrl (magic,
//! version, length, postcard payload, CRC-32).
//!
//! A policy file holds the configuration, the episode reached (the schedule state) and one
//! feature-major weight table per learner; a snapshot adds the run state ([`RunState`]: the
//! pending pairs, traces, step factors, counters and the random generator). Version 4 is
//! written; version 2 and 3 policies (before the frame) still load through a legacy reader,
//! older policies and snapshots of any other version are refused. Decoding never panics: a
//! short, corrupt, foreign or newer file gives a [`PolicyError`] that names the format.

pub(crate) mod legacy;

use frame::{Format, FrameError};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::config::ControllerConfig;

/// The policy file format.
pub const POLICY: Format = Format {
    name: "policy file",
    magic: *b"NAODRLPF",
    version: 4,
};
/// The learner snapshot format.
pub const SNAPSHOT: Format = Format {
    name: "learner snapshot",
    magic: *b"NAODRLSS",
    version: 4,
};

/// Why a policy file or snapshot cannot be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// Not a well-formed frame of the format: foreign, truncated, corrupt, another version.
    #[error(transparent)]
    Frame(#[from] FrameError),
    /// The embedded configuration does not validate.
    #[error("configuration: {0}")]
    Config(String),
    /// The tables do not have this controller's shapes.
    #[error("shape mismatch: {what}")]
    Shape {
        /// What differs.
        what: String,
    },
    /// Well-formed frame and checksum but inconsistent contents.
    #[error("corrupt contents: {0}")]
    Corrupt(String),
    /// Reading or writing the file failed.
    #[error("i/o: {0}")]
    Io(#[source] std::io::Error),
}

/// One learner's weight table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Features (rows).
    pub n_features: usize,
    /// Actions (columns).
    pub n_actions: usize,
    /// Feature-major weights.
    pub weights: Vec<f64>,
}

/// A decoded policy file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// The configuration it was trained with.
    #[serde(with = "config_json")]
    pub config: ControllerConfig,
    /// Episodes completed when it was written.
    pub episode: u64,
    /// One table per learner.
    pub tables: Vec<Table>,
}

/// Pending pair and traces of one learner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitState {
    /// Pending action index.
    pub prev_action: u32,
    /// Pending active feature indices.
    pub prev_idx: Vec<u32>,
    /// Pending active feature values.
    pub prev_phi: Vec<f64>,
    /// Their normalisation (raw sum; 1 when not normalised).
    pub prev_norm: f64,
    /// The learner's step factor ([`crate::sarsa::SarsaParams::step_ramp`]).
    pub step_factor: f64,
    /// Trace triples `(feature, action, value)`.
    pub traces: Vec<(u32, u32, f64)>,
}

/// The run state beyond the policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// Learning on.
    pub learning: bool,
    /// A pending `(s, a)` exists.
    pub pending: bool,
    /// Rejected steps so far.
    pub rejected: u64,
    /// Learning updates so far.
    pub updates: u64,
    /// ChaCha8 seed.
    pub rng_seed: [u8; 32],
    /// ChaCha8 stream.
    pub rng_stream: u64,
    /// ChaCha8 word position.
    pub rng_word_pos: u128,
    /// One per learner.
    pub units: Vec<UnitState>,
}

/// The configuration as JSON text inside the binary payload: postcard is positional, JSON is
/// not, so a configuration that gained a defaulted setting still reads older files.
mod config_json {
    use serde::{de::Error as _, ser::Error as _, Deserialize, Deserializer, Serializer};

    use crate::config::ControllerConfig;

    pub fn serialize<S: Serializer>(c: &ControllerConfig, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&serde_json::to_string(c).map_err(S::Error::custom)?)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ControllerConfig, D::Error> {
        serde_json::from_str(&String::deserialize(d)?).map_err(D::Error::custom)
    }
}

fn tables(config: &ControllerConfig, weights: &[&[f64]]) -> Vec<Table> {
    let shapes: Vec<(usize, usize)> = match (&config.crl, config.scheme) {
        (Some(c), crate::Scheme::Crl) => {
            let nf = c.features.n_features().unwrap_or(0);
            vec![(nf, weights[0].len() / nf.max(1))]
        }
        _ => config
            .agents
            .iter()
            .map(|a| (a.features.n_features().unwrap_or(0), a.actions.count))
            .collect(),
    };
    weights
        .iter()
        .zip(shapes)
        .map(|(w, (n_features, n_actions))| Table {
            n_features,
            n_actions,
            weights: w.to_vec(),
        })
        .collect()
}

/// A policy file and the run state, as one snapshot's payload.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    policy: PolicyFile,
    run: RunState,
}

/// Encodes a policy file.
pub fn encode_policy(config: &ControllerConfig, episode: u64, weights: &[&[f64]]) -> Vec<u8> {
    POLICY.encode(&PolicyFile {
        config: config.clone(),
        episode,
        tables: tables(config, weights),
    })
}

/// Encodes a snapshot.
pub fn encode_snapshot(
    config: &ControllerConfig,
    episode: u64,
    weights: &[&[f64]],
    run: &RunState,
) -> Vec<u8> {
    SNAPSHOT.encode(&Snapshot {
        policy: PolicyFile {
            config: config.clone(),
            episode,
            tables: tables(config, weights),
        },
        run: run.clone(),
    })
}

impl PolicyFile {
    /// Decodes and checks a policy file (of this version, or a legacy one).
    pub fn decode(bytes: &[u8]) -> Result<PolicyFile, PolicyError> {
        match POLICY.decode::<PolicyFile>(bytes) {
            Err(FrameError::Version { found, .. }) if legacy::READS.contains(&found) => {
                legacy::decode(bytes)?.checked()
            }
            file => file?.checked(),
        }
    }

    /// `self` if its configuration validates and its tables are whole and finite.
    fn checked(self) -> Result<PolicyFile, PolicyError> {
        self.config
            .validate()
            .map_err(|e| PolicyError::Config(e.to_string()))?;
        for (i, t) in self.tables.iter().enumerate() {
            if t.n_features.checked_mul(t.n_actions) != Some(t.weights.len()) {
                return Err(PolicyError::Corrupt(format!(
                    "table {i} is {} x {} but holds {} weights",
                    t.n_features,
                    t.n_actions,
                    t.weights.len()
                )));
            }
            if t.weights.iter().any(|w| !w.is_finite()) {
                return Err(PolicyError::Corrupt("non-finite weight".into()));
            }
        }
        Ok(self)
    }
}

/// Decodes and checks a snapshot.
pub fn decode_snapshot(bytes: &[u8]) -> Result<(PolicyFile, RunState), PolicyError> {
    let s: Snapshot = SNAPSHOT.decode(bytes)?;
    Ok((s.policy.checked()?, s.run))
}
