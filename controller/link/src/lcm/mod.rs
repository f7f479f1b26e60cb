//! LCM's wire format: a big-endian writer and a bounds-checked reader.
//!
//! An encoded message is the 8-byte fingerprint of its type followed by its members in
//! declaration order. Integers are big-endian two's complement, `boolean` is one byte (0 or 1),
//! a string is an `int32` length that counts the terminating NUL, then the bytes and the NUL;
//! an array carries no prefix of its own: its length is a constant or an earlier member.
//!
//! The message types and their codecs are generated from the `.lcm` files by `build.rs`
//! (`controller/link/lcmgen`); this module is what the generated code calls.
//!
//! The reader never panics: every read checks the remaining length first, and every length
//! read from the wire is checked against the buffer and against [`MAX_LEN`] before anything is
//! allocated.

mod codec;
mod error;

pub use codec::{check_len, length, LcmLength, LcmReader, LcmValue, LcmWriter, MAX_DEPTH};
pub use error::LcmError;

/// The largest string (bytes, NUL included) or array (elements) the codec accepts, so that a
/// corrupted length can never ask for a huge allocation.
pub const MAX_LEN: usize = 1 << 20;

/// A message type with an LCM definition in `controller/link/lcm/`.
pub trait LcmMessage: Sized {
    /// The LCM type name, `package.struct`, e.g. `naodrl.robot_state_t`.
    const TYPE_NAME: &'static str;
    /// The fingerprint that leads every encoded message, as lcm-gen computes it (the
    /// generator computes it at build time).
    const FINGERPRINT: u64;

    /// Writes the members (not the fingerprint).
    fn encode_members(&self, w: &mut LcmWriter) -> Result<(), LcmError>;
    /// Reads the members (not the fingerprint).
    fn decode_members(r: &mut LcmReader<'_>) -> Result<Self, LcmError>;

    /// Encodes the message, fingerprint first.
    fn encode(&self) -> Result<Vec<u8>, LcmError> {
        let mut w = LcmWriter::new();
        w.put_u64(Self::FINGERPRINT);
        self.encode_members(&mut w)?;
        Ok(w.into_bytes())
    }

    /// Decodes a whole buffer: the fingerprint must match and no byte may be left over.
    fn decode(bytes: &[u8]) -> Result<Self, LcmError> {
        let mut r = LcmReader::new(bytes);
        let found = r.get_u64()?;
        if found != Self::FINGERPRINT {
            return Err(LcmError::Fingerprint {
                type_name: Self::TYPE_NAME,
                expected: Self::FINGERPRINT,
                found,
            });
        }
        let msg = Self::decode_members(&mut r)?;
        r.finish()?;
        Ok(msg)
    }
}
