//! The checked values of a request, and the one function that reads a typed request
//! part out of JSON.
//!
//! Each type here refuses, in its `Deserialize`, what the contract refuses (a string
//! where a number belongs, a negative duration, an array of two numbers where a point
//! belongs), with a message that quotes the value and says what is allowed. The request
//! structs of [`crate::request`], [`crate::state`], [`crate::surface`] and [`crate::plan`]
//! are made of them, and [`from_value_at`] reads any of those structs with
//! `serde_path_to_error`, so that every error names the field as a path into the request
//! (`segments[2].controls.speed`, `start.x[1]`).
//!
//! ```
//! use chaplygin_api::checked::{Positive, Vec3, from_value_at};
//! let r: Positive = from_value_at(serde_json::json!(0.5), "disk_radius")?;
//! assert_eq!(r.get(), 0.5);
//! let e = from_value_at::<Vec3>(serde_json::json!([1, true, 3]), "start.x").err();
//! assert_eq!(e.map(|e| e.to_string()).as_deref(),
//!            Some("start.x[1]: expected a finite number, got true"));
//! # Ok::<(), chaplygin_api::ApiError>(())
//! ```

use crate::error::ApiError;
use crate::json::{num, quote};
use nalgebra::{Matrix3, Vector3};
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, de::value::MapAccessDeserializer};
use serde_json::{Number, Value};
use std::fmt;
use std::marker::PhantomData;

/// Reads a `T` out of `value`, which sits at `path` in the request (`""` for the whole
/// request); an error names the field where it happened.
///
/// An unknown field is reported against the object that has it (`start: unknown field
/// `speed`, expected ...`), every other error against the value itself.
pub fn from_value_at<T: DeserializeOwned>(value: Value, path: &str) -> Result<T, ApiError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let message = e.inner().to_string();
        let segments: Vec<String> = e
            .path()
            .iter()
            .map(|s| match s {
                serde_path_to_error::Segment::Seq { index } => format!("[{index}]"),
                serde_path_to_error::Segment::Map { key } => format!(".{key}"),
                serde_path_to_error::Segment::Enum { variant } => format!(".{variant}"),
                serde_path_to_error::Segment::Unknown => String::new(),
            })
            .collect();
        let keep = if message.starts_with("unknown field") {
            segments.len().saturating_sub(1)
        } else {
            segments.len()
        };
        let inner: String = segments.iter().take(keep).map(String::as_str).collect();
        let field = match (path, inner.strip_prefix('.')) {
            ("", Some(top)) => top.to_owned(),
            ("", None) if inner.is_empty() => "request".to_owned(),
            _ => format!("{path}{inner}"),
        };
        ApiError::invalid(field, message)
    })
}

/// The error for a value of the wrong kind: `expected {what}, got {value}`.
fn expected<E: de::Error>(what: impl fmt::Display, got: &Value) -> E {
    E::custom(format!("expected {what}, got {}", quote(got)))
}

/// A finite number as a number of the request: its value, and the number as written
/// (for quoting it in a message).
fn finite<E: de::Error>(value: &Value) -> Result<(f64, Number), E> {
    match value {
        Value::Number(n) => match n.as_f64() {
            Some(v) if v.is_finite() => Ok((v, n.clone())),
            _ => Err(expected("a finite number", value)),
        },
        _ => Err(expected("a finite number", value)),
    }
}

/// A finite number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Finite(pub f64);

impl Finite {
    /// The number.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        finite(&Value::deserialize(d)?).map(|(v, _)| Self(v))
    }
}

/// A finite number `> 0` (a radius, a step, a time scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Positive(f64);

impl Positive {
    /// The number.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl<'de> Deserialize<'de> for Positive {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (v, _) = finite(&Value::deserialize(d)?)?;
        if v > 0.0 {
            Ok(Self(v))
        } else {
            Err(de::Error::custom(format!("{} must be > 0", num(v))))
        }
    }
}

