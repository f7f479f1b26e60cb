use thiserror::Error;

/// Why an LCM buffer could not be decoded (or a message could not be encoded).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum LcmError {
    /// The buffer ended before a member could be read.
    #[error("truncated at byte {offset}: {needed} more bytes needed, {available} available")]
    Truncated {
        /// Where the read started.
        offset: usize,
        /// Bytes the read needed.
        needed: usize,
        /// Bytes left in the buffer.
        available: usize,
    },
    /// The leading fingerprint is not the one of the expected type.
    #[error("fingerprint {found:#018x} is not {type_name}'s {expected:#018x}")]
    Fingerprint {
        /// The expected LCM type.
        type_name: &'static str,
        /// Its fingerprint.
        expected: u64,
        /// The fingerprint in the buffer.
        found: u64,
    },
    /// A string or array length is negative, larger than the buffer or than the sane maximum.
    #[error("length {len} at byte {offset} out of bounds (max {max})")]
    Length {
        /// Where the length starts.
        offset: usize,
        /// The length read (elements for arrays, bytes for strings).
        len: i64,
        /// The bound it broke.
        max: usize,
    },
    /// A string does not end with NUL.
    #[error("string at byte {offset} lacks its terminating NUL")]
    MissingNul {
        /// Where the string's length starts.
        offset: usize,
    },
    /// A string is not valid UTF-8.
    #[error("string at byte {offset} is not valid UTF-8")]
    Utf8 {
        /// Where the string's length starts.
        offset: usize,
    },
    /// A boolean byte other than 0 or 1.
    #[error("boolean at byte {offset} is {value}, not 0 or 1")]
    Bool {
        /// Where the byte is.
        offset: usize,
        /// Its value.
        value: u8,
    },
    /// An array's length is not what its length member says (arrays that share one).
    #[error("{what} has {len} elements, its length member says {expected}")]
    LengthMismatch {
        /// Which member.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length member's value.
        expected: i64,
    },
    /// Structs nest deeper than [`super::MAX_DEPTH`].
    #[error("struct at byte {offset} nested more than {max} deep")]
    TooDeep {
        /// Where the struct starts.
        offset: usize,
        /// The deepest nesting read.
        max: usize,
    },
    /// Bytes remain after the last member.
    #[error("{extra} bytes left after the message")]
    Trailing {
        /// How many.
        extra: usize,
    },
    /// A string or array is too long to encode (longer than [`super::MAX_LEN`]).
    #[error("{what} has length {len}, more than the maximum {max}")]
    TooLong {
        /// Which member.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The maximum.
        max: usize,
    },
}
