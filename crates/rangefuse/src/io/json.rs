//! A small JSON value and its writer, for the reports of `simulate` and `compare`.
//!
//! Written by hand: the reports only need to be written, the core crate has no other
//! use for a serialisation framework, and the values are few. Numbers keep every bit:
//! an f64 is written in Rust's shortest round-trip form (`{:?}`), which is valid JSON;
//! NaN and infinities, which JSON cannot hold, are written as `null`.

use std::fmt::Write;

/// A JSON value. Objects keep their keys in insertion order.
#[derive(Debug, Clone, PartialEq)]
pub enum Json {
    /// `null`.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// An unsigned integer (seeds use all 64 bits).
    UInt(u64),
    /// A floating-point number (`null` when not finite).
    Number(f64),
    /// A string.
    String(String),
    /// An array.
    Array(Vec<Json>),
    /// An object, keys in order.
    Object(Vec<(String, Json)>),
}

impl Json {
    /// An empty object.
    pub fn object() -> Self {
        Json::Object(Vec::new())
    }

    /// Appends `key: value` to an object (no effect on other values); returns `self`
    /// for chaining.
    pub fn with(mut self, key: &str, value: impl Into<Json>) -> Self {
        self.insert(key, value);
        self
    }

    /// Appends `key: value` to an object (no effect on other values).
    pub fn insert(&mut self, key: &str, value: impl Into<Json>) {
        if let Json::Object(v) = self {
            v.push((key.to_string(), value.into()));
        }
    }

    /// The value of `key` in an object.
    pub fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Object(v) => v.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }

    /// The text, indented by two spaces per level; arrays of numbers, strings,
    /// booleans and nulls on one line. Ends without a newline.
    pub fn pretty(&self) -> String {
        let mut s = String::new();
        self.write(&mut s, 0);
        s
    }

    fn is_scalar(&self) -> bool {
        !matches!(self, Json::Array(_) | Json::Object(_))
    }

    fn write(&self, s: &mut String, depth: usize) {
        match self {
            Json::Null => s.push_str("null"),
            Json::Bool(b) => s.push_str(if *b { "true" } else { "false" }),
            Json::Int(i) => {
                let _ = write!(s, "{i}");
            }
            Json::UInt(i) => {
                let _ = write!(s, "{i}");
            }
            Json::Number(x) if x.is_finite() => {
                let _ = write!(s, "{x:?}");
            }
            Json::Number(_) => s.push_str("null"),
            Json::String(t) => quote(s, t),
            Json::Array(v) if v.is_empty() => s.push_str("[]"),
            Json::Array(v) if v.iter().all(Json::is_scalar) => {
                s.push('[');
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        s.push_str(", ");
                    }
                    x.write(s, depth + 1);
                }
                s.push(']');
            }
            Json::Array(v) => {
                s.push('[');
                for (i, x) in v.iter().enumerate() {
                    s.push_str(if i > 0 { ",\n" } else { "\n" });
                    indent(s, depth + 1);
                    x.write(s, depth + 1);
                }
                s.push('\n');
                indent(s, depth);
                s.push(']');
            }
            Json::Object(v) if v.is_empty() => s.push_str("{}"),
            Json::Object(v) => {
                s.push('{');
                for (i, (k, x)) in v.iter().enumerate() {
                    s.push_str(if i > 0 { ",\n" } else { "\n" });
                    indent(s, depth + 1);
                    quote(s, k);
                    s.push_str(": ");
                    x.write(s, depth + 1);
                }
                s.push('\n');
                indent(s, depth);
                s.push('}');
            }
        }
    }
}

fn indent(s: &mut String, depth: usize) {
    for _ in 0..depth {
        s.push_str("  ");
    }
}

fn quote(s: &mut String, t: &str) {
    s.push('"');
    for c in t.chars() {
        match c {
            '"' => s.push_str("\\\""),
            '\\' => s.push_str("\\\\"),
            '\n' => s.push_str("\\n"),
            '\r' => s.push_str("\\r"),
            '\t' => s.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(s, "\\u{:04x}", c as u32);
            }
            c => s.push(c),
        }
    }
    s.push('"');
}

impl From<bool> for Json {
    fn from(b: bool) -> Self {
        Json::Bool(b)
    }
}
/// `From` a number type: the variant it becomes, through the type it is widened to.
macro_rules! json_from_number {
    ($($t:ty => $variant:ident as $wide:ty),* $(,)?) => {
        $(impl From<$t> for Json {
            fn from(x: $t) -> Self {
                Json::$variant(x as $wide)
            }
        })*
    };
}
json_from_number! {
    f64 => Number as f64,
    f32 => Number as f64,
    i64 => Int as i64,
    u64 => UInt as u64,
    usize => Int as i64,
    u32 => Int as i64,
}
impl From<&str> for Json {
    fn from(t: &str) -> Self {
        Json::String(t.to_string())
    }
}
impl From<String> for Json {
    fn from(t: String) -> Self {
        Json::String(t)
    }
}
impl<T: Into<Json>> From<Option<T>> for Json {
    fn from(v: Option<T>) -> Self {
        v.map_or(Json::Null, Into::into)
    }
}
impl<T: Into<Json>> From<Vec<T>> for Json {
    fn from(v: Vec<T>) -> Self {
        Json::Array(v.into_iter().map(Into::into).collect())
    }
}
impl<T: Into<Json> + Copy, const N: usize> From<[T; N]> for Json {
    fn from(v: [T; N]) -> Self {
        Json::Array(v.iter().map(|&x| x.into()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_valid_json_with_exact_numbers() {
        let j = Json::object()
            .with("name", "a \"b\"\n\u{1}")
            .with("n", 3usize)
            .with("seed", u64::MAX)
            .with("x", 0.1f64)
            .with("tiny", 1e-300f64)
            .with("bad", f64::NAN)
            .with("none", None::<f64>)
            .with("v", [1.0f64, 2.5, -0.0])
            .with("rows", vec![Json::from([1i64, 0]), Json::object()])
            .with("empty", Vec::<f64>::new())
            .with("ok", true);
        let text = j.pretty();
        assert_eq!(
            text,
            "{\n  \"name\": \"a \\\"b\\\"\\n\\u0001\",\n  \"n\": 3,\n  \"seed\": 18446744073709551615,\n  \"x\": 0.1,\n  \"tiny\": 1e-300,\n  \"bad\": null,\n  \"none\": null,\n  \"v\": [1.0, 2.5, -0.0],\n  \"rows\": [\n    [1, 0],\n    {}\n  ],\n  \"empty\": [],\n  \"ok\": true\n}"
        );
        assert_eq!(j.get("n"), Some(&Json::Int(3)));
        assert_eq!(j.get("missing"), None);
    }
}
