//! Policy files and snapshots: a small checked binary format.
//!
//! Layout (all integers and floats little-endian):
//!
//! ```text
//! offset  size  field
//! 0       8     magic: b"NAODRLPF" (policy) or b"NAODRLSS" (snapshot)
//! 8       4     format version, u32 (currently 3; a version 2 policy reads as it is, the
//!               configuration's newer settings at their defaults; version 2 snapshots lack
//!               the step factor and version 1 files the draw sharing, exploration rule, NeASh
//!               and raw-trace settings and the pending set's `norm`: both are refused)
//! 12      8     body length B, u64
//! 20      B     body
//! 20+B    8     FNV-1a 64 of bytes [0, 20+B), u64
//!
//! body (policy and snapshot):
//!   u32 L, then L bytes: the ControllerConfig as JSON (UTF-8)
//!   u64 episode (the schedule state)
//!   u32 T tables, each: u32 n_features, u32 n_actions, n_features*n_actions f64 weights
//!       (feature-major: row j = the n_actions weights of feature j)
//! snapshot body, after that:
//!   u8 learning, u8 pending, u64 rejected steps, u64 learning updates
//!   32 bytes ChaCha8 seed, u64 stream, u128 word position
//!   per table: u32 pending action, u32 n, n x (u32 feature, f64 phi) pending features,
//!              f64 norm of the pending features (their raw sum), f64 step factor,
//!              u32 m, m x (u32 feature, u32 action, f64 value) traces
//! ```
//!
//! FNV-1a changes its value on any change of a single byte, so a bit flip anywhere is
//! caught. Decoding never panics: a short, corrupt, foreign or newer file gives a
//! [`PolicyError`].

use thiserror::Error;

use crate::config::ControllerConfig;

/// Magic of a policy file.
pub const POLICY_MAGIC: [u8; 8] = *b"NAODRLPF";
/// Magic of a snapshot.
pub const SNAPSHOT_MAGIC: [u8; 8] = *b"NAODRLSS";
/// Format version written and read.
pub const FORMAT_VERSION: u32 = 3;
/// The oldest policy (not snapshot) format still read: its layout is this one's.
pub const OLDEST_POLICY_VERSION: u32 = 2;
const HEADER: usize = 20;

/// Why a policy file or snapshot cannot be used.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// Shorter than its header or its stated length.
    #[error("truncated: {len} bytes, needs {needed}")]
    Truncated {
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// Not a naodrl file of the expected kind.
    #[error(
        "not a naodrl policy or snapshot: it starts with \"{}\", expected \"{}\"",
        found.escape_ascii(),
        expected.escape_ascii()
    )]
    Magic {
        /// Magic found.
        found: [u8; 8],
        /// Magic expected.
        expected: [u8; 8],
    },
    /// A format version this build does not read.
    #[error(
        "format version {found}, this build reads {FORMAT_VERSION} only (a file of an older \
         naodrl: learn or export it again)"
    )]
    Version {
        /// Version found.
        found: u32,
    },
    /// The checksum does not match the contents.
    #[error("checksum mismatch: stored {stored:#018x}, computed {computed:#018x}")]
    Checksum {
        /// Stored checksum.
        stored: u64,
        /// Checksum of the bytes.
        computed: u64,
    },
    /// The embedded configuration does not parse or does not validate.
    #[error("configuration: {0}")]
    Config(String),
    /// The tables do not have this controller's shapes.
    #[error("shape mismatch: {what}")]
    Shape {
        /// What differs.
        what: String,
    },
    /// Well-formed header and checksum but inconsistent contents.
    #[error("corrupt contents: {0}")]
    Corrupt(String),
    /// Reading or writing the file failed.
    #[error("i/o: {0}")]
    Io(#[source] std::io::Error),
}

/// One learner's weight table.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Features (rows).
    pub n_features: usize,
    /// Actions (columns).
    pub n_actions: usize,
    /// Feature-major weights.
    pub weights: Vec<f64>,
}

/// A decoded policy file.
#[derive(Clone, Debug, PartialEq)]
pub struct PolicyFile {
    /// The configuration it was trained with.
    pub config: ControllerConfig,
    /// Episodes completed when it was written.
    pub episode: u64,
    /// One table per learner.
    pub tables: Vec<Table>,
}

/// Pending pair and traces of one learner.
#[derive(Clone, Debug, PartialEq)]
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
#[derive(Clone, Debug, PartialEq)]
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