/// A finite number `>= 0` (a duration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonNegative(f64);

impl NonNegative {
    /// The number.
    pub fn get(self) -> f64 {
        self.0
    }
}

impl<'de> Deserialize<'de> for NonNegative {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (v, _) = finite(&Value::deserialize(d)?)?;
        if v >= 0.0 {
            Ok(Self(v))
        } else {
            Err(de::Error::custom(format!(
                "{} is negative (must be >= 0)",
                num(v)
            )))
        }
    }
}

/// `true` or `false`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flag(pub bool);

impl<'de> Deserialize<'de> for Flag {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        value
            .as_bool()
            .map(Self)
            .ok_or_else(|| expected("true or false", &value))
    }
}

/// An integer `>= 1` (a step budget).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Count(usize);

impl Count {
    /// The count.
    pub fn get(self) -> usize {
        self.0
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = Value::deserialize(d)?;
        match value.as_u64() {
            Some(n) if n >= 1 => Ok(Self(usize::try_from(n).unwrap_or(usize::MAX))),
            _ => Err(expected("an integer >= 1", &value)),
        }
    }
}

/// A string (a segment's label, a formula).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Text(pub String);

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) => Ok(Self(s)),
            other => Err(expected("a string", &other)),
        }
    }
}

/// One entry of a fixed-length array, quoted as written when the array around it has
/// the wrong length.
trait Entry {
    /// The entry as written.
    fn shown(&self) -> Value;
}

/// A finite number inside an array: its value and the number as written.
struct Num(f64, Number);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        finite(&Value::deserialize(d)?).map(|(v, n)| Self(v, n))
    }
}

impl Entry for Num {
    fn shown(&self) -> Value {
        Value::Number(self.1.clone())
    }
}

/// Reads an array of exactly `N` entries `T`; each entry's own error carries its index
/// in the path, any other shape is refused as not `what`.
struct Fixed<T, const N: usize> {
    what: &'static str,
    entry: PhantomData<T>,
}

fn fixed<'de, D, T, const N: usize>(d: D, what: &'static str) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Entry + Deserialize<'de>,
{
    d.deserialize_any(Fixed::<T, N> {
        what,
        entry: PhantomData,
    })
}

impl<T, const N: usize> Fixed<T, N> {
    fn refuse<E: de::Error, R>(&self, got: Value) -> Result<R, E> {
        Err(expected(self.what, &got))
    }
}

impl<'de, T: Entry + Deserialize<'de>, const N: usize> Visitor<'de> for Fixed<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.what)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut entries = Vec::with_capacity(N);
        while let Some(entry) = seq.next_element::<T>()? {
            entries.push(entry);
        }
        if entries.len() != N {
            return self.refuse(Value::Array(entries.iter().map(T::shown).collect()));
        }
        entries
            .try_into()
            .map_err(|_| de::Error::custom("an array changed length while read"))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let got = Value::deserialize(MapAccessDeserializer::new(map))?;
        self.refuse(got)
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
        self.refuse(Value::Bool(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        self.refuse(Value::from(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        self.refuse(Value::from(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        self.refuse(Value::from(v))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        self.refuse(Value::from(v))
    }

    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        self.refuse(Value::Null)
    }
}

/// The numbers of an array of [`Num`]s, and the array as written.
fn numbers<const N: usize>(entries: [Num; N]) -> ([f64; N], Value) {
    let shown = Value::Array(entries.iter().map(Num::shown).collect());
    (entries.map(|n| n.0), shown)
}

const VECTOR: &str = "an array of 3 finite numbers";

/// A 3-vector `[a, b, c]` of finite numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vec3(pub Vector3<f64>);

impl Vec3 {
    /// The vector.
    pub fn get(&self) -> Vector3<f64> {
        self.0
    }

    /// As an array.
    pub fn array(&self) -> [f64; 3] {
        [self.0.x, self.0.y, self.0.z]
    }
}

impl<'de> Deserialize<'de> for Vec3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (a, _) = numbers(fixed::<D, Num, 3>(d, VECTOR)?);
        Ok(Self(Vector3::from(a)))
    }
}

/// A 3-vector as an entry of an array (a matrix row).
struct Row([f64; 3], Value);

impl<'de> Deserialize<'de> for Row {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let (a, shown) = numbers(fixed::<D, Num, 3>(d, VECTOR)?);
        Ok(Self(a, shown))
    }
}

