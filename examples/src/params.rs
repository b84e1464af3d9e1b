//! `--params FILE.json` and `beobot params SUBCOMMAND`: every subcommand's algorithm
//! parameters, tunable without recompiling.
//!
//! A params file is the JSON of the subcommand's `…Params` (what `beobot params SUBCOMMAND`
//! prints). It may be partial: the fields it names replace the defaults, at any depth, and
//! the rest keep them. A field the parameters do not have is refused with its dotted path,
//! so a misspelt name never goes unnoticed.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::common::CliError;

/// Largest params file read, bytes (a params file is a few kilobytes).
pub(crate) const MAX_PARAMS_BYTES: u64 = 1 << 20;

/// The `--params FILE.json` option, flattened into a subcommand's arguments.
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct ParamsArg {
    /// Algorithm parameters as JSON (`beobot params SUBCOMMAND` prints the defaults; a partial
    /// file sets only the fields it names; an unknown field is an error). Flags given on the
    /// command line override the file.
    #[arg(long = "params", value_name = "FILE.json")]
    pub(crate) params: Option<PathBuf>,
}

impl ParamsArg {
    /// The parameters: `base` with the file's fields laid over it (or `base` itself without
    /// a file).
    pub(crate) fn load<T: Serialize + DeserializeOwned>(&self, base: T) -> Result<T, CliError> {
        match &self.params {
            None => Ok(base),
            Some(path) => load_over(path, base),
        }
    }
}

/// Reads `path` and lays it over `base`.
pub(crate) fn load_over<T: Serialize + DeserializeOwned>(
    path: &Path,
    base: T,
) -> Result<T, CliError> {
    let user = read_value(path)?;
    overlay_value(&user, base).map_err(|e| CliError::at(path, e))
}

