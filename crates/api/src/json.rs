//! How values are written in messages: quoted JSON cut to a readable length, numbers
//! plain or in exponent form.

use crate::error::ApiError;
use nalgebra::Vector3;
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::Value;
use std::fmt;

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

/// A number as written in messages ([`chaplygin_geometry::Num`]: plain, or in exponent
/// form when tiny or huge).
pub fn num(v: f64) -> String {
    chaplygin_geometry::Num(v).to_string()
}

/// A 3-vector written as JSON.
pub fn quote_vector(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// Parses request text into a JSON value, refusing an object that names a field twice
/// (where a plain parse would keep the last silently): `start: duplicate field `x``.
/// A syntax error says where it is and quotes the text just before it.
pub fn parse_text(text: &str) -> Result<Value, ApiError> {
    // A byte-order mark is an encoding marker, not JSON (editors on Windows write one).
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let syntax = |e: serde_json::Error| {
        let near = excerpt(text, e.line(), e.column());
        ApiError::invalid("request", format!("{e} (near `{near}`)"))
    };
    let mut parser = serde_json::Deserializer::from_str(text);
    let value = match serde_path_to_error::deserialize::<_, Strict>(&mut parser) {
        Ok(Strict(value)) => value,
        Err(e) if e.inner().classify() == serde_json::error::Category::Data => {
            let path = e.path().to_string();
            let field = if path == "." {
                "request".to_owned()
            } else {
                path
            };
            // A data error ends in " at line L column C".
            let message = e.into_inner().to_string();
            let message = message
                .split(" at line ")
                .next()
                .unwrap_or(&message)
                .to_owned();
            return Err(ApiError::invalid(field, message));
        }
        Err(e) => return Err(syntax(e.into_inner())),
    };
    parser.end().map_err(syntax)?;
    Ok(value)
}

/// A JSON value read with duplicate object keys refused.
struct Strict(Value);

impl<'de> Deserialize<'de> for Strict {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor).map(Self)
    }
}

struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_string<E: de::Error>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E: de::Error>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut object = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let Strict(v) = map.next_value()?;
            if object.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate field `{key}` (each field once)"
                )));
            }
            object.insert(key, v);
        }
        Ok(Value::Object(object))
    }
}

/// The text just before (1-based) `line`, `column`, where a JSON syntax error was found:
/// it shows the field and the value that could not be read.
fn excerpt(text: &str, line: usize, column: usize) -> String {
    const BEFORE: usize = 40;
    const AFTER: usize = 10;
    let Some(l) = text.lines().nth(line.saturating_sub(1)) else {
        return String::new();
    };
    let chars: Vec<char> = l.chars().collect();
    let end = column.saturating_add(AFTER).min(chars.len());
    let start = column.min(chars.len()).saturating_sub(BEFORE);
    chars
        .iter()
        .skip(start)
        .take(end.saturating_sub(start))
        .collect::<String>()
        .trim()
        .to_owned()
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
    fn a_field_named_twice_is_refused() {
        let e = parse_text(r#"{"start": {"x": [0, 0, 0], "x": [1, 0, 0]}}"#).err();
        assert_eq!(
            e.map(|e| e.to_string()).as_deref(),
            Some("start: duplicate field `x` (each field once)")
        );
        let e = parse_text(r#"{"system": "knife_edge", "system": "rolling_disk"}"#).err();
        assert!(e.is_some_and(|e| {
            e.to_string()
                .starts_with("request: duplicate field `system`")
        }));
        let v = parse_text(r#"{"a": [1, {"b": null}], "c": "d"}"#).ok();
        assert_eq!(v, Some(json!({"a": [1, {"b": null}], "c": "d"})));
        let e = parse_text(r#"{"a": 1} x"#).err();
        assert!(e.is_some_and(|e| e.to_string().starts_with("request: trailing characters")));
    }

    #[test]
    fn long_values_are_cut() {
        let v = json!(vec![1.0; 100]);
        assert!(quote(&v).ends_with("..."));
        assert!(quote(&v).chars().count() <= MAX_QUOTE + 3);
    }
}
