use super::{LcmError, MAX_LEN};

/// A value with an LCM encoding: a primitive, a fixed-size array, or a generated struct
/// (its members without a fingerprint, as LCM nests types).
pub trait LcmValue: Sized {
    /// Writes the value; `what` names the member in errors.
    fn put(&self, what: &'static str, w: &mut LcmWriter) -> Result<(), LcmError>;
    /// Reads a value.
    fn get(r: &mut LcmReader<'_>) -> Result<Self, LcmError>;
}

/// The integer types a length member may have.
pub trait LcmLength: LcmValue + Copy + Into<i64> + TryFrom<usize> {
    /// The longest array it can size here: its own maximum or [`MAX_LEN`].
    const MAX: usize;
}

macro_rules! numbers {
    ($($t:ty),*) => {$(
        impl LcmValue for $t {
            fn put(&self, _what: &'static str, w: &mut LcmWriter) -> Result<(), LcmError> {
                w.buf.extend_from_slice(&self.to_be_bytes());
                Ok(())
            }

            fn get(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
                r.take().map(<$t>::from_be_bytes)
            }
        }
    )*};
}

// Big-endian two's complement and IEEE 754, `byte` as `u8`.
numbers!(i8, i16, i32, i64, u8, f32, f64);

macro_rules! lengths {
    ($($t:ty),*) => {$(
        impl LcmLength for $t {
            const MAX: usize = if (<$t>::MAX as u64) < MAX_LEN as u64 {
                <$t>::MAX as usize
            } else {
                MAX_LEN
            };
        }
    )*};
}

lengths!(i8, i16, i32, i64);

/// One byte, 0 or 1; other values are refused when read.
impl LcmValue for bool {
    fn put(&self, _what: &'static str, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.buf.push(u8::from(*self));
        Ok(())
    }

    fn get(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        let offset = r.pos;
        match r.take::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(LcmError::Bool { offset, value }),
        }
    }
}

/// An `int32` length that counts the terminating NUL, the UTF-8 bytes, the NUL.
impl LcmValue for String {
    fn put(&self, what: &'static str, w: &mut LcmWriter) -> Result<(), LcmError> {
        let len: i32 = length(what, self.len() + 1)?;
        len.put(what, w)?;
        w.buf.extend_from_slice(self.as_bytes());
        w.buf.push(0);
        Ok(())
    }

    fn get(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        let offset = r.pos;
        let (_, n) = r.get_len::<i32>(1)?;
        if n == 0 {
            return Err(LcmError::MissingNul { offset });
        }
        let bytes = r.take_slice(n)?;
        let (body, nul) = bytes.split_at(n - 1);
        if nul != [0] {
            return Err(LcmError::MissingNul { offset });
        }
        std::str::from_utf8(body)
            .map(str::to_owned)
            .map_err(|_| LcmError::Utf8 { offset })
    }
}

/// A fixed dimension: the elements in order, no prefix.
impl<T: LcmValue + Default, const N: usize> LcmValue for [T; N] {
    fn put(&self, what: &'static str, w: &mut LcmWriter) -> Result<(), LcmError> {
        w.put_all(what, self)
    }

    fn get(r: &mut LcmReader<'_>) -> Result<Self, LcmError> {
        r.get_array(T::get)
    }
}

/// The value of the length member `what` for an array of `len` elements.
pub fn length<T: LcmLength>(what: &'static str, len: usize) -> Result<T, LcmError> {
    let too_long = LcmError::TooLong {
        what,
        len,
        max: T::MAX,
    };
    if len > T::MAX {
        return Err(too_long);
    }
    T::try_from(len).map_err(|_| too_long)
}

/// Fails unless the array `what` has the `len` elements its length member `size` says.
pub fn check_len<T: LcmLength>(what: &'static str, len: usize, size: T) -> Result<(), LcmError> {
    let expected: i64 = size.into();
    if i64::try_from(len) == Ok(expected) {
        Ok(())
    } else {
        Err(LcmError::LengthMismatch {
            what,
            len,
            expected,
        })
    }
}

/// Appends LCM-encoded values to a byte vector.
#[derive(Debug, Default, Clone)]
pub struct LcmWriter {
    buf: Vec<u8>,
}

impl LcmWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }

    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Writes a raw `u64` (the fingerprint).
    pub fn put_u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }

    /// Writes the member `what`.
    pub fn put<T: LcmValue>(&mut self, what: &'static str, v: &T) -> Result<(), LcmError> {
        v.put(what, self)
    }

    /// Writes the elements of the array `what` (no prefix: its length is another member).
    pub fn put_all<T: LcmValue>(&mut self, what: &'static str, v: &[T]) -> Result<(), LcmError> {
        v.iter().try_for_each(|x| x.put(what, self))
    }
}

