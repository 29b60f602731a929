//! How a number is written in a message: plain (`6`, `-0.5`, `1.9999999999999998`), or in
//! exponent form when tiny or huge (`1e-12`, `1.5e300`), always the shortest text that
//! reads back to the same `f64`. Every layer's error messages write their numbers with
//! [`Num`], so that `rtol = 1e-300` is not printed as three hundred zeros.
//!
//! ```
//! use chaplygin_geometry::Num;
//! assert_eq!(Num(0.5).to_string(), "0.5");
//! assert_eq!(Num(1e-300).to_string(), "1e-300");
//! assert_eq!(Num(-2.5e12).to_string(), "-2.5e12");
//! assert_eq!(Num(f64::INFINITY).to_string(), "inf");
//! ```

use std::fmt;

/// Below this magnitude (and above zero) a number is written in exponent form.
const TINY: f64 = 1e-4;
/// From this magnitude on a number is written in exponent form.
const HUGE: f64 = 1e12;

/// A number to be written in a message (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let magnitude = v.abs();
        if (v != 0.0 && magnitude < TINY) || (magnitude >= HUGE && magnitude.is_finite()) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn every_number_reads_back_to_itself() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -0.5,
            1.9999999999999998,
            9.99e-5,
            1e-4,
            0.1 + 0.2,
            999_999_999_999.9,
            1e12,
            1e308,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -1e-300,
        ];
        for v in values {
            let text = Num(v).to_string();
            let back: f64 = text.parse().unwrap_or(f64::NAN);
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {text}");
            assert!(
                text.len() <= 24,
                "{v:e} written as {text} ({} chars)",
                text.len()
            );
        }
    }

    #[test]
    fn non_finite_numbers_are_named() {
        assert_eq!(Num(f64::NAN).to_string(), "NaN");
        assert_eq!(Num(f64::NEG_INFINITY).to_string(), "-inf");
    }
}
