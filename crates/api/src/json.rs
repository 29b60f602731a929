//! Small helpers that read typed values out of a `serde_json::Value` and, on failure,
//! name the field (as a path into the request) and the value.

use crate::error::ApiError;
use nalgebra::{Matrix3, Vector3};
use serde::de::DeserializeOwned;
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

/// Deserializes `value` into `T`; a serde error is reported against `field`.
pub fn parse<T: DeserializeOwned>(value: Value, field: &str) -> Result<T, ApiError> {
    serde_json::from_value(value).map_err(|e| ApiError::invalid(field, e.to_string()))
}

/// A finite number.
pub fn number(value: &Value, field: &str) -> Result<f64, ApiError> {
    match value.as_f64() {
        Some(v) if v.is_finite() => Ok(v),
        _ => Err(ApiError::invalid(
            field,
            format!("expected a finite number, got {}", quote(value)),
        )),
    }
}

/// A finite number `> 0`.
pub fn positive(value: &Value, field: &str) -> Result<f64, ApiError> {
    let v = number(value, field)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ApiError::invalid(field, format!("{} must be > 0", num(v))))
    }
}

/// A boolean.
pub fn boolean(value: &Value, field: &str) -> Result<bool, ApiError> {
    value.as_bool().ok_or_else(|| {
        ApiError::invalid(
            field,
            format!("expected true or false, got {}", quote(value)),
        )
    })
}

/// An array of exactly `N` finite numbers.
fn numbers<const N: usize>(value: &Value, field: &str) -> Result<[f64; N], ApiError> {
    let wrong = || {
        ApiError::invalid(
            field,
            format!(
                "expected an array of {N} finite numbers, got {}",
                quote(value)
            ),
        )
    };
    let items = value.as_array().ok_or_else(wrong)?;
    if items.len() != N {
        return Err(wrong());
    }
    let mut out = [0.0; N];
    for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
        *slot = number(item, &format!("{field}[{i}]"))?;
    }
    Ok(out)
}

/// A 3-vector `[a, b, c]` of finite numbers.
pub fn vector3(value: &Value, field: &str) -> Result<Vector3<f64>, ApiError> {
    numbers::<3>(value, field).map(Vector3::from)
}

/// A 3x3 matrix given row by row, `[[m11, m12, m13], [m21, ..], [m31, ..]]`.
pub fn matrix3_rows(value: &Value, field: &str) -> Result<Matrix3<f64>, ApiError> {
    let wrong = || {
        ApiError::invalid(
            field,
            format!(
                "expected 3 rows of 3 finite numbers ([[R11, R12, R13], [R21, ..], [R31, ..]]), got {}",
                quote(value)
            ),
        )
    };
    let rows = value.as_array().ok_or_else(wrong)?;
    if rows.len() != 3 {
        return Err(wrong());
    }
    let mut m = Matrix3::zeros();
    for ((i, row), mut m_row) in rows.iter().enumerate().zip(m.row_iter_mut()) {
        let r = numbers::<3>(row, &format!("{field}[{i}]"))?;
        for (entry, v) in m_row.iter_mut().zip(r) {
            *entry = v;
        }
    }
    Ok(m)
}

/// A JSON array.
pub fn array<'a>(value: &'a Value, field: &str) -> Result<&'a [Value], ApiError> {
    value
        .as_array()
        .map(Vec::as_slice)
        .ok_or_else(|| ApiError::invalid(field, format!("expected an array, got {}", quote(value))))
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
    fn vectors_and_rows() {
        assert_eq!(
            vector3(&json!([1, 2.5, -3]), "v").ok(),
            Some(Vector3::new(1.0, 2.5, -3.0))
        );
        let err = vector3(&json!([1, 2]), "start.x").err();
        assert!(matches!(err, Some(ApiError::Invalid { field, .. }) if field == "start.x"));
        let err = vector3(&json!([1, true, 3]), "start.x").err();
        assert!(matches!(err, Some(ApiError::Invalid { field, .. }) if field == "start.x[1]"));
        // Row-major: m[(0, 1)] is the second number of the first row.
        let m = matrix3_rows(&json!([[1, 2, 3], [4, 5, 6], [7, 8, 9]]), "R").ok();
        assert_eq!(m.map(|m| m[(0, 1)]), Some(2.0));
    }

    #[test]
    fn long_values_are_cut() {
        let v = json!(vec![1.0; 100]);
        assert!(quote(&v).ends_with("..."));
        assert!(quote(&v).chars().count() <= MAX_QUOTE + 3);
    }
}
