//! The one parser of TOML parameters: case files, node parameters and the
//! files they name all go through [`from_toml_str`] or [`from_value`], and a
//! value that does not fit is reported with the dotted key path
//! (``key `car[0].offset_m`: invalid type: string "x", expected f64``).

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Parameters that do not fit their type: the key (dotted path, `None` for the
/// document as a whole) and what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ParamError {
    /// The dotted key path, e.g. `car[0].offset_m`; `None` for the whole document.
    pub key: Option<String>,
    /// What was wrong (one line).
    pub message: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.key {
            Some(k) => write!(f, "key `{k}`: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl ParamError {
    /// An error of key `key`.
    pub fn key(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: Some(key.into()),
            message: message.into(),
        }
    }

    /// An error of the document as a whole (no key).
    pub fn message(message: impl Into<String>) -> Self {
        Self {
            key: None,
            message: message.into(),
        }
    }

    /// The same error with its key inside the table `prefix` (`vehicle` +
    /// `speed_m_s` → `vehicle.speed_m_s`).
    pub fn within(self, prefix: &str) -> Self {
        Self {
            key: Some(match self.key {
                Some(k) if k.starts_with('[') => format!("{prefix}{k}"),
                Some(k) => format!("{prefix}.{k}"),
                None => prefix.to_string(),
            }),
            message: self.message,
        }
    }
}

/// A number as an error message shows it: as written for ordinary sizes
/// (`0.3`, `82000`), in exponent form when it is huge or tiny (`1e308`, not
/// 309 digits), and `NaN`, `inf` as they are.
pub fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// One line of a (possibly multi-line) serde or TOML message. A TOML
/// message with a snippet of the document ("TOML parse error at line 4,
/// column 1", the lines with `|`, then what is wrong) becomes "what is wrong
/// (line 4, column 1)".
fn one_line(message: &str) -> String {
    let lines: Vec<&str> = message
        .trim_end()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    if let Some(at) = lines
        .first()
        .and_then(|l| l.strip_prefix("TOML parse error at "))
    {
        let what: Vec<&str> = lines[1..]
            .iter()
            .copied()
            .filter(|l| !l.contains('|'))
            .collect();
        if !what.is_empty() {
            return format!("{} ({at})", what.join(" "));
        }
    }
    lines.join(" ")
}

fn from_path_error<E: std::fmt::Display>(e: serde_path_to_error::Error<E>) -> ParamError {
    let key = e.path().to_string();
    let message = one_line(&e.into_inner().to_string());
    let key = (!key.is_empty() && key != ".").then_some(key);
    // A value read through `try_from` reports its own key as a `ParamError`
    // message ("key `reuse_steps`: …"): one dotted path, not two keys.
    let inner = message.strip_prefix("key `").and_then(|rest| {
        let (inner, rest) = rest.split_once("`: ")?;
        Some((inner.to_string(), rest.to_string()))
    });
    match (key, inner) {
        (Some(outer), Some((inner, rest))) => ParamError::key(format!("{outer}.{inner}"), rest),
        (key, _) => ParamError { key, message },
    }
}

/// Parses TOML text into `T`; the error names the key path (and, for
/// malformed TOML, the line and column).
pub fn from_toml_str<T: DeserializeOwned>(text: &str) -> Result<T, ParamError> {
    let de = toml::Deserializer::parse(text).map_err(|e| ParamError {
        key: None,
        message: format!("not valid TOML: {}", one_line(&e.to_string())),
    })?;
    serde_path_to_error::deserialize(de).map_err(from_path_error)
}

/// Deserializes an already parsed TOML value into `T`; the error names the key path.
pub fn from_value<T: DeserializeOwned>(value: toml::Value) -> Result<T, ParamError> {
    serde_path_to_error::deserialize(value).map_err(from_path_error)
}

/// Writes parameters as TOML text (what travels in `Configure`).
pub fn to_toml_string<T: Serialize>(value: &T) -> Result<String, ParamError> {
    toml::to_string(value).map_err(|e| ParamError {
        key: None,
        message: one_line(&e.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Car {
        name: String,
        offset_m: f64,
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Train {
        car: Vec<Car>,
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(0.3), "0.3");
        assert_eq!(number(82000.0), "82000");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-2.5e-9), "-2.5e-9");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn a_bad_value_is_named_by_its_key_path() {
        let e = from_toml_str::<Train>("[[car]]\nname = \"a\"\noffset_m = \"x\"\n").unwrap_err();
        assert_eq!(e.key.as_deref(), Some("car[0].offset_m"), "{e}");
        assert!(e.to_string().starts_with("key `car[0].offset_m`: "), "{e}");
        assert!(!e.message.contains('\n'), "one line: {e}");
    }

    #[test]
    fn unknown_keys_and_bad_toml_are_reported() {
        let e = from_toml_str::<Car>("name = \"a\"\noffset_m = 1.0\ncolour = 2\n").unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(!e.message.contains('|'), "no snippet of the document: {e}");
        let e = from_toml_str::<Car>("name = ").unwrap_err();
        assert!(
            e.key.is_none() && e.message.starts_with("not valid TOML"),
            "{e}"
        );
    }

    #[test]
    fn keys_nest_under_their_section() {
        let e = ParamError::key("car[0].file", "missing").within("vehicle");
        assert_eq!(e.key.as_deref(), Some("vehicle.car[0].file"));
        let e = ParamError::key("[2]", "bad").within("stations");
        assert_eq!(e.key.as_deref(), Some("stations[2]"));
    }

    #[test]
    fn values_deserialize_like_text() {
        let v: toml::Value = toml::from_str("name = \"a\"\noffset_m = true\n").unwrap();
        let e = from_value::<Car>(v).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("offset_m"), "{e}");
    }
}