/// FNV-1a, 64 bits.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn write_body(
    out: &mut Vec<u8>,
    config: &ControllerConfig,
    episode: u64,
    tables: &[&[f64]],
    shapes: &[(usize, usize)],
) {
    let json = serde_json::to_vec(config).expect("a validated config serializes");
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&episode.to_le_bytes());
    out.extend_from_slice(&(tables.len() as u32).to_le_bytes());
    for (w, &(nf, na)) in tables.iter().zip(shapes) {
        out.extend_from_slice(&(nf as u32).to_le_bytes());
        out.extend_from_slice(&(na as u32).to_le_bytes());
        out.reserve(w.len() * 8);
        for v in w.iter() {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
}

fn shapes(config: &ControllerConfig, tables: &[&[f64]]) -> Vec<(usize, usize)> {
    match (&config.crl, config.scheme) {
        (Some(c), crate::Scheme::Crl) => {
            let nf = c.features.n_features().unwrap_or(0);
            vec![(nf, tables[0].len() / nf.max(1))]
        }
        _ => config
            .agents
            .iter()
            .map(|a| (a.features.n_features().unwrap_or(0), a.actions.count))
            .collect(),
    }
}

fn frame(magic: [u8; 8], body: Vec<u8>) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + body.len() + 8);
    out.extend_from_slice(&magic);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(&body);
    let h = fnv1a64(&out);
    out.extend_from_slice(&h.to_le_bytes());
    out
}

/// Encodes a policy file.
pub fn encode_policy(config: &ControllerConfig, episode: u64, tables: &[&[f64]]) -> Vec<u8> {
    let mut body = Vec::new();
    write_body(&mut body, config, episode, tables, &shapes(config, tables));
    frame(POLICY_MAGIC, body)
}

/// Encodes a snapshot.
pub fn encode_snapshot(
    config: &ControllerConfig,
    episode: u64,
    tables: &[&[f64]],
    s: &RunState,
) -> Vec<u8> {
    let mut b = Vec::new();
    write_body(&mut b, config, episode, tables, &shapes(config, tables));
    b.push(s.learning as u8);
    b.push(s.pending as u8);
    b.extend_from_slice(&s.rejected.to_le_bytes());
    b.extend_from_slice(&s.updates.to_le_bytes());
    b.extend_from_slice(&s.rng_seed);
    b.extend_from_slice(&s.rng_stream.to_le_bytes());
    b.extend_from_slice(&s.rng_word_pos.to_le_bytes());
    for u in &s.units {
        b.extend_from_slice(&u.prev_action.to_le_bytes());
        b.extend_from_slice(&(u.prev_idx.len() as u32).to_le_bytes());
        for (j, p) in u.prev_idx.iter().zip(&u.prev_phi) {
            b.extend_from_slice(&j.to_le_bytes());
            b.extend_from_slice(&p.to_le_bytes());
        }
        b.extend_from_slice(&u.prev_norm.to_le_bytes());
        b.extend_from_slice(&u.step_factor.to_le_bytes());
        b.extend_from_slice(&(u.traces.len() as u32).to_le_bytes());
        for (f, a, v) in &u.traces {
            b.extend_from_slice(&f.to_le_bytes());
            b.extend_from_slice(&a.to_le_bytes());
            b.extend_from_slice(&v.to_le_bytes());
        }
    }
    frame(SNAPSHOT_MAGIC, b)
}

/// A bounds-checked little-endian reader.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], PolicyError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len());
        let end = end.ok_or_else(|| {
            PolicyError::Corrupt(format!("field at {} runs past the body", self.at))
        })?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn arr<const N: usize>(&mut self) -> Result<[u8; N], PolicyError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, PolicyError> {
        Ok(self.arr::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, PolicyError> {
        Ok(u32::from_le_bytes(self.arr()?))
    }
    fn u64(&mut self) -> Result<u64, PolicyError> {
        Ok(u64::from_le_bytes(self.arr()?))
    }
    fn f64(&mut self) -> Result<f64, PolicyError> {
        Ok(f64::from_le_bytes(self.arr()?))
    }
    fn count(&mut self, item: usize) -> Result<usize, PolicyError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(item) > self.b.len() - self.at {
            return Err(PolicyError::Corrupt(format!(
                "count {n} exceeds the remaining bytes"
            )));
        }
        Ok(n)
    }
}

