//! Derivation of parameter specs from a struct, and strict parsing.

use super::*;
use crate::core::modules::ModuleErrorKind;
use serde_json::json;

#[derive(Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct P {
    #[serde(default)]
    k: u32,
    #[serde(default)]
    name: String,
}

#[test]
fn unknown_key_names_plugin_and_key() {
    let e = parse_params::<P>("demo", &json!({"k": 2, "kk": 1})).unwrap_err();
    assert_eq!(e.kind, ModuleErrorKind::BadParameters);
    assert!(e.message.contains("plugin `demo`"), "{}", e.message);
    assert!(e.message.contains("`kk`"), "{}", e.message);
}

#[test]
fn wrong_type_is_an_error_and_null_means_defaults() {
    let e = parse_params::<P>("demo", &json!({"k": "two"})).unwrap_err();
    assert!(e.message.contains("plugin `demo`"), "{}", e.message);
    let p = parse_params::<P>("demo", &Value::Null).unwrap();
    assert_eq!(p, P { k: 0, name: String::new() });
    let e = parse_params::<P>("demo", &json!([1])).unwrap_err();
    assert!(e.message.contains("expected a table"), "{}", e.message);
}

/// How a mode is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "kebab-case")]
enum Mode {
    /// The first.
    #[default]
    FirstOne,
    /// The second.
    Second,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct Every {
    /// Required ratio,
    /// on two lines.
    ratio: f64,
    /// A documented enum.
    #[serde(default)]
    mode: Mode,
    /// Count.
    #[serde(default = "five")]
    count: u64,
    /// Renamed key.
    #[serde(default, rename = "label-text")]
    label: String,
    /// A list.
    #[serde(default)]
    names: Vec<String>,
    /// A flag.
    #[serde(default = "yes")]
    flag: bool,
    /// Optional bound.
    #[serde(default)]
    bound: Option<f64>,
}

fn five() -> u64 {
    5
}

fn yes() -> bool {
    true
}

impl Default for Every {
    fn default() -> Self {
        Self {
            ratio: 0.0,
            mode: Mode::default(),
            count: 5,
            label: String::new(),
            names: vec![],
            flag: true,
            bound: None,
        }
    }
}

#[test]
fn specs_follow_the_struct_in_field_order() {
    let specs = param_specs::<Every>();
    let rows: Vec<(&str, ParamType, Option<Value>, &str)> =
        specs.iter().map(|p| (p.name.as_str(), p.ty, p.default.clone(), p.doc.as_str())).collect();
    assert_eq!(
        rows,
        [
            ("ratio", ParamType::Float, None, "Required ratio, on two lines."),
            ("mode", ParamType::String, Some(json!("first-one")), "A documented enum."),
            ("count", ParamType::Integer, Some(json!(5)), "Count."),
            ("label-text", ParamType::String, Some(json!("")), "Renamed key."),
            ("names", ParamType::List, Some(json!([])), "A list."),
            ("flag", ParamType::Bool, Some(json!(true)), "A flag."),
            ("bound", ParamType::Float, Some(Value::Null), "Optional bound."),
        ]
    );
}

#[test]
fn derived_defaults_parse_back_to_default() {
    let mut table: serde_json::Map<String, Value> =
        param_specs::<Every>().into_iter().filter_map(|p| Some((p.name, p.default?))).collect();
    table.insert("ratio".into(), json!(0.0));
    let parsed: Every = parse_params("demo", &Value::Object(table)).unwrap();
    assert_eq!(parsed, Every::default());
}

#[test]
fn a_struct_without_fields_has_no_params() {
    #[derive(Default, Serialize, Deserialize, JsonSchema)]
    #[serde(deny_unknown_fields)]
    struct NoParams {}
    assert!(param_specs::<NoParams>().is_empty());
}
