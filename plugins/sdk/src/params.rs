//! Plugin parameters: the documented list a manifest carries ([`ParamSpec`]), derived from the
//! plugin's parameter struct, and strict parsing of a parameter table into that struct.
//!
//! The struct is the one source: [`param_specs`] reads its JSON Schema (schemars: names, types,
//! required keys, doc comments) and its `Default` (default values), so the manifest cannot drift
//! from what [`parse_params`] accepts.

use schemars::JsonSchema;
use schemars::generate::SchemaSettings;
use serde::de::{DeserializeOwned, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use serde_json::Value;

use crate::core::ModuleError;

/// The type of a parameter, as documented in the manifest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamType {
    /// `true` / `false`.
    Bool,
    /// A whole number.
    Integer,
    /// A number.
    Float,
    /// A string.
    String,
    /// An array.
    List,
    /// A table (JSON object).
    Table,
}

impl ParamType {
    /// Whether `value` has this type (an integer is also a valid float).
    pub fn admits(self, value: &Value) -> bool {
        match self {
            ParamType::Bool => value.is_boolean(),
            ParamType::Integer => value.is_i64() || value.is_u64(),
            ParamType::Float => matches!(value, Value::Number(_)),
            ParamType::String => value.is_string(),
            ParamType::List => value.is_array(),
            ParamType::Table => value.is_object(),
        }
    }

    /// The type of a JSON Schema `type` name (`"number"`); `None` for `"null"` and unknown names.
    fn of_schema_name(name: &str) -> Option<Self> {
        match name {
            "boolean" => Some(ParamType::Bool),
            "integer" => Some(ParamType::Integer),
            "number" => Some(ParamType::Float),
            "string" => Some(ParamType::String),
            "array" => Some(ParamType::List),
            "object" => Some(ParamType::Table),
            _ => None,
        }
    }

    /// The type of a JSON value (a whole number is an integer); `None` for `null`.
    fn of_value(value: &Value) -> Option<Self> {
        match value {
            Value::Null => None,
            Value::Bool(_) => Some(ParamType::Bool),
            Value::Number(n) if n.is_f64() => Some(ParamType::Float),
            Value::Number(_) => Some(ParamType::Integer),
            Value::String(_) => Some(ParamType::String),
            Value::Array(_) => Some(ParamType::List),
            Value::Object(_) => Some(ParamType::Table),
        }
    }
}

/// One parameter of a plugin, as the manifest JSON carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    /// Key in the parameter table.
    pub name: String,
    /// Its type.
    #[serde(rename = "type")]
    pub ty: ParamType,
    /// Default value; `None` means the parameter is required.
    pub default: Option<Value>,
    /// One-line documentation (unit included).
    pub doc: String,
}

/// The documented parameters of `P`, in field order: one per field of the struct.
///
/// - name: the key serde reads (renames applied);
/// - type: from the field's JSON Schema (an enum of strings is a string, `Option<f64>` a
///   float); where the schema admits several types, from the default value; else a table;
/// - default: the field's value in `P::default()`, serialized; required fields (those serde
///   needs, without `#[serde(default)]`) have none, whatever `Default` puts there;
/// - doc: the field's doc comment, its lines joined by spaces.
///
/// `P` should be `#[serde(deny_unknown_fields)]`, and its `Default` must agree with the serde
/// defaults (the plugin's test checks that an empty table parses to `P::default()`).
pub fn param_specs<P: JsonSchema + Default + Serialize + DeserializeOwned>() -> Vec<ParamSpec> {
    let schema = SchemaSettings::draft2020_12()
        .for_deserialize()
        .with(|s| s.inline_subschemas = true)
        .into_generator()
        .into_root_schema_for::<P>();
    let empty = serde_json::Map::new();
    let properties = schema.get("properties").and_then(Value::as_object).unwrap_or(&empty);
    let required: Vec<&str> = schema
        .get("required")
        .and_then(Value::as_array)
        .map_or_else(Vec::new, |r| r.iter().filter_map(Value::as_str).collect());
    let defaults = serde_json::to_value(P::default()).unwrap_or(Value::Null);
    // The schema's properties are a sorted map; serde's field list keeps declaration order.
    let mut names: Vec<&str> = field_names::<P>().iter().copied().filter(|n| properties.contains_key(*n)).collect();
    names.extend(properties.keys().map(String::as_str).filter(|k| !names.contains(k)).collect::<Vec<_>>());
    names
        .into_iter()
        .filter_map(|name| {
            let property = properties.get(name)?;
            let default =
                if required.contains(&name) { None } else { Some(defaults.get(name).cloned().unwrap_or(Value::Null)) };
            let ty = schema_type(property)
                .or_else(|| default.as_ref().and_then(ParamType::of_value))
                .unwrap_or(ParamType::Table);
            let doc = property.get("description").and_then(Value::as_str).unwrap_or_default();
            Some(ParamSpec { name: name.to_string(), ty, default, doc: one_line(doc) })
        })
        .collect()
}