impl Entry for Row {
    fn shown(&self) -> Value {
        self.1.clone()
    }
}

/// A 3x3 matrix given row by row, `[[m11, m12, m13], [m21, ..], [m31, ..]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rows3(pub Matrix3<f64>);

impl Rows3 {
    /// The matrix.
    pub fn get(&self) -> Matrix3<f64> {
        self.0
    }
}

impl<'de> Deserialize<'de> for Rows3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let rows = fixed::<D, Row, 3>(
            d,
            "3 rows of 3 finite numbers ([[R11, R12, R13], [R21, ..], [R31, ..]])",
        )?;
        Ok(Self(Matrix3::from_row_iterator(
            rows.iter().flat_map(|r| r.0),
        )))
    }
}

/// An interval `[lo, hi]` with `lo < hi`, as an entry of a box.
struct Interval([f64; 2], Value);

impl<'de> Deserialize<'de> for Interval {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let ([lo, hi], shown) = numbers(fixed::<D, Num, 2>(d, "an interval [lo, hi]")?);
        if lo < hi {
            Ok(Self([lo, hi], shown))
        } else {
            Err(de::Error::custom(format!(
                "[{}, {}] is not an interval (need lo < hi)",
                num(lo),
                num(hi)
            )))
        }
    }
}

impl Entry for Interval {
    fn shown(&self) -> Value {
        self.1.clone()
    }
}

/// A box `[[lo, hi], [lo, hi], [lo, hi]]`, one interval per axis, or in the shape of a
/// system file's `sample.box`, named by coordinate: `{"x1": [lo, hi], "x2": [..],
/// "x3": [..]}` (all three given).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Box3(pub [[f64; 2]; 3]);

/// The named form of [`Box3`].
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a box {\"x1\": [lo, hi], \"x2\": [lo, hi], \"x3\": [lo, hi]}"
)]
struct NamedBox {
    x1: Interval,
    x2: Interval,
    x3: Interval,
}

impl<'de> Deserialize<'de> for Box3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const WHAT: &str = "[[lo, hi], [lo, hi], [lo, hi]] (one interval per axis) or {\"x1\": [lo, hi], \"x2\": [lo, hi], \"x3\": [lo, hi]}";
        struct Either;
        impl<'de> Visitor<'de> for Either {
            type Value = Box3;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(WHAT)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Box3, A::Error> {
                let rows = Fixed::<Interval, 3> {
                    what: WHAT,
                    entry: PhantomData,
                }
                .visit_seq(seq)?;
                Ok(Box3(rows.map(|i| i.0)))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Box3, A::Error> {
                let b = NamedBox::deserialize(MapAccessDeserializer::new(map))?;
                Ok(Box3([b.x1.0, b.x2.0, b.x3.0]))
            }
        }
        d.deserialize_any(Either)
    }
}

