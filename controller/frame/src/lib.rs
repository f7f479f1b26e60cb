//! One framing and checksum for every file and saved state naodrl writes: policy files,
//! learner snapshots, FMU states and runner checkpoints. Each is a serde value encoded with
//! postcard inside the same frame, so none of them carries a hand-written reader:
//!
//! ```text
//! offset  size  field
//! 0       8     magic: names the format
//! 8       4     format version, u32 little-endian
//! 12      8     payload length P, u64 little-endian
//! 20      P     payload: the value, postcard-encoded
//! 20+P    4     CRC-32 (IEEE) of bytes [0, 20+P), u32 little-endian
//! ```
//!
//! The header is fixed-width so that a reader learns the version before it decodes the
//! payload (and can hand an older file to a legacy reader). Decoding never panics: a short,
//! corrupt, foreign or newer input gives a [`FrameError`] that names the format.
//!
//! `drl` imports nothing of ours but this crate and `shortest`: it is a generic utility with no naodrl types,
//! depending only on serde, postcard, crc32fast and thiserror.

use serde::de::DeserializeOwned;
use serde::Serialize;
use thiserror::Error;

/// Bytes before the payload.
pub const HEADER: usize = 20;
/// Bytes after the payload (the checksum).
pub const TRAILER: usize = 4;

/// A framed format: its name (for errors), magic and the version this build writes and reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Format {
    /// What the user calls it, e.g. `"policy file"`.
    pub name: &'static str,
    /// The first eight bytes.
    pub magic: [u8; 8],
    /// The version written and read.
    pub version: u32,
}

