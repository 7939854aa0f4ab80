//! Which planner an arm runs, as one short label the run table, the report and `config check`
//! print, and by which the analyses keep arms of different planners apart.
//!
//! Two arms have the same planner when their planner specs (source and parameters) are equal;
//! the label says so: the planner's name, its parameters when they are short, and a digest of
//! long parameters only when two different specs of one experiment would otherwise share a
//! label (the report lists every planner's full parameters).

use std::path::Path;

use vlnbound_core::hash::fnv1a;

use crate::config::{ArmSpec, Experiment, ModuleSource, ModuleSpec};

/// Parameters longer than this (compact JSON) are shown as a digest in the label.
const INLINE_PARAMS: usize = 40;

/// The planner `arm` runs: its own override, else the experiment's default.
pub fn planner_of<'a>(exp: &'a Experiment, arm: &'a ArmSpec) -> &'a ModuleSpec {
    arm.planner.as_ref().unwrap_or(&exp.planner)
}

/// The planner's name: a built-in's kind, or `plugin <name>` (a library path by its file name).
pub fn planner_name(spec: &ModuleSpec) -> String {
    match &spec.source {
        ModuleSource::Builtin(kind) => kind.clone(),
        ModuleSource::Plugin(p) => {
            let short = Path::new(p).file_name().map_or_else(|| p.clone(), |f| f.to_string_lossy().into_owned());
            format!("plugin {short}")
        }
        ModuleSource::Command(argv) => format!("command {}", argv.join(" ")),
    }
}

/// The planner and its mode as a legend names it: `landmark grounded` for the paper-faithful
/// mode (`grounded = true`), `llm default mode`; other planners by name alone.
pub fn planner_mode(spec: &ModuleSpec) -> String {
    let name = planner_name(spec);
    let has_modes = matches!(&spec.source, ModuleSource::Builtin(k) if k == "landmark" || k == "llm");
    if !has_modes {
        return name;
    }
    let grounded = spec.params.get("grounded").and_then(serde_json::Value::as_bool).unwrap_or(false);
    if grounded { format!("{name} grounded") } else { format!("{name} default mode") }
}

/// The planner's parameters as compact JSON, `None` when it has none.
pub fn planner_params(spec: &ModuleSpec) -> Option<String> {
    let empty = match &spec.params {
        serde_json::Value::Null => true,
        serde_json::Value::Object(m) => m.is_empty(),
        _ => false,
    };
    if empty { None } else { serde_json::to_string(&spec.params).ok() }
}

/// The label of a planner on its own: `landmark`, `random-walk {"moves":30}`, or `llm` when
/// the parameters are too long to show.
pub fn planner_label(spec: &ModuleSpec) -> String {
    let name = planner_name(spec);
    match planner_params(spec) {
        Some(p) if p.len() <= INLINE_PARAMS => format!("{name} {p}"),
        _ => name,
    }
}

/// [`planner_label`] with a digest of long parameters (over their compact JSON, so equal
/// specs share it): `llm #1a2b3c`.
pub fn planner_label_with_digest(spec: &ModuleSpec) -> String {
    match planner_params(spec) {
        Some(p) if p.len() > INLINE_PARAMS => {
            format!("{} #{:06x}", planner_name(spec), fnv1a(p.as_bytes()) & 0xff_ffff)
        }
        _ => planner_label(spec),
    }
}

/// The planner label of every arm of `exp`, in arm order: [`planner_label`], with the digest
/// wherever two different specs would share a label.
pub fn arm_planner_labels(exp: &Experiment) -> Vec<String> {
    let specs: Vec<&ModuleSpec> = exp.arms.iter().map(|a| planner_of(exp, a)).collect();
    let short: Vec<String> = specs.iter().map(|s| planner_label(s)).collect();
    specs
        .iter()
        .zip(&short)
        .map(|(spec, label)| {
            let clash = specs.iter().zip(&short).any(|(other, l)| l == label && other.params != spec.params);
            if clash { planner_label_with_digest(spec) } else { label.clone() }
        })
        .collect()
}

/// The distinct planner labels of `exp`'s arms ([`arm_planner_labels`]), in arm order, each
/// with its full parameters.
pub fn planners(exp: &Experiment) -> Vec<(String, Option<String>)> {
    let mut out: Vec<(String, Option<String>)> = Vec::new();
    for (arm, label) in exp.arms.iter().zip(arm_planner_labels(exp)) {
        if !out.iter().any(|(l, _)| *l == label) {
            out.push((label, planner_params(planner_of(exp, arm))));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(source: ModuleSource, params: serde_json::Value) -> ModuleSpec {
        ModuleSpec { source, params, key_path: "planner".into(), location: None, placement: Default::default() }
    }

    #[test]
    fn labels_name_the_planner_and_tell_parameters_apart() {
        let landmark = spec(ModuleSource::Builtin("landmark".into()), serde_json::json!({}));
        assert_eq!(planner_label(&landmark), "landmark");
        let walk = spec(ModuleSource::Builtin("random-walk".into()), serde_json::json!({"moves": 30}));
        assert_eq!(planner_label(&walk), r#"random-walk {"moves":30}"#);
        let long = |model: &str| {
            spec(
                ModuleSource::Builtin("llm".into()),
                serde_json::json!({"client": {"base_url": "http://127.0.0.1:8080/v1", "model": model}}),
            )
        };
        assert_eq!(planner_label(&long("gemma")), "llm");
        let (a, b) = (planner_label_with_digest(&long("gemma")), planner_label_with_digest(&long("qwen")));
        assert!(a.starts_with("llm #") && b.starts_with("llm #") && a != b, "{a} {b}");
        assert_eq!(a, planner_label_with_digest(&long("gemma")));
        let plugin = spec(ModuleSource::Plugin("/x/libvlnbound_follow.so".into()), serde_json::Value::Null);
        assert_eq!(planner_label(&plugin), "plugin libvlnbound_follow.so");
    }

    #[test]
    fn a_digest_appears_only_where_two_planners_would_share_a_label() {
        let client = |model: &str| {
            format!(
                "[arms.planner]\nkind = \"llm\"\n[arms.planner.params.client]\nbase_url = \"http://127.0.0.1:8080/v1\"\nmodel = \"{model}\"\n"
            )
        };
        let arm = |name: &str, planner: &str| {
            format!("[[arms]]\nname = \"{name}\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\n{planner}")
        };
        let head = "[experiment]\nname = \"t\"\n[dataset]\nkind = \"synthetic\"\nhouses = 1\n";
        let one = format!("{head}{}{}", arm("a", &client("gemma")), arm("b", ""));
        let exp = crate::config::parse(Path::new("t.toml"), &one).unwrap();
        assert_eq!(arm_planner_labels(&exp), ["llm", "landmark"]);
        let two = format!("{one}{}", arm("c", &client("qwen")));
        let exp = crate::config::parse(Path::new("t.toml"), &two).unwrap();
        let labels = arm_planner_labels(&exp);
        assert!(
            labels[0].starts_with("llm #") && labels[2].starts_with("llm #") && labels[0] != labels[2],
            "{labels:?}"
        );
        assert_eq!(labels[1], "landmark");
        assert_eq!(planners(&exp).len(), 3);
    }
}