/// How deep structs may nest in a buffer: a type that holds itself through an array could
/// otherwise make a corrupt buffer recurse until the stack overflows.
pub const MAX_DEPTH: usize = 64;

/// Reads LCM-encoded values from a byte slice, checking every length.
#[derive(Debug, Clone)]
pub struct LcmReader<'a> {
    buf: &'a [u8],
    pos: usize,
    depth: usize,
}

impl<'a> LcmReader<'a> {
    /// A reader at the start of `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self {
            buf,
            pos: 0,
            depth: 0,
        }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Fails unless every byte has been read.
    pub fn finish(&self) -> Result<(), LcmError> {
        match self.remaining() {
            0 => Ok(()),
            extra => Err(LcmError::Trailing { extra }),
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], LcmError> {
        let bytes = self.take_slice(N)?;
        let mut out = [0u8; N];
        out.copy_from_slice(bytes);
        Ok(out)
    }

    fn take_slice(&mut self, n: usize) -> Result<&'a [u8], LcmError> {
        let available = self.remaining();
        if n > available {
            return Err(LcmError::Truncated {
                offset: self.pos,
                needed: n,
                available,
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Reads a raw `u64` (the fingerprint).
    pub fn get_u64(&mut self) -> Result<u64, LcmError> {
        self.take().map(u64::from_be_bytes)
    }

    /// Reads a member.
    pub fn get<T: LcmValue>(&mut self) -> Result<T, LcmError> {
        T::get(self)
    }

    /// Reads a length member and its value as a length, checked against [`MAX_LEN`] and,
    /// for arrays of elements of at least `elem_size` bytes, against the rest of the buffer.
    pub fn get_len<T: LcmLength>(&mut self, elem_size: usize) -> Result<(T, usize), LcmError> {
        let offset = self.pos;
        let v = T::get(self)?;
        let len: i64 = v.into();
        let max = match elem_size {
            0 => MAX_LEN,
            size => MAX_LEN.min(self.remaining() / size),
        };
        match usize::try_from(len) {
            Ok(n) if n <= max => Ok((v, n)),
            _ => Err(LcmError::Length { offset, len, max }),
        }
    }

    /// Reads a nested struct with `f`, at most [`MAX_DEPTH`] deep.
    pub fn nested<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, LcmError>,
    ) -> Result<T, LcmError> {
        if self.depth == MAX_DEPTH {
            return Err(LcmError::TooDeep {
                offset: self.pos,
                max: MAX_DEPTH,
            });
        }
        self.depth += 1;
        let v = f(self);
        self.depth -= 1;
        v
    }

    /// Reads `n` elements with `f`.
    pub fn get_vec<T>(
        &mut self,
        n: usize,
        mut f: impl FnMut(&mut Self) -> Result<T, LcmError>,
    ) -> Result<Vec<T>, LcmError> {
        // A zero-sized element can be announced more often than bytes remain.
        let mut out = Vec::with_capacity(n.min(self.remaining()));
        for _ in 0..n {
            out.push(f(self)?);
        }
        Ok(out)
    }

    /// Reads `N` elements with `f`.
    pub fn get_array<T: Default, const N: usize>(
        &mut self,
        mut f: impl FnMut(&mut Self) -> Result<T, LcmError>,
    ) -> Result<[T; N], LcmError> {
        let mut out: [T; N] = std::array::from_fn(|_| T::default());
        for x in &mut out {
            *x = f(self)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes_of<T: LcmValue>(v: &T) -> Vec<u8> {
        let mut w = LcmWriter::new();
        w.put("v", v).unwrap();
        w.into_bytes()
    }

    #[test]
    fn string_layout_counts_the_nul() {
        assert_eq!(bytes_of(&"ab".to_owned()), [0, 0, 0, 3, b'a', b'b', 0]);
    }

    #[test]
    fn numbers_are_big_endian() {
        assert_eq!(bytes_of(&-2i32), [0xff, 0xff, 0xff, 0xfe]);
        assert_eq!(
            bytes_of(&0x0102_0304_0506_0708i64),
            [1, 2, 3, 4, 5, 6, 7, 8]
        );
        assert_eq!(bytes_of(&-2i16), [0xff, 0xfe]);
        assert_eq!(bytes_of(&-2i8), [0xfe]);
        assert_eq!(bytes_of(&200u8), [200]);
        assert_eq!(bytes_of(&1.0f64), [0x3f, 0xf0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(bytes_of(&1.0f32), [0x3f, 0x80, 0, 0]);
        assert_eq!(bytes_of(&[true, false]), [1, 0]);
    }

    #[test]
    fn bad_strings_are_errors() {
        let read = |b: &[u8]| LcmReader::new(b).get::<String>();
        // No NUL at the end.
        assert_eq!(
            read(&[0, 0, 0, 2, b'a', b'b']),
            Err(LcmError::MissingNul { offset: 0 })
        );
        // Zero length: not even a NUL.
        assert_eq!(read(&[0, 0, 0, 0]), Err(LcmError::MissingNul { offset: 0 }));
        // Negative length.
        assert!(matches!(
            read(&[0xff, 0xff, 0xff, 0xff, 0]),
            Err(LcmError::Length { len: -1, .. })
        ));
        // Longer than the buffer.
        assert!(matches!(
            read(&[0x7f, 0xff, 0xff, 0xff, 0]),
            Err(LcmError::Length { .. })
        ));
        // Invalid UTF-8.
        assert_eq!(
            read(&[0, 0, 0, 2, 0xff, 0]),
            Err(LcmError::Utf8 { offset: 0 })
        );
    }

    #[test]
    fn array_length_is_checked_against_the_buffer() {
        // 2 doubles announced, 8 bytes present: 1 fits, 2 do not.
        let mut bytes = vec![0, 0, 0, 2];
        bytes.extend_from_slice(&[0; 8]);
        let mut r = LcmReader::new(&bytes);
        assert!(matches!(
            r.get_len::<i32>(8),
            Err(LcmError::Length { len: 2, max: 1, .. })
        ));
        // Elements of no fixed size are bounded by MAX_LEN alone.
        let mut r = LcmReader::new(&bytes);
        assert_eq!(r.get_len::<i32>(0), Ok((2, 2)));
    }

    #[test]
    fn lengths_fit_their_member_type() {
        assert_eq!(length::<i8>("n", 127), Ok(127i8));
        assert_eq!(
            length::<i8>("n", 128),
            Err(LcmError::TooLong {
                what: "n",
                len: 128,
                max: 127
            })
        );
        assert!(matches!(
            length::<i64>("n", MAX_LEN + 1),
            Err(LcmError::TooLong { max: MAX_LEN, .. })
        ));
        assert_eq!(check_len("a", 3, 3i16), Ok(()));
        assert_eq!(
            check_len("a", 2, 3i16),
            Err(LcmError::LengthMismatch {
                what: "a",
                len: 2,
                expected: 3
            })
        );
    }

    #[test]
    fn booleans_other_than_0_1_are_errors() {
        assert_eq!(
            LcmReader::new(&[2]).get::<bool>(),
            Err(LcmError::Bool {
                offset: 0,
                value: 2
            })
        );
    }
}