fn unframe(bytes: &[u8], magic: [u8; 8]) -> Result<&[u8], PolicyError> {
    if bytes.len() < 8 {
        return Err(PolicyError::Truncated {
            len: bytes.len(),
            needed: HEADER + 8,
        });
    }
    let found: [u8; 8] = bytes[..8].try_into().expect("8 bytes");
    if found != magic {
        return Err(PolicyError::Magic {
            found,
            expected: magic,
        });
    }
    if bytes.len() < HEADER + 8 {
        return Err(PolicyError::Truncated {
            len: bytes.len(),
            needed: HEADER + 8,
        });
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    let older_policy = magic == POLICY_MAGIC && version == OLDEST_POLICY_VERSION;
    if version != FORMAT_VERSION && !older_policy {
        return Err(PolicyError::Version { found: version });
    }
    let body = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let needed = (body as usize).saturating_add(HEADER + 8);
    if bytes.len() < needed {
        return Err(PolicyError::Truncated {
            len: bytes.len(),
            needed,
        });
    }
    let end = HEADER + body as usize;
    let stored = u64::from_le_bytes(bytes[end..end + 8].try_into().expect("8 bytes"));
    let computed = fnv1a64(&bytes[..end]);
    if stored != computed {
        return Err(PolicyError::Checksum { stored, computed });
    }
    if bytes.len() > needed {
        return Err(PolicyError::Corrupt(format!(
            "{} trailing bytes",
            bytes.len() - needed
        )));
    }
    Ok(&bytes[HEADER..end])
}

fn read_policy(r: &mut Reader) -> Result<PolicyFile, PolicyError> {
    let n = r.count(1)?;
    let config: ControllerConfig =
        serde_json::from_slice(r.take(n)?).map_err(|e| PolicyError::Config(e.to_string()))?;
    config
        .validate()
        .map_err(|e| PolicyError::Config(e.to_string()))?;
    let episode = r.u64()?;
    let t = r.count(8)?;
    let mut tables = Vec::with_capacity(t);
    for _ in 0..t {
        let (nf, na) = (r.u32()? as usize, r.u32()? as usize);
        let len = nf
            .checked_mul(na)
            .filter(|&l| l.saturating_mul(8) <= r.b.len() - r.at);
        let len =
            len.ok_or_else(|| PolicyError::Corrupt(format!("table {nf} x {na} exceeds the file")))?;
        let raw = r.take(len * 8)?;
        let weights: Vec<f64> = raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8")))
            .collect();
        if weights.iter().any(|w| !w.is_finite()) {
            return Err(PolicyError::Corrupt("non-finite weight".into()));
        }
        tables.push(Table {
            n_features: nf,
            n_actions: na,
            weights,
        });
    }
    Ok(PolicyFile {
        config,
        episode,
        tables,
    })
}

impl PolicyFile {
    /// Decodes and checks a policy file.
    pub fn decode(bytes: &[u8]) -> Result<PolicyFile, PolicyError> {
        let body = unframe(bytes, POLICY_MAGIC)?;
        let mut r = Reader { b: body, at: 0 };
        let p = read_policy(&mut r)?;
        if r.at != body.len() {
            return Err(PolicyError::Corrupt("bytes after the last table".into()));
        }
        Ok(p)
    }
}

/// Decodes and checks a snapshot.
pub fn decode_snapshot(bytes: &[u8]) -> Result<(PolicyFile, RunState), PolicyError> {
    let body = unframe(bytes, SNAPSHOT_MAGIC)?;
    let mut r = Reader { b: body, at: 0 };
    let p = read_policy(&mut r)?;
    let learning = r.u8()? != 0;
    let pending = r.u8()? != 0;
    let rejected = r.u64()?;
    let updates = r.u64()?;
    let rng_seed = r.arr::<32>()?;
    let rng_stream = r.u64()?;
    let rng_word_pos = u128::from_le_bytes(r.arr()?);
    let mut units = Vec::with_capacity(p.tables.len());
    for _ in 0..p.tables.len() {
        let prev_action = r.u32()?;
        let n = r.count(12)?;
        let (mut prev_idx, mut prev_phi) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            prev_idx.push(r.u32()?);
            prev_phi.push(r.f64()?);
        }
        let prev_norm = r.f64()?;
        let step_factor = r.f64()?;
        let m = r.count(16)?;
        let mut traces = Vec::with_capacity(m);
        for _ in 0..m {
            traces.push((r.u32()?, r.u32()?, r.f64()?));
        }
        units.push(UnitState {
            prev_action,
            prev_idx,
            prev_phi,
            prev_norm,
            step_factor,
            traces,
        });
    }
    if r.at != body.len() {
        return Err(PolicyError::Corrupt("bytes after the run state".into()));
    }
    Ok((
        p,
        RunState {
            learning,
            pending,
            rejected,
            updates,
            rng_seed,
            rng_stream,
            rng_word_pos,
            units,
        },
    ))
}
