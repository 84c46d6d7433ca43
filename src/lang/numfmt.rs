//! How numbers are written for people and files: the shortest text that parses back to
//! the same `f64` (bit for bit), plain decimals in the everyday range and scientific
//! notation outside it (`0.005`, `2.0000000000000004`, `1e-300`, `1e300`), never a
//! 300-digit decimal.

use std::fmt;

/// Plain decimals are used for magnitudes in `[PLAIN_MIN, PLAIN_MAX)` (and zero).
const PLAIN_MIN: f64 = 1e-4;
const PLAIN_MAX: f64 = 1e15;

/// A number displayed in its shortest round-trip form: `format!("{}", Num(x))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_nan() {
            f.write_str("NaN")
        } else if x.is_infinite() {
            f.write_str(if x > 0.0 { "inf" } else { "-inf" })
        } else if x == 0.0 || (PLAIN_MIN..PLAIN_MAX).contains(&x.abs()) {
            // `Display` for f64 prints the shortest digits that round-trip.
            write!(f, "{x}")
        } else {
            // So does `LowerExp`: `1e300`, `1.5e-7`.
            write!(f, "{x:e}")
        }
    }
}

/// [`Num`] as a `String`.
pub fn num(x: f64) -> String {
    Num(x).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_round_trip() {
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(0.005), "0.005");
        assert_eq!(num(2.0000000000000004), "2.0000000000000004");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "-0");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-1.5e-7), "-1.5e-7");
        assert_eq!(num(1e15), "1e15");
        assert_eq!(num(123456789012345.0), "123456789012345");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(f64::NEG_INFINITY), "-inf");
        // Arbitrary bit patterns (xorshift), every magnitude and subnormals included.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if !x.is_finite() {
                continue;
            }
            let s = num(x);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        for s in ["inf", "-inf", "NaN"] {
            let x: f64 = s.parse().unwrap();
            assert_eq!(num(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }
}
