use super::{LcmError, MAX_LEN};

/// Appends LCM-encoded values to a byte vector (big-endian).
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

    /// Writes an `int64_t`.
    pub fn put_i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }

    /// Writes an `int32_t`.
    pub fn put_i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }

    /// Writes a `double`.
    pub fn put_f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_be_bytes());
    }

    /// Writes a `boolean` (one byte, 0 or 1).
    pub fn put_bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// Writes a `string`: `int32` length counting the NUL, the bytes, the NUL.
    pub fn put_str(&mut self, what: &'static str, s: &str) -> Result<(), LcmError> {
        let len = s.len() + 1;
        if len > MAX_LEN {
            return Err(LcmError::TooLong {
                what,
                len,
                max: MAX_LEN,
            });
        }
        // len <= MAX_LEN < i32::MAX, so the cast is exact.
        self.put_i32(len as i32);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        Ok(())
    }

    /// Writes the `int32` length member that sizes a later array.
    pub fn put_len(&mut self, what: &'static str, len: usize) -> Result<(), LcmError> {
        if len > MAX_LEN {
            return Err(LcmError::TooLong {
                what,
                len,
                max: MAX_LEN,
            });
        }
        self.put_i32(len as i32);
        Ok(())
    }

    /// Writes the elements of a `double` array (no prefix).
    pub fn put_f64s(&mut self, v: &[f64]) {
        for x in v {
            self.put_f64(*x);
        }
    }
}

/// Reads LCM-encoded values from a byte slice, checking every length.
#[derive(Debug, Clone)]
pub struct LcmReader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> LcmReader<'a> {
    /// A reader at the start of `buf`.
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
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
        self.take::<8>().map(u64::from_be_bytes)
    }

    /// Reads an `int64_t`.
    pub fn get_i64(&mut self) -> Result<i64, LcmError> {
        self.take::<8>().map(i64::from_be_bytes)
    }

    /// Reads an `int32_t`.
    pub fn get_i32(&mut self) -> Result<i32, LcmError> {
        self.take::<4>().map(i32::from_be_bytes)
    }

    /// Reads a `double`.
    pub fn get_f64(&mut self) -> Result<f64, LcmError> {
        self.take::<8>()
            .map(|b| f64::from_bits(u64::from_be_bytes(b)))
    }

    /// Reads a `boolean`; only 0 and 1 are accepted.
    pub fn get_bool(&mut self) -> Result<bool, LcmError> {
        let offset = self.pos;
        match self.take::<1>()?[0] {
            0 => Ok(false),
            1 => Ok(true),
            value => Err(LcmError::Bool { offset, value }),
        }
    }

    /// Reads a `string`.
    pub fn get_string(&mut self) -> Result<String, LcmError> {
        let offset = self.pos;
        let len = self.get_i32()?;
        let n = self.check_len(offset, i64::from(len), 1)?;
        if n == 0 {
            return Err(LcmError::MissingNul { offset });
        }
        let bytes = self.take_slice(n)?;
        let (body, nul) = bytes.split_at(n - 1);
        if nul != [0] {
            return Err(LcmError::MissingNul { offset });
        }
        std::str::from_utf8(body)
            .map(str::to_owned)
            .map_err(|_| LcmError::Utf8 { offset })
    }

    /// Reads an `int32_t` member that sizes a later array of elements of `elem_size` bytes,
    /// and checks it against the rest of the buffer and [`MAX_LEN`].
    pub fn get_len(&mut self, elem_size: usize) -> Result<usize, LcmError> {
        let offset = self.pos;
        let len = self.get_i32()?;
        self.check_len(offset, i64::from(len), elem_size)
    }

    /// Reads `n` doubles.
    pub fn get_f64s(&mut self, n: usize) -> Result<Vec<f64>, LcmError> {
        let bytes = self.take_slice(n.saturating_mul(8))?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| {
                let mut b = [0u8; 8];
                b.copy_from_slice(c);
                f64::from_bits(u64::from_be_bytes(b))
            })
            .collect())
    }

    /// Reads a fixed-size `double` array.
    pub fn get_f64_array<const N: usize>(&mut self) -> Result<[f64; N], LcmError> {
        let mut out = [0.0; N];
        for x in &mut out {
            *x = self.get_f64()?;
        }
        Ok(out)
    }

    fn check_len(&self, offset: usize, len: i64, elem_size: usize) -> Result<usize, LcmError> {
        let max = MAX_LEN.min(self.remaining() / elem_size.max(1));
        match usize::try_from(len) {
            Ok(n) if n <= max => Ok(n),
            _ => Err(LcmError::Length { offset, len, max }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn string_layout_counts_the_nul() {
        let mut w = LcmWriter::new();
        w.put_str("s", "ab").unwrap();
        assert_eq!(w.into_bytes(), [0, 0, 0, 3, b'a', b'b', 0]);
    }

    #[test]
    fn integers_are_big_endian() {
        let mut w = LcmWriter::new();
        w.put_i32(-2);
        w.put_i64(0x0102_0304_0506_0708);
        w.put_f64(1.0);
        let b = w.into_bytes();
        assert_eq!(&b[..4], &[0xff, 0xff, 0xff, 0xfe]);
        assert_eq!(&b[4..12], &[1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(&b[12..], &[0x3f, 0xf0, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn bad_strings_are_errors() {
        // No NUL at the end.
        let mut r = LcmReader::new(&[0, 0, 0, 2, b'a', b'b']);
        assert_eq!(r.get_string(), Err(LcmError::MissingNul { offset: 0 }));
        // Zero length: not even a NUL.
        let mut r = LcmReader::new(&[0, 0, 0, 0]);
        assert_eq!(r.get_string(), Err(LcmError::MissingNul { offset: 0 }));
        // Negative length.
        let mut r = LcmReader::new(&[0xff, 0xff, 0xff, 0xff, 0]);
        assert!(matches!(
            r.get_string(),
            Err(LcmError::Length { len: -1, .. })
        ));
        // Longer than the buffer.
        let mut r = LcmReader::new(&[0x7f, 0xff, 0xff, 0xff, 0]);
        assert!(matches!(r.get_string(), Err(LcmError::Length { .. })));
        // Invalid UTF-8.
        let mut r = LcmReader::new(&[0, 0, 0, 2, 0xff, 0]);
        assert_eq!(r.get_string(), Err(LcmError::Utf8 { offset: 0 }));
    }

    #[test]
    fn array_length_is_checked_against_the_buffer() {
        // 2 doubles announced, 8 bytes present: 1 fits, 2 do not.
        let mut bytes = vec![0, 0, 0, 2];
        bytes.extend_from_slice(&[0; 8]);
        let mut r = LcmReader::new(&bytes);
        assert!(matches!(
            r.get_len(8),
            Err(LcmError::Length { len: 2, max: 1, .. })
        ));
    }

    #[test]
    fn booleans_other_than_0_1_are_errors() {
        let mut r = LcmReader::new(&[2]);
        assert_eq!(
            r.get_bool(),
            Err(LcmError::Bool {
                offset: 0,
                value: 2
            })
        );
    }
}