/// Reads a params file as JSON, for callers that lay it over several bases (one per image
/// size, say).
pub(crate) fn read_value(path: &Path) -> Result<Value, CliError> {
    let len = std::fs::metadata(path)
        .map_err(|e| CliError::at(path, e))?
        .len();
    if len > MAX_PARAMS_BYTES {
        return Err(CliError::at(
            path,
            format!("params file of {len} bytes is over the {MAX_PARAMS_BYTES}-byte limit"),
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| CliError::at(path, e))?;
    let user: Value = serde_json::from_str(&text)
        .map_err(|e| CliError::at(path, format!("not valid JSON: {e}")))?;
    if !user.is_object() {
        return Err(CliError::at(path, "a params file holds one JSON object"));
    }
    Ok(user)
}

/// Lays the JSON `text` over `base`: objects merge field by field, anything else replaces.
#[cfg(test)]
fn overlay<T: Serialize + DeserializeOwned>(text: &str, base: T) -> Result<T, String> {
    let user: Value = serde_json::from_str(text).map_err(|e| format!("not valid JSON: {e}"))?;
    if !user.is_object() {
        return Err("a params file holds one JSON object".into());
    }
    overlay_value(&user, base)
}

/// Lays the JSON object `user` over `base`.
pub(crate) fn overlay_value<T: Serialize + DeserializeOwned>(
    user: &Value,
    base: T,
) -> Result<T, String> {
    overlay_value_at(user, base, "")
}

/// [`overlay_value`] for the part of a file at the dotted path `at` (named in errors).
pub(crate) fn overlay_value_at<T: Serialize + DeserializeOwned>(
    user: &Value,
    base: T,
    at: &str,
) -> Result<T, String> {
    let mut merged = serde_json::to_value(&base).map_err(|e| e.to_string())?;
    merge(&mut merged, user.clone(), &mut at.to_string())?;
    serde_json::from_value(merged).map_err(|e| format!("bad parameters: {e}"))
}

/// Merges `user` into `into`; an object key `into` lacks is refused with its path (so an
/// enum's variant, `{"Hough": {...}}`, cannot be switched by a file: the variant comes from
/// the command line).
fn merge(into: &mut Value, user: Value, path: &mut String) -> Result<(), String> {
    match (into, user) {
        (Value::Object(base), Value::Object(user)) => merge_objects(base, user, path),
        // A tuple (an enum's tuple variant) merges element by element; a list of numbers or
        // of another length is replaced.
        (Value::Array(base), Value::Array(user))
            if base.len() == user.len() && base.iter().all(Value::is_object) =>
        {
            for (i, (slot, value)) in base.iter_mut().zip(user).enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                merge(slot, value, path)?;
                path.truncate(len);
            }
            Ok(())
        }
        (slot, user) => {
            *slot = user;
            Ok(())
        }
    }
}

fn merge_objects(
    base: &mut Map<String, Value>,
    user: Map<String, Value>,
    path: &mut String,
) -> Result<(), String> {
    for (key, value) in user {
        let len = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(&key);
        match base.get_mut(&key) {
            Some(slot) => merge(slot, value, path)?,
            None => {
                let known: Vec<&str> = base.keys().map(String::as_str).collect();
                return Err(format!(
                    "unknown field `{path}` (expected one of: {})",
                    known.join(", ")
                ));
            }
        }
        path.truncate(len);
    }
    Ok(())
}

/// Pretty JSON of `value` (what `beobot params` prints).
pub(crate) fn to_pretty<T: Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(value).map_err(CliError::plain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        a: f32,
        b: u32,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        inner: Inner,
        name: String,
        list: Vec<u32>,
    }

    fn base() -> Outer {
        Outer {
            inner: Inner { a: 1.0, b: 2 },
            name: "x".into(),
            list: vec![1, 2, 3],
        }
    }

    #[test]
    fn partial_file_sets_only_what_it_names() {
        let got = overlay(r#"{"inner": {"b": 7}}"#, base()).unwrap();
        assert_eq!(got.inner, Inner { a: 1.0, b: 7 });
        assert_eq!(got.name, "x");
        let got = overlay(r#"{"list": [9]}"#, base()).unwrap();
        assert_eq!(
            got.list,
            vec![9],
            "lists of numbers replace, they do not merge"
        );
        assert_eq!(overlay("{}", base()).unwrap(), base());
    }

    #[test]
    fn unknown_field_is_named_with_its_path() {
        let e = overlay(r#"{"inner": {"c": 1}}"#, base()).unwrap_err();
        assert!(e.contains("`inner.c`") && e.contains("a, b"), "{e}");
        let e = overlay(r#"{"nmae": "y"}"#, base()).unwrap_err();
        assert!(e.contains("`nmae`"), "{e}");
    }

    #[test]
    fn wrong_type_and_bad_json_are_errors() {
        assert!(overlay(r#"{"inner": {"b": -1}}"#, base()).is_err());
        assert!(overlay(r#"{"inner": "#, base()).is_err());
        assert!(overlay("[1]", base()).is_err());
        assert!(overlay("3", base()).is_err());
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    enum Method {
        Hough { votes: u32 },
        Gabor { scales: u32, orientations: u32 },
    }

    #[test]
    fn enum_fields_merge_but_the_variant_stays() {
        let base = Method::Hough { votes: 3 };
        let got = overlay(r#"{"Hough": {"votes": 5}}"#, base.clone()).unwrap();
        assert_eq!(got, Method::Hough { votes: 5 });
        let e = overlay(r#"{"Gabor": {"scales": 2, "orientations": 4}}"#, base).unwrap_err();
        assert!(e.contains("`Gabor`") && e.contains("Hough"), "{e}");
        let _ = Method::Gabor {
            scales: 1,
            orientations: 1,
        };
    }

    #[test]
    fn tuples_of_objects_merge_element_by_element() {
        let base = (Inner { a: 1.0, b: 2 }, Inner { a: 3.0, b: 4 });
        let json = |t: &str| serde_json::from_str::<Value>(t).unwrap();
        let got = overlay_value(&json(r#"[{}, {"b": 9}]"#), base.clone()).unwrap();
        assert_eq!(got, (Inner { a: 1.0, b: 2 }, Inner { a: 3.0, b: 9 }));
        let e = overlay_value(&json(r#"[{}, {"z": 9}]"#), base).unwrap_err();
        assert!(e.contains("`[1].z`"), "{e}");
    }

    #[test]
    fn real_params_round_trip() {
        let d = beobot_vision::segmentation::SegmentationParams::default();
        let text = serde_json::to_string(&d).unwrap();
        assert_eq!(overlay(&text, d).unwrap(), d);
        let got = overlay(r#"{"k": 800}"#, d).unwrap();
        assert_eq!(got.k, 800.0);
        assert_eq!(got.sigma, d.sigma);
    }
}
