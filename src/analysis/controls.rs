//! Control variables: where an arm sits on the retention and drift curves, read through the
//! plugins' own declarations ([`vlnbound_plugin_host::Control`] in each manifest) rather than
//! from parameter names the harness would have to know.
//!
//! A plugin says "my parameter `p` sets quantity `q`"; an arm's value of `q` is then the value
//! of `p` in the first of its stages whose plugin declares `q` (sweep values included), unless
//! the arm gives a measured proxy for `q`. The analyses key curves and arm controls by the
//! names they always had ([`RETENTION`], [`DRIFT`]), so their output does not depend on what a
//! plugin calls its parameter.

use std::collections::BTreeMap;

use vlnbound_plugin_host::{Control, Quantity, SearchPath};

use crate::config::{ArmSpec, Experiment};

/// Key of the retention curves and of [`Quantity::Retention`] in arm controls and `measured`.
pub const RETENTION: &str = "retention";

/// Key of the drift curves and of [`Quantity::Iou`] in arm controls and `measured`.
pub const DRIFT: &str = "target_iou";

/// The key under which the analyses and the report write `quantity`.
pub fn curve_key(quantity: Quantity) -> &'static str {
    match quantity {
        Quantity::Retention => RETENTION,
        Quantity::Iou => DRIFT,
    }
}

/// The control variables the perception plugins of an experiment declare, by the plugin name
/// (or path) a stage gives.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Declarations {
    by_plugin: BTreeMap<String, Control>,
}

impl Declarations {
    /// No declarations: no stage sets a control (measured proxies still count).
    pub fn new() -> Self {
        Self::default()
    }

    /// Records that `plugin` declares `control`.
    pub fn insert(&mut self, plugin: impl Into<String>, control: Control) {
        self.by_plugin.insert(plugin.into(), control);
    }

    /// What `plugin` declares, if anything.
    pub fn get(&self, plugin: &str) -> Option<&Control> {
        self.by_plugin.get(plugin)
    }

    /// Reads the declaration of every stage plugin of `exp` from its loaded manifest, found on
    /// the experiment's search path as the run finds it. A plugin that cannot be loaded (say, a
    /// merge on a machine without it) declares nothing: its arms get no control from it, which
    /// is logged.
    pub fn discover(exp: &Experiment) -> Self {
        let search = SearchPath::standard(&exp.plugin_dirs);
        let mut out = Self::new();
        let mut seen = std::collections::BTreeSet::new();
        for stage in exp.arms.iter().flat_map(|a| &a.stages) {
            if !seen.insert(stage.plugin.as_str()) {
                continue;
            }
            match crate::run::modules::open(&search, exp, crate::run::modules::Wanted::of_stage(stage)) {
                Ok(lib) => {
                    if let Some(c) = lib.control() {
                        out.insert(stage.plugin.clone(), c.clone());
                    }
                }
                Err(e) => tracing::warn!("no control variable read for `{}`: {e}", stage.plugin),
            }
        }
        out
    }

    /// The control values of `arm` by curve key: for each quantity, the arm's measured proxy
    /// if it has one, else the declared parameter of the first stage whose plugin sets it.
    pub fn arm_controls(&self, arm: &ArmSpec) -> BTreeMap<String, f64> {
        let mut out = BTreeMap::new();
        for quantity in Quantity::ALL {
            let key = curve_key(quantity);
            let declared = || {
                arm.stages.iter().find_map(|s| {
                    let c = self.get(&s.plugin).filter(|c| c.quantity == quantity)?;
                    s.params.get(&c.param).and_then(serde_json::Value::as_f64)
                })
            };
            if let Some(v) = arm.measured.get(key).copied().or_else(declared) {
                out.insert(key.to_string(), v);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    const TOML: &str = r#"
[experiment]
name = "t"
[dataset]
kind = "synthetic"
houses = 1
[[arms]]
name = "keep"
[[arms.perception]]
plugin = "keeper"
params = { retention = 0.9 }
sweep = { keep_fraction = [0.25, 0.75] }
[[arms]]
name = "stacked"
[[arms.perception]]
plugin = "keeper"
params = { keep_fraction = 0.5 }
[[arms.perception]]
plugin = "ideal-drift"
params = { target_iou = 0.3 }
[[arms]]
name = "real"
role = "real"
measured = { retention = 0.4 }
[[arms.perception]]
plugin = "keeper"
params = { keep_fraction = 1.0 }
"#;

    fn declarations() -> Declarations {
        let mut d = Declarations::new();
        d.insert("keeper", Control { param: "keep_fraction".into(), quantity: Quantity::Retention });
        d.insert("ideal-drift", Control { param: "target_iou".into(), quantity: Quantity::Iou });
        d
    }

    #[test]
    fn an_arm_controls_what_its_plugins_declare_whatever_the_parameter_is_called() {
        let exp = crate::config::parse(Path::new("t.toml"), TOML).unwrap();
        let d = declarations();
        let controls: Vec<(&str, BTreeMap<String, f64>)> =
            exp.arms.iter().map(|a| (a.name.as_str(), d.arm_controls(a))).collect();
        let map = |kv: &[(&str, f64)]| kv.iter().map(|(k, v)| (k.to_string(), *v)).collect::<BTreeMap<_, _>>();
        assert_eq!(
            controls,
            [
                // `retention` is just a parameter of `keeper`; its control is `keep_fraction`.
                ("keep[keep_fraction=0.25]", map(&[(RETENTION, 0.25)])),
                ("keep[keep_fraction=0.75]", map(&[(RETENTION, 0.75)])),
                ("stacked", map(&[(RETENTION, 0.5), (DRIFT, 0.3)])),
                // A measured proxy wins over the declared parameter.
                ("real", map(&[(RETENTION, 0.4)])),
            ]
        );
        // Undeclared, nothing is a control.
        assert!(Declarations::new().arm_controls(&exp.arms[0]).is_empty());
    }
}
