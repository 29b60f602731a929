//! How values are written in messages: quoted JSON cut to a readable length, numbers
//! plain or in exponent form.

use nalgebra::Vector3;
use serde_json::Value;

/// The longest excerpt of a value quoted in an error message.
const MAX_QUOTE: usize = 80;

/// `value` as compact JSON, cut to a readable length.
pub fn quote(value: &Value) -> String {
    let s = value.to_string();
    if s.chars().count() <= MAX_QUOTE {
        s
    } else {
        let cut: String = s.chars().take(MAX_QUOTE).collect();
        format!("{cut}...")
    }
}

/// A number as written in messages: plain (`6`, `-0.5`, `1.9999999999999998`), or in
/// exponent form when tiny or huge (`1e-12`, `1.5e300`).
pub fn num(v: f64) -> String {
    let tiny = v != 0.0 && v.abs() < 1e-4;
    let huge = v.abs() >= 1e12;
    if tiny || huge {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A 3-vector written as JSON.
pub fn quote_vector(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// `value <= bound`, false for NaN (so `!at_most(..)` refuses NaN as well).
pub fn at_most(value: f64, bound: f64) -> bool {
    value <= bound
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn numbers_in_messages() {
        assert_eq!(num(6.0), "6");
        assert_eq!(num(-0.5), "-0.5");
        assert_eq!(num(1e-12), "1e-12");
        assert_eq!(num(1.5e300), "1.5e300");
        assert_eq!(num(0.0), "0");
    }

    #[test]
    fn long_values_are_cut() {
        let v = json!(vec![1.0; 100]);
        assert!(quote(&v).ends_with("..."));
        assert!(quote(&v).chars().count() <= MAX_QUOTE + 3);
    }
}
