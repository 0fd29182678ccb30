//! Cell values and column types of the runs table.

use std::fmt::Write as _;

/// One cell of the runs table.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Missing (a metric that is `null` in `summary.json`, or a failed run's metrics).
    Null,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A floating-point number.
    Float(f64),
    /// Text.
    Str(String),
}

impl Value {
    /// The value of a TOML scalar (`None` for tables, arrays and dates).
    #[must_use]
    pub fn from_toml(v: &toml::Value) -> Option<Value> {
        match v {
            toml::Value::Boolean(b) => Some(Value::Bool(*b)),
            toml::Value::Integer(i) => Some(Value::Int(*i)),
            toml::Value::Float(f) => Some(Value::Float(*f)),
            toml::Value::String(s) => Some(Value::Str(s.clone())),
            _ => None,
        }
    }

    /// The TOML form (`Null` as an empty string, never used for overrides).
    #[must_use]
    pub fn to_toml(&self) -> toml::Value {
        match self {
            Value::Null => toml::Value::String(String::new()),
            Value::Bool(b) => toml::Value::Boolean(*b),
            Value::Int(i) => toml::Value::Integer(*i),
            Value::Float(f) => toml::Value::Float(*f),
            Value::Str(s) => toml::Value::String(s.clone()),
        }
    }

    /// The value of a `summary.json` scalar.
    #[must_use]
    pub fn from_json(v: &serde_json::Value) -> Value {
        match v {
            serde_json::Value::Null => Value::Null,
            serde_json::Value::Bool(b) => Value::Bool(*b),
            serde_json::Value::Number(n) => n.as_f64().map_or(Value::Null, Value::Float),
            serde_json::Value::String(s) => Value::Str(s.clone()),
            other => Value::Str(other.to_string()),
        }
    }

    /// As a number (ints and floats), for plots.
    #[must_use]
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            Value::Bool(b) => Some(f64::from(u8::from(*b))),
            _ => None,
        }
    }

    /// Shown in messages and tables: numbers in Rust's shortest round-trip form, text as is,
    /// `null` for missing.
    #[must_use]
    pub fn display(&self) -> String {
        let mut s = String::new();
        match self {
            Value::Null => s.push_str("null"),
            Value::Bool(b) => {
                let _ = write!(s, "{b}");
            }
            Value::Int(i) => {
                let _ = write!(s, "{i}");
            }
            Value::Float(f) => {
                let _ = write!(s, "{f:?}");
            }
            Value::Str(t) => s.push_str(t),
        }
        s
    }

    /// The CSV cell: like [`Value::display`], with an empty cell for missing.
    #[must_use]
    pub fn csv(&self) -> String {
        match self {
            Value::Null => String::new(),
            o => o.display(),
        }
    }
}

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColumnKind {
    /// Booleans.
    Bool,
    /// 64-bit integers.
    Int,
    /// 64-bit floats.
    Float,
    /// UTF-8 text.
    Str,
}

impl ColumnKind {
    /// The one type of a list of values (ints with floats are floats).
    ///
    /// # Errors
    /// If the values mix types otherwise (text with numbers, …).
    pub fn of_values(values: &[Value]) -> Result<ColumnKind, String> {
        let mut kind: Option<ColumnKind> = None;
        for v in values {
            let k = match v {
                Value::Null => continue,
                Value::Bool(_) => ColumnKind::Bool,
                Value::Int(_) => ColumnKind::Int,
                Value::Float(_) => ColumnKind::Float,
                Value::Str(_) => ColumnKind::Str,
            };
            kind = Some(match (kind, k) {
                (None, k) => k,
                (Some(a), b) if a == b => a,
                (Some(ColumnKind::Int), ColumnKind::Float)
                | (Some(ColumnKind::Float), ColumnKind::Int) => ColumnKind::Float,
                (Some(a), b) => {
                    return Err(format!(
                        "the values mix types ({} and {}): give one type",
                        a.name(),
                        b.name()
                    ));
                }
            });
        }
        Ok(kind.unwrap_or(ColumnKind::Float))
    }

    /// Lowercase name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ColumnKind::Bool => "bool",
            ColumnKind::Int => "integer",
            ColumnKind::Float => "float",
            ColumnKind::Str => "string",
        }
    }
}

/// A column of the runs table.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Column {
    /// Name (an axis path, `run_index`, `status`, `error`, or a `summary.json` key).
    pub name: String,
    /// Type.
    pub kind: ColumnKind,
}
