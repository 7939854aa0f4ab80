//! Sweeps beyond the retention and drift curves: SR over any swept parameter.
//!
//! - A bound arm base with exactly one swept key that is not on a retention or IoU curve
//!   (`core_k`, `mean_per_viewpoint`, `factor`, `grounded`) gives a [`SweepCurve`]: SR vs that key.
//! - A bound arm base with exactly two swept keys gives a [`SweepGrid`]: SR per cell, drawn as a
//!   family of SR curves over the first key, one per value of the second. The first key is the
//!   one a plugin declares as its control (retention, IoU) when exactly one is, else the one with
//!   more values (then the first by name), so `rho x false positives` runs along rho.
//!
//! Swept values that are numbers count as they are, booleans as 0 and 1; an arm with another
//! kind of swept value (a string) is left out of these sweeps. Arms that failed everywhere are
//! left out (they have no SR); a grid keeps the cells it has.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use super::curves::CurvePoint;
use super::stats::Rate;
use super::{ArmSummary, Curve};
use crate::config::Role;

/// SR over one swept parameter of one arm base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepCurve {
    /// Arm base name.
    pub base: String,
    /// The swept key.
    pub key: String,
    /// The planner of its arms.
    pub planner: String,
    /// Points sorted by the key's value.
    pub points: Vec<CurvePoint>,
}

/// One cell of a [`SweepGrid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridCell {
    /// Arm name.
    pub arm: String,
    /// Value of [`SweepGrid::x_key`].
    pub x: f64,
    /// Value of [`SweepGrid::y_key`].
    pub y: f64,
    /// Success rate with interval.
    pub sr: Rate,
    /// Mean SPL.
    pub spl: f64,
    /// Mean S_match.
    pub s_match: f64,
}

/// SR over two swept parameters of one arm base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepGrid {
    /// Arm base name.
    pub base: String,
    /// The planner of its arms.
    pub planner: String,
    /// The key along the curves (columns of the table).
    pub x_key: String,
    /// The key that tells the curves apart (rows of the table).
    pub y_key: String,
    /// Distinct values of `x_key`, increasing.
    pub xs: Vec<f64>,
    /// Distinct values of `y_key`, increasing.
    pub ys: Vec<f64>,
    /// Cells, by `y` then `x`.
    pub cells: Vec<GridCell>,
}

impl SweepGrid {
    /// The cell at `(x, y)`, if that arm ran.
    pub fn cell(&self, x: f64, y: f64) -> Option<&GridCell> {
        self.cells.iter().find(|c| c.x == x && c.y == y)
    }
}

/// The numeric value of a swept value: a number, or a boolean as 0/1.
pub fn swept_number(v: &serde_json::Value) -> Option<f64> {
    v.as_f64().or_else(|| v.as_bool().map(|b| if b { 1.0 } else { 0.0 }))
}

fn distinct(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = values.into_iter().collect();
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// The sweeps of the bound arm bases; `on_curves` are the bases already drawn as retention or
/// drift curves, `control_keys` the swept keys each base's plugins declare as controls.
pub(super) fn sweeps(
    arms: &[ArmSummary],
    on_curves: &[&Curve],
    control_keys: &BTreeMap<String, BTreeSet<String>>,
) -> (Vec<SweepCurve>, Vec<SweepGrid>) {
    let mut bases: Vec<&str> = Vec::new();
    for a in arms.iter().filter(|a| a.role == Role::Bound && !a.swept.is_empty()) {
        if !bases.contains(&a.base.as_str()) {
            bases.push(&a.base);
        }
    }
    let (mut curves, mut grids) = (Vec::new(), Vec::new());
    for base in bases {
        let members: Vec<&ArmSummary> = arms.iter().filter(|a| a.base == base && a.role == Role::Bound).collect();
        let keys: BTreeSet<&String> = members.iter().flat_map(|a| a.swept.keys()).collect();
        let live: Vec<&ArmSummary> = members
            .iter()
            .copied()
            .filter(|a| a.has_results() && keys.iter().all(|k| a.swept.contains_key(*k)))
            .collect();
        if live.is_empty() {
            continue;
        }
        let planner = live[0].planner_label.clone();
        let point = |a: &ArmSummary, x: f64| CurvePoint {
            arm: a.name.clone(),
            x,
            sr: a.sr,
            s_match: a.s_match,
            spl: a.summary.spl,
            osr: a.osr,
        };
        match keys.into_iter().collect::<Vec<_>>().as_slice() {
            [key] => {
                if on_curves.iter().any(|c| c.base == base) {
                    continue;
                }
                let mut points: Vec<CurvePoint> = live.iter().map(|a| point(a, a.swept[*key])).collect();
                points.sort_by(|p, q| p.x.total_cmp(&q.x));
                curves.push(SweepCurve { base: base.to_string(), key: (*key).clone(), planner, points });
            }
            [k1, k2] => {
                let values = |k: &str| distinct(live.iter().map(|a| a.swept[k]));
                let declared = control_keys.get(base);
                let is_control = |k: &str| declared.is_some_and(|d| d.contains(k));
                let (x_key, y_key) = match (is_control(k1), is_control(k2)) {
                    (true, false) => (*k1, *k2),
                    (false, true) => (*k2, *k1),
                    _ if values(k2).len() > values(k1).len() => (*k2, *k1),
                    _ => (*k1, *k2),
                };
                let mut cells: Vec<GridCell> = live
                    .iter()
                    .map(|a| GridCell {
                        arm: a.name.clone(),
                        x: a.swept[x_key],
                        y: a.swept[y_key],
                        sr: a.sr,
                        spl: a.summary.spl,
                        s_match: a.s_match,
                    })
                    .collect();
                cells.sort_by(|p, q| p.y.total_cmp(&q.y).then(p.x.total_cmp(&q.x)));
                grids.push(SweepGrid {
                    base: base.to_string(),
                    planner,
                    x_key: x_key.clone(),
                    y_key: y_key.clone(),
                    xs: values(x_key),
                    ys: values(y_key),
                    cells,
                });
            }
            _ => {}
        }
    }
    (curves, grids)
}