/// A field that, when present, must hold a `T` (`null` included, refused as `T` would
/// refuse it); absent it is `None` by `#[serde(default)]`.
pub fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use serde_json::json;

    fn message<T: DeserializeOwned + fmt::Debug>(value: Value) -> String {
        from_value_at::<T>(value, "f").unwrap_err().to_string()
    }

    #[test]
    fn numbers() {
        assert_eq!(
            message::<Finite>(json!("a")),
            "f: expected a finite number, got \"a\""
        );
        assert_eq!(message::<Positive>(json!(0)), "f: 0 must be > 0");
        assert_eq!(message::<Positive>(json!(-1e-12)), "f: -1e-12 must be > 0");
        assert_eq!(
            message::<NonNegative>(json!(-0.5)),
            "f: -0.5 is negative (must be >= 0)"
        );
        assert_eq!(
            from_value_at::<NonNegative>(json!(0), "f").unwrap().get(),
            0.0
        );
        assert_eq!(
            message::<Count>(json!(0)),
            "f: expected an integer >= 1, got 0"
        );
        assert_eq!(
            message::<Count>(json!(1.5)),
            "f: expected an integer >= 1, got 1.5"
        );
        assert_eq!(
            message::<Flag>(json!(1)),
            "f: expected true or false, got 1"
        );
    }

    #[test]
    fn arrays_name_the_entry_or_quote_the_whole() {
        assert_eq!(
            message::<Vec3>(json!([1, 2])),
            "f: expected an array of 3 finite numbers, got [1,2]"
        );
        assert_eq!(
            message::<Vec3>(json!({"a": 1})),
            "f: expected an array of 3 finite numbers, got {\"a\":1}"
        );
        assert_eq!(
            message::<Vec3>(json!(null)),
            "f: expected an array of 3 finite numbers, got null"
        );
        assert_eq!(
            message::<Rows3>(json!([[1, 0, 0], [0, 1, "x"], [0, 0, 1]])),
            "f[1][2]: expected a finite number, got \"x\""
        );
        let m = from_value_at::<Rows3>(json!([[1, 2, 3], [4, 5, 6], [7, 8, 9]]), "f").unwrap();
        // Row-major: m[(0, 1)] is the second number of the first row.
        assert_eq!(m.get()[(0, 1)], 2.0);
        assert_eq!(
            message::<Box3>(json!([[0, 1], [2, 1], [0, 1]])),
            "f[1]: [2, 1] is not an interval (need lo < hi)"
        );
        assert_eq!(
            message::<Box3>(json!([[0, 1], [0, 1]])),
            "f: expected [[lo, hi], [lo, hi], [lo, hi]] (one interval per axis) or {\"x1\": [lo, hi], \"x2\": [lo, hi], \"x3\": [lo, hi]}, got [[0,1],[0,1]]"
        );
        // The shape of a system file's `sample.box`, every coordinate named.
        let named =
            from_value_at::<Box3>(json!({"x1": [-2, 2], "x2": [-1, 1], "x3": [0, 0.5]}), "f")
                .unwrap();
        assert_eq!(named.0, [[-2.0, 2.0], [-1.0, 1.0], [0.0, 0.5]]);
        assert_eq!(
            message::<Box3>(json!({"x1": [-2, 2], "x2": [-1, 1]})),
            "f: missing field `x3`"
        );
        assert_eq!(
            message::<Box3>(json!({"x1": [-2, 2], "x2": [1, -1], "x3": [0, 1]})),
            "f.x2: [1, -1] is not an interval (need lo < hi)"
        );
        assert!(
            message::<Box3>(json!({"x": [0, 1], "x1": [0, 1], "x2": [0, 1], "x3": [0, 1]}))
                .contains("unknown field `x`")
        );
    }

    #[test]
    fn unknown_fields_are_reported_against_their_object() {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Inner {
            x: Vec3,
        }
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Outer {
            start: Inner,
        }
        let e = from_value_at::<Outer>(json!({"start": {"x": [0, 0, 0], "y": 1}}), "");
        assert_eq!(
            e.unwrap_err().to_string(),
            "start: unknown field `y`, expected `x`"
        );
        let e = from_value_at::<Outer>(json!({"begin": 1}), "");
        assert!(
            e.unwrap_err()
                .to_string()
                .starts_with("request: unknown field `begin`")
        );
        let e = from_value_at::<Outer>(json!({"start": {"x": [0, 0]}}), "");
        assert!(e.unwrap_err().to_string().starts_with("start.x: expected"));
    }
}
