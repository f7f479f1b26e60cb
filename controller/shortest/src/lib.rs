//! Doubles as text: the shortest decimal that reads back to the same double, plainly (`0.25`,
//! `1500`) or with an exponent (`5e-324`, `1e300`), whichever is shorter. The CSVs are written
//! with [`write`]; errors and logs format their numbers with [`Shortest`], so that a bound such
//! as the smallest positive double prints as `5e-324`, where `{}` alone writes 324 digits.
#![deny(missing_docs)]

use std::fmt;

/// `{}` of a double in the form [`write`] gives (padding and alignment flags apply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shortest(pub f64);

impl fmt::Display for Shortest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut text = Vec::with_capacity(32);
        write(&mut text, self.0);
        f.pad(&String::from_utf8_lossy(&text))
    }
}

/// Appends `x` as the shortest decimal that reads back to the same double: the shortest
/// round-trip digits (ryu's, which std's `{}` and `{:e}` also print), placed plainly (`0.25`,
/// `1500`) or with an exponent (`2.2250738585072014e-308`, `1e-7`, `1e300`), whichever is
/// shorter, plainly on a tie. `{}` alone never uses an exponent: the smallest normal double
/// took 326 characters. Zero, infinities and NaN as `{}` writes them. ryu is about five
/// times cheaper than std's formatting, which was half of a simulation's instructions.
pub fn write(line: &mut Vec<u8>, x: f64) {
    if x == 0.0 || !x.is_finite() {
        let text: &[u8] = match x {
            0.0 if x.is_sign_negative() => b"-0",
            0.0 => b"0",
            f64::INFINITY => b"inf",
            f64::NEG_INFINITY => b"-inf",
            _ => b"NaN",
        };
        line.extend_from_slice(text);
        return;
    }
    let mut ryu = ryu::Buffer::new();
    let text = ryu.format_finite(x).as_bytes();
    if let Some((n, e)) = plain_fraction(text) {
        if !may_tie(x, n, e) {
            line.extend_from_slice(text);
            return;
        }
    }
    let mut d = Digits::read(text);
    if may_tie(x, d.n, d.e) {
        d = Digits::read(format!("{x:e}").as_bytes());
    }
    d.write(line);
}

/// Whether two shortest decimals of n digits, the first at 10^e, can be equally near `x`
/// (3155531297364.28125): ryu then takes the even one, std the other, and std's are kept,
/// so that the text stays what earlier versions wrote (the reference trajectories compare
/// text). That needs 16 or 17 digits and an exact decimal of at most 18, so at most 17 - e
/// binary fraction digits; ordinary values have some 50 and never get there.
fn may_tie(x: f64, n: usize, e: i32) -> bool {
    n >= 16 && -lowest_bit(x) <= 17 - e
}

/// ryu's text when it already is the form [`write`] writes, a fraction with one digit or
/// more before the point (`123.45`, `-0.123`; not `0.0123`, `1500.0` nor an exponent form, which
/// can be longer than the other form): its significant digits and the exponent of the first.
fn plain_fraction(text: &[u8]) -> Option<(usize, i32)> {
    let t = text.strip_prefix(b"-").unwrap_or(text);
    if t.contains(&b'e') || t.ends_with(b".0") || t.starts_with(b"0.0") {
        return None;
    }
    let point = t.iter().position(|&b| b == b'.')?;
    Some(match t[0] {
        b'0' => (t.len() - 2, -1),
        _ => (t.len() - 1, point as i32 - 1),
    })
}

/// The power of two of the lowest set bit of a finite, non-zero double (x = odd * 2^p).
fn lowest_bit(x: f64) -> i32 {
    let bits = x.to_bits();
    let (biased, fraction) = (((bits >> 52) & 0x7ff) as i32, bits & ((1 << 52) - 1));
    let (mantissa, p) = match biased {
        0 => (fraction, -1074),
        _ => (fraction | 1 << 52, biased - 1075),
    };
    p + mantissa.trailing_zeros() as i32
}

/// The significant digits of a finite, non-zero double's decimal text and the exponent `e` of
/// the first (x = d.ddd * 10^e).
struct Digits {
    negative: bool,
    all: [u8; 24],
    first: usize,
    n: usize,
    e: i32,
}