/// The one parameter type a property schema admits (`null` aside), if it admits exactly one.
fn schema_type(schema: &Value) -> Option<ParamType> {
    let types: Vec<ParamType> = match schema.get("type") {
        Some(Value::String(t)) => ParamType::of_schema_name(t).into_iter().collect(),
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).filter_map(ParamType::of_schema_name).collect(),
        _ => {
            // Enums with documented variants are `oneOf` consts; `Option` of one may be `anyOf`.
            let alternatives = schema.get("oneOf").or_else(|| schema.get("anyOf")).and_then(Value::as_array);
            match alternatives {
                Some(alts) => alts.iter().filter_map(schema_type).collect(),
                None => schema
                    .get("const")
                    .or_else(|| schema.get("enum")?.get(0))
                    .and_then(ParamType::of_value)
                    .into_iter()
                    .collect(),
            }
        }
    };
    let first = *types.first()?;
    types.iter().all(|t| *t == first).then_some(first)
}

/// A doc comment on one line: rustdoc lines joined by single spaces.
fn one_line(doc: &str) -> String {
    doc.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The field names serde's derived `Deserialize` of `P` expects, in declaration order.
///
/// A derived struct deserializer hands its field list to `deserialize_struct`; this asks for it
/// with a deserializer that records the list and then refuses to go on.
fn field_names<'de, P: Deserialize<'de>>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    let _ = P::deserialize(FieldProbe(&mut fields));
    fields
}

/// See [`field_names`].
struct FieldProbe<'a>(&'a mut &'static [&'static str]);

impl<'de> Deserializer<'de> for FieldProbe<'_> {
    type Error = serde::de::value::Error;

    fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Self::Error> {
        Err(serde::de::Error::custom("not a struct"))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Self::Error> {
        *self.0 = fields;
        Err(serde::de::Error::custom("field names recorded"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option
        unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
    }
}

/// Parses a parameter table into `P`, which should be `#[serde(deny_unknown_fields)]` with
/// `#[serde(default)]` where the manifest declares defaults.
///
/// The error is a [`ModuleError`] of kind `BadParameters` whose message names the plugin and,
/// via serde, the key at fault: ``plugin `ideal-drift`: bad parameters: unknown field `fo`,
/// expected `iou` or `seed_offset` ``.
pub fn parse_params<P: DeserializeOwned>(plugin: &str, params: &Value) -> Result<P, ModuleError> {
    let value = match params {
        // An absent table means "all defaults".
        Value::Null => Value::Object(serde_json::Map::new()),
        Value::Object(_) => params.clone(),
        other => {
            return Err(ModuleError::bad_parameters(format!(
                "plugin `{plugin}`: bad parameters: expected a table, got `{other}`"
            )));
        }
    };
    // The key path names the parameter even when serde's own message does not ("invalid type").
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        if path.is_empty() || path == "." {
            ModuleError::bad_parameters(format!("plugin `{plugin}`: bad parameters: {inner}"))
        } else {
            ModuleError::bad_parameters(format!("plugin `{plugin}`: parameter `{path}`: {inner}"))
        }
    })
}

/// A parameter check failed: builds the `BadParameters` error naming the plugin and key.
pub fn bad_param(plugin: &str, key: &str, why: impl std::fmt::Display) -> ModuleError {
    ModuleError::bad_parameters(format!("plugin `{plugin}`: parameter `{key}`: {why}"))
}

#[cfg(test)]
mod tests;