/// Why bytes are not a value of a [`Format`]. Every message names the format.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum FrameError {
    /// Another kind of file.
    #[error(
        "{format} expected, but the bytes start with \"{}\", not \"{}\"",
        found.escape_ascii(),
        expected.escape_ascii()
    )]
    Magic {
        /// The format expected.
        format: &'static str,
        /// The bytes found where the magic belongs.
        found: Vec<u8>,
        /// The magic expected.
        expected: [u8; 8],
    },
    /// A version this build does not read.
    #[error(
        "{format} version {found}, this build reads version {expected} (written by {} build)",
        if found < expected { "an older" } else { "a newer" }
    )]
    Version {
        /// The format.
        format: &'static str,
        /// Version found.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// Shorter than its header or its stated length.
    #[error("{format} truncated: {len} bytes, needs {needed}")]
    Truncated {
        /// The format.
        format: &'static str,
        /// Bytes given.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// The checksum does not match the contents.
    #[error("{format} is corrupt: checksum {stored:#010x} stored, {computed:#010x} computed")]
    Checksum {
        /// The format.
        format: &'static str,
        /// Stored checksum.
        stored: u32,
        /// Checksum of the bytes.
        computed: u32,
    },
    /// Bytes after the frame, or after the value inside the payload.
    #[error("{format}: {count} trailing bytes")]
    Trailing {
        /// The format.
        format: &'static str,
        /// How many.
        count: usize,
    },
    /// A well-framed payload that is not a value of the expected type.
    #[error("{format}: the contents do not decode: {source}")]
    Decode {
        /// The format.
        format: &'static str,
        /// What postcard said.
        #[source]
        source: postcard::Error,
    },
}

impl FrameError {
    /// The name of the format the error is about.
    pub fn format(&self) -> &'static str {
        match self {
            FrameError::Magic { format, .. }
            | FrameError::Version { format, .. }
            | FrameError::Truncated { format, .. }
            | FrameError::Checksum { format, .. }
            | FrameError::Trailing { format, .. }
            | FrameError::Decode { format, .. } => format,
        }
    }
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

impl Format {
    /// `value` in this format's frame.
    ///
    /// # Panics
    /// Only for a type postcard cannot write (a sequence of unknown length, `serialize_any`):
    /// a programming error that any round-trip test shows, never a matter of the data.
    pub fn encode<T: Serialize + ?Sized>(&self, value: &T) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER + 64);
        out.extend_from_slice(&self.magic);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&[0; 8]);
        let mut out = postcard::to_extend(value, out)
            .unwrap_or_else(|e| panic!("{}: a value postcard cannot write: {e}", self.name));
        let len = (out.len() - HEADER) as u64;
        out[12..HEADER].copy_from_slice(&len.to_le_bytes());
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// The payload of a frame of this format, checked (magic, version, length, checksum).
    pub fn payload<'a>(&self, bytes: &'a [u8]) -> Result<&'a [u8], FrameError> {
        let format = self.name;
        let truncated = |needed| FrameError::Truncated {
            format,
            len: bytes.len(),
            needed,
        };
        let head = &bytes[..bytes.len().min(8)];
        if head != &self.magic[..head.len()] {
            return Err(FrameError::Magic {
                format,
                found: head.to_vec(),
                expected: self.magic,
            });
        }
        if bytes.len() < HEADER + TRAILER {
            return Err(truncated(HEADER + TRAILER));
        }
        let version = u32_at(bytes, 8);
        if version != self.version {
            return Err(FrameError::Version {
                format,
                found: version,
                expected: self.version,
            });
        }
        let len = u64::from_le_bytes(bytes[12..HEADER].try_into().expect("8 bytes"));
        let needed = usize::try_from(len)
            .ok()
            .and_then(|l| l.checked_add(HEADER + TRAILER))
            .ok_or(truncated(usize::MAX))?;
        if bytes.len() < needed {
            return Err(truncated(needed));
        }
        let end = needed - TRAILER;
        let (stored, computed) = (u32_at(bytes, end), crc32fast::hash(&bytes[..end]));
        if stored != computed {
            return Err(FrameError::Checksum {
                format,
                stored,
                computed,
            });
        }
        if bytes.len() > needed {
            return Err(FrameError::Trailing {
                format,
                count: bytes.len() - needed,
            });
        }
        Ok(&bytes[HEADER..end])
    }

    /// The value in a frame of this format.
    pub fn decode<T: DeserializeOwned>(&self, bytes: &[u8]) -> Result<T, FrameError> {
        let payload = self.payload(bytes)?;
        let (value, rest) =
            postcard::take_from_bytes(payload).map_err(|source| FrameError::Decode {
                format: self.name,
                source,
            })?;
        if !rest.is_empty() {
            return Err(FrameError::Trailing {
                format: self.name,
                count: rest.len(),
            });
        }
        Ok(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    const TEST: Format = Format {
        name: "test file",
        magic: *b"NAODRLTF",
        version: 3,
    };

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Value {
        n: u64,
        xs: Vec<f64>,
        label: String,
        pos: u128,
    }

    fn value() -> Value {
        Value {
            n: 7,
            xs: vec![0.1, -2.5e-300, f64::MAX],
            label: "déjà vu".into(),
            pos: u128::MAX - 3,
        }
    }

    fn err(bytes: &[u8]) -> FrameError {
        let e = TEST.decode::<Value>(bytes).unwrap_err();
        assert_eq!(e.format(), "test file");
        assert!(e.to_string().contains("test file"), "{e}");
        e
    }

    #[test]
    fn a_value_round_trips_bit_for_bit() {
        let bytes = TEST.encode(&value());
        assert_eq!(&bytes[..8], b"NAODRLTF");
        assert_eq!(TEST.decode::<Value>(&bytes).unwrap(), value());
    }

    #[test]
    fn every_corruption_is_refused_with_the_format_named() {
        let bytes = TEST.encode(&value());
        for at in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[at] ^= 0x04;
            err(&bad);
        }
        for len in 0..bytes.len() {
            let e = err(&bytes[..len]);
            assert!(
                matches!(e, FrameError::Truncated { .. } | FrameError::Magic { .. }),
                "{len}: {e}"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(matches!(
            err(&longer),
            FrameError::Trailing { count: 1, .. }
        ));
        let mut newer = bytes.clone();
        newer[8] = 4;
        let e = err(&newer);
        assert!(matches!(
            e,
            FrameError::Version {
                found: 4,
                expected: 3,
                ..
            }
        ));
        assert!(e.to_string().contains("version 4"), "{e}");
        let e = err(b"PK\x03\x04 a zip, not ours");
        assert!(matches!(e, FrameError::Magic { .. }));
        assert!(e.to_string().contains("NAODRLTF"), "{e}");
        let mut huge = bytes.clone();
        huge[12..20].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(matches!(err(&huge), FrameError::Truncated { .. }));
    }

    #[test]
    fn a_frame_of_another_type_is_a_decode_error_or_trailing_bytes() {
        assert!(matches!(
            err(&TEST.encode(&(1u8, 2u8))),
            FrameError::Decode { .. }
        ));
        let mut extra = TEST.encode(&(value(), 9u8));
        let e = TEST.decode::<Value>(&extra).unwrap_err();
        assert!(matches!(e, FrameError::Trailing { count: 1, .. }), "{e}");
        extra.truncate(3);
        err(&extra);
    }
}