impl Digits {
    /// From `[-]123.45`, `[-]0.00123`, `[-]1500.0`, `[-]1e-7` or `[-]1.5e300` (ryu's forms;
    /// std's `{:e}` is the last two).
    fn read(text: &[u8]) -> Digits {
        let (negative, text) = match text.split_first() {
            Some((b'-', rest)) => (true, rest),
            _ => (false, text),
        };
        let (mantissa, mut e) = match text.iter().position(|&b| b == b'e') {
            Some(at) => {
                let (sign, exp) = match &text[at + 1..] {
                    [b'-', exp @ ..] => (-1, exp),
                    exp => (1, exp),
                };
                let exp = exp.iter().fold(0, |e, &d| 10 * e + i32::from(d - b'0'));
                (&text[..at], sign * exp)
            }
            None => (text, 0),
        };
        let mut all = [0u8; 24];
        let (mut len, mut point) = (0, None);
        for &b in mantissa {
            if b == b'.' {
                point = Some(len);
            } else {
                all[len] = b;
                len += 1;
            }
        }
        let first = all[..len].iter().take_while(|&&d| d == b'0').count();
        let trail = all[first..len]
            .iter()
            .rev()
            .take_while(|&&d| d == b'0')
            .count();
        e += point.unwrap_or(len) as i32 - 1 - first as i32;
        Digits {
            negative,
            all,
            first,
            n: len - first - trail,
            e,
        }
    }

    /// Appends the shorter of the plain and the exponent form, the plain one on a tie.
    fn write(&self, line: &mut Vec<u8>) {
        let (digits, e) = (&self.all[self.first..self.first + self.n], self.e);
        let n = self.n as i32;
        // Plain: d.ddd shifted by e; leading "0." and zeros below 1, trailing zeros above.
        let plain = if e >= 0 {
            (e + 1).max(n) + i32::from(n > e + 1)
        } else {
            1 + 1 + (-e - 1) + n
        };
        let mut exp = itoa::Buffer::new();
        let exp = exp.format(e).as_bytes();
        let exponent = n + i32::from(n > 1) + 1 + exp.len() as i32;
        if self.negative {
            line.push(b'-');
        }
        if plain > exponent {
            line.push(digits[0]);
            if n > 1 {
                line.push(b'.');
                line.extend_from_slice(&digits[1..]);
            }
            line.push(b'e');
            line.extend_from_slice(exp);
        } else if e >= 0 {
            let int = (e + 1) as usize;
            if digits.len() > int {
                line.extend_from_slice(&digits[..int]);
                line.push(b'.');
                line.extend_from_slice(&digits[int..]);
            } else {
                line.extend_from_slice(digits);
                line.resize(line.len() + int - digits.len(), b'0');
            }
        } else {
            line.extend_from_slice(b"0.");
            line.resize(line.len() + (-e - 1) as usize, b'0');
            line.extend_from_slice(digits);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{write, Shortest};

    fn text(x: f64) -> String {
        let mut v = b"a,".to_vec();
        write(&mut v, x);
        String::from_utf8(v[2..].to_vec()).unwrap()
    }

    /// The shorter of std's two forms (the plain one on a tie), and always the same double
    /// back.
    #[test]
    fn shortest_text_that_reads_back() {
        let cases = [
            (0.25, "0.25"),
            (1500.0, "1500"),
            (-0.1, "-0.1"),
            (1e-7, "1e-7"),
            (0.001, "1e-3"),
            (0.01, "0.01"),
            (1e-5, "1e-5"),
            (123456.0, "123456"),
            (1e21, "1e21"),
            (1.5e300, "1.5e300"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (-5e-324, "-5e-324"),
            (0.0, "0"),
            (-0.0, "-0"),
            (f64::INFINITY, "inf"),
            // 3155531297364.28125 and 781751276905481.25, halfway between two shortest
            // decimals: std's one, not ryu's even one.
            (100_977_001_515_657.0 / 32.0, "3155531297364.2813"),
            (3_127_005_107_621_925.0 / 4.0, "781751276905481.3"),
        ];
        for (x, want) in cases {
            assert_eq!(text(x), want, "{x:e}");
        }
        assert_eq!(text(f64::NAN), "NaN");
        let check = |x: f64| {
            let t = text(x);
            assert_eq!(t.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{t}");
            let (plain, exp) = (format!("{x}"), format!("{x:e}"));
            let want = if plain.len() <= exp.len() { plain } else { exp };
            assert_eq!(t, want, "{x:e}");
        };
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if x.is_finite() && x != 0.0 {
                check(x);
            }
            // The magnitudes of a simulation's values, where ryu writes its plain forms.
            let m = (bits >> 11) as f64 / (1u64 << 53) as f64;
            check(m * 10f64.powi((bits % 40) as i32 - 12));
            check((bits % 100_000) as f64 - 50_000.0);
            check((bits % 100_000) as f64 / 100.0);
        }
    }

    /// What an error message gets: the extremes in a few characters, padding honoured.
    #[test]
    fn display_is_the_short_form() {
        assert_eq!(Shortest(5e-324).to_string(), "5e-324");
        assert_eq!(Shortest(1e300).to_string(), "1e300");
        assert_eq!(Shortest(f64::MAX).to_string(), "1.7976931348623157e308");
        assert_eq!(Shortest(0.2).to_string(), "0.2");
        assert_eq!(format!("[{:>6}]", Shortest(1.5)), "[   1.5]");
        assert_eq!(
            format!("{}", 5e-324).len(),
            326,
            "std's plain form, for contrast"
        );
    }
}
