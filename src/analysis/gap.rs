//! The explained gap: does simulated perception with a detector's measured shortcomings predict
//! the detector's SR?
//!
//! The paper attributes the gap between the bounds and its ESAM variants to missed detections,
//! loose boxes, false positives and distorted aspect ratios. Here a bound arm base swept over up
//! to four of those (the *grid*: `ideal-masking -> ideal-drift -> ideal-aspect ->
//! ideal-false-positives`, audited) is the model, and each real arm is placed in it at its own
//! audited values:
//!
//! - Factors ([`Factor`]), all from the perception audit, so one measurement places both sides:
//!   retention (matched at IoU 0.25 over ideal), the IoU of the matched objects (`iou_sum /
//!   matched`: the paper's instance IoU counts a missed object as 0, so it would move with
//!   retention), false positives per viewpoint (unmatched detections per time node) and the
//!   aspect factor of the matched boxes.
//! - Each swept key of the grid is assigned the factor it moves most (its marginal means' range
//!   over the factor's range across the grid). Grid points sit at their measured values; between
//!   them the map from grid position to measured values is multilinear ([`super::interp`]), and a
//!   real arm is placed by inverting it, so couplings (a stretched box also has a lower IoU) are
//!   accounted for. Factors no key sweeps are not modelled; the row shows them.
//! - Outside the grid's hull the placement is clamped to the grid's edge: the prediction is the
//!   edge's SR, never an extrapolation, and the row names the clamped factors.
//! - The predicted SR is the multilinear interpolation of the cells' SR; its 95% interval
//!   combines the cells' binomial variances with the interpolation weights (Agresti-Coull
//!   estimates, so a cell at 0 or 1 still counts). The difference measured - predicted gets the
//!   two variances summed: conservative, as both run on the same episodes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::interp::{interpolate, interpolate_vec, invert, level_index, weights};
use super::stats::{Rate, Z95};
use super::{ArmSummary, MeasuredPerception};
use crate::config::Role;

/// A measured perception factor of the explained gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Factor {
    /// Matched ideal objects over ideal objects.
    Retention,
    /// Mean IoU of the matched objects.
    Iou,
    /// Unmatched detections per viewpoint (time node).
    FalsePositives,
    /// One-axis stretch at fixed volume of the matched boxes.
    Aspect,
}

impl Factor {
    /// Every factor, in table order.
    pub const ALL: [Factor; 4] = [Factor::Retention, Factor::Iou, Factor::FalsePositives, Factor::Aspect];

    /// The factor's value in an audit.
    pub fn of(self, m: &MeasuredPerception) -> f64 {
        match self {
            Factor::Retention => m.retention,
            Factor::Iou => m.matched_iou,
            Factor::FalsePositives => m.fp_per_viewpoint,
            Factor::Aspect => m.aspect_factor,
        }
    }

    /// Its name in the report.
    pub fn label(self) -> &'static str {
        match self {
            Factor::Retention => "retention",
            Factor::Iou => "matched IoU",
            Factor::FalsePositives => "FP / viewpoint",
            Factor::Aspect => "aspect factor",
        }
    }
}

/// A value with a 95% interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Point estimate.
    pub value: f64,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

/// One swept key of the grid and the factor it moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapAxis {
    /// The swept key.
    pub key: String,
    /// The factor assigned to it.
    pub factor: Factor,
    /// The key's values, increasing.
    pub nominal: Vec<f64>,
    /// The factor's mean measured value over the cells of each level.
    pub measured: Vec<f64>,
}

/// One real arm placed in the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapRow {
    /// Arm name.
    pub arm: String,
    /// Its planner.
    pub planner: String,
    /// Its measured factors, in [`Factor::ALL`] order.
    pub factors: Vec<(Factor, f64)>,
    /// Where it was placed, in the grid keys' values (one per axis).
    pub position: Vec<f64>,
    /// SR interpolated at the position.
    pub predicted: Interval,
    /// Its own SR.
    pub sr: Rate,
    /// Measured minus predicted SR.
    pub difference: Interval,
    /// Factors clamped to the grid's edge (the arm lies outside the grid there).
    pub clamped: Vec<Factor>,
}

impl GapRow {
    /// Whether the difference interval holds 0: the grid's factors account for the arm's SR.
    pub fn explained(&self) -> bool {
        self.difference.lo <= 0.0 && 0.0 <= self.difference.hi
    }
}

/// The explained-gap analysis of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExplainedGap {
    /// The bound arm base of the grid.
    pub grid_base: String,
    /// Its planner.
    pub planner: String,
    /// Grid cells (arms).
    pub cells: usize,
    /// The grid's axes.
    pub axes: Vec<GapAxis>,
    /// Factors no axis sweeps, with their range over the grid (not modelled).
    pub unmodelled: Vec<(Factor, f64, f64)>,
    /// One row per audited real arm.
    pub rows: Vec<GapRow>,
}

/// A candidate grid: keys, their levels, and the arm of every cell in row-major order.
struct Grid<'a> {
    keys: Vec<String>,
    levels: Vec<Vec<f64>>,
    cells: Vec<&'a ArmSummary>,
}

fn grid_of<'a>(members: &[&'a ArmSummary]) -> Option<Grid<'a>> {
    let first = members.first()?;
    let keys: Vec<String> = first.swept.keys().cloned().collect();
    if keys.is_empty() || keys.len() > Factor::ALL.len() {
        return None;
    }
    let ok = |a: &&ArmSummary| a.has_results() && a.perception.is_some() && a.swept.len() == keys.len();
    if !members.iter().all(ok) {
        return None;
    }
    let mut levels: Vec<Vec<f64>> = Vec::new();
    for k in &keys {
        let mut v: Vec<f64> = members.iter().map(|a| a.swept.get(k).copied()).collect::<Option<_>>()?;
        v.sort_by(f64::total_cmp);
        v.dedup();
        levels.push(v);
    }
    let size: usize = levels.iter().map(Vec::len).product();
    if size != members.len() {
        return None;
    }
    let mut cells: Vec<Option<&ArmSummary>> = vec![None; size];
    for a in members {
        let mut idx = 0;
        for (k, lv) in keys.iter().zip(&levels) {
            idx = idx * lv.len() + lv.iter().position(|v| *v == a.swept[k])?;
        }
        cells[idx] = Some(a);
    }
    Some(Grid { keys, levels, cells: cells.into_iter().collect::<Option<_>>()? })
}

fn range(v: impl IntoIterator<Item = f64>) -> (f64, f64) {
    v.into_iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
}

/// The best assignment of factors to axes (each axis a different factor, the most summed
/// effect); `None` unless every axis moves its factor by at least a tenth of its range.
fn assign(effect: &[[f64; 4]]) -> Option<Vec<usize>> {
    fn go(effect: &[[f64; 4]], j: usize, used: &mut Vec<usize>, best: &mut Option<(f64, Vec<usize>)>) {
        if j == effect.len() {
            let score: f64 = used.iter().enumerate().map(|(j, &q)| effect[j][q]).sum();
            if best.as_ref().is_none_or(|b| score > b.0) {
                *best = Some((score, used.clone()));
            }
            return;
        }
        for q in 0..4 {
            if !used.contains(&q) && effect[j][q] >= 0.1 {
                used.push(q);
                go(effect, j + 1, used, best);
                used.pop();
            }
        }
    }
    let mut best = None;
    go(effect, 0, &mut Vec::new(), &mut best);
    best.map(|b| b.1)
}

/// The explained gap of `arms`: the grid is the audited bound base with the most swept keys
/// (then the most arms) that forms a complete product; `None` without one or without an
/// audited real arm.
pub(super) fn explained_gap(arms: &[ArmSummary]) -> Option<ExplainedGap> {
    let mut bases: Vec<&str> = Vec::new();
    for a in arms.iter().filter(|a| a.role == Role::Bound && !a.swept.is_empty()) {
        if !bases.contains(&a.base.as_str()) {
            bases.push(&a.base);
        }
    }
    let reals: Vec<&ArmSummary> =
        arms.iter().filter(|a| a.role == Role::Real && a.has_results() && a.perception.is_some()).collect();
    if reals.is_empty() {
        return None;
    }
    let mut best: Option<(String, Grid, Vec<usize>)> = None;
    for base in bases {
        let members: Vec<&ArmSummary> = arms.iter().filter(|a| a.base == base && a.role == Role::Bound).collect();
        let Some(g) = grid_of(&members) else { continue };
        let values = |c: &ArmSummary, q: usize| c.perception.as_ref().map_or(0.0, |m| Factor::ALL[q].of(m));
        let span: Vec<f64> = (0..4)
            .map(|q| {
                let (lo, hi) = range(g.cells.iter().map(|c| values(c, q)));
                hi - lo
            })
            .collect();
        let effect: Vec<[f64; 4]> = (0..g.keys.len())
            .map(|j| {
                let mut e = [0.0; 4];
                for (q, slot) in e.iter_mut().enumerate() {
                    let (lo, hi) = range(marginal(&g, j, &|c| values(c, q)));
                    *slot = if span[q] > 1e-9 { (hi - lo) / span[q] } else { 0.0 };
                }
                e
            })
            .collect();
        let Some(assignment) = assign(&effect) else { continue };
        let better =
            best.as_ref().is_none_or(|(_, b, _)| (g.keys.len(), g.cells.len()) > (b.keys.len(), b.cells.len()));
        if better {
            best = Some((base.to_string(), g, assignment));
        }
    }
    let (grid_base, g, assignment) = best?;
    let factors: Vec<Factor> = assignment.iter().map(|&q| Factor::ALL[q]).collect();
    let dims: Vec<usize> = g.levels.iter().map(Vec::len).collect();
    let measured_of = |c: &ArmSummary, f: Factor| c.perception.as_ref().map_or(0.0, |m| f.of(m));
    let scale: Vec<f64> = factors
        .iter()
        .map(|&f| {
            let (lo, hi) = range(g.cells.iter().map(|c| measured_of(c, f)));
            (hi - lo).max(1e-9)
        })
        .collect();
    let cell_vectors: Vec<Vec<f64>> =
        g.cells.iter().map(|c| factors.iter().zip(&scale).map(|(&f, s)| measured_of(c, f) / s).collect()).collect();
    let axes: Vec<GapAxis> = (0..dims.len())
        .map(|j| GapAxis {
            key: g.keys[j].clone(),
            factor: factors[j],
            nominal: g.levels[j].clone(),
            measured: marginal(&g, j, &|c| measured_of(c, factors[j])),
        })
        .collect();
    let unmodelled = Factor::ALL
        .iter()
        .filter(|f| !factors.contains(f))
        .map(|&f| {
            let (lo, hi) = range(g.cells.iter().map(|c| measured_of(c, f)));
            (f, lo, hi)
        })
        .collect();
    let sr: Vec<f64> = g.cells.iter().map(|c| c.sr.value).collect();
    let rows = reals
        .iter()
        .map(|r| {
            let m =
                r.perception.as_ref().map(|m| factors.iter().map(|f| f.of(m)).collect::<Vec<_>>()).unwrap_or_default();
            let target: Vec<f64> = m.iter().zip(&scale).map(|(v, s)| v / s).collect();
            // Start from each axis's own marginal, the answer when the factors do not interact.
            let start: Vec<f64> = axes.iter().zip(&m).map(|(a, v)| monotone_index(&a.measured, *v)).collect();
            let p = invert(&dims, &cell_vectors, &target, &start);
            let value = interpolate(&dims, &sr, &p.u);
            let var: f64 = weights(&dims, &p.u)
                .iter()
                .map(|&(i, w)| {
                    let c = &g.cells[i].sr;
                    let pt = (c.k as f64 + 2.0) / (c.n as f64 + 4.0);
                    w * w * pt * (1.0 - pt) / (c.n as f64 + 4.0)
                })
                .sum();
            let half = Z95 * var.sqrt();
            let predicted = Interval { value, lo: (value - half).max(0.0), hi: (value + half).min(1.0) };
            let pm = (r.sr.k as f64 + 2.0) / (r.sr.n as f64 + 4.0);
            let dvar = var + pm * (1.0 - pm) / (r.sr.n as f64 + 4.0);
            let diff = r.sr.value - value;
            let dhalf = Z95 * dvar.sqrt();
            let position = p.u.iter().zip(&g.levels).map(|(u, lv)| nominal_at(lv, *u)).collect();
            let clamped = p.clamped.iter().zip(&factors).filter(|(c, _)| **c).map(|(_, f)| *f).collect();
            GapRow {
                arm: r.name.clone(),
                planner: r.planner_label.clone(),
                factors: r
                    .perception
                    .as_ref()
                    .map(|m| Factor::ALL.iter().map(|f| (*f, f.of(m))).collect())
                    .unwrap_or_default(),
                position,
                predicted,
                sr: r.sr,
                difference: Interval { value: diff, lo: diff - dhalf, hi: diff + dhalf },
                clamped,
            }
        })
        .collect();
    let planner = g.cells[0].planner_label.clone();
    Some(ExplainedGap { grid_base, planner, cells: g.cells.len(), axes, unmodelled, rows })
}

/// The mean of `value` over the cells of each level of axis `j`.
fn marginal(g: &Grid, j: usize, value: &dyn Fn(&ArmSummary) -> f64) -> Vec<f64> {
    let dims: Vec<usize> = g.levels.iter().map(Vec::len).collect();
    let stride: usize = dims[j + 1..].iter().product();
    let mut sums: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for (i, c) in g.cells.iter().enumerate() {
        let e = sums.entry((i / stride) % dims[j]).or_default();
        e.0 += value(c);
        e.1 += 1;
    }
    sums.values().map(|(s, n)| s / *n as f64).collect()
}

/// [`level_index`] over measured level values that may decrease along the axis.
fn monotone_index(measured: &[f64], v: f64) -> f64 {
    if measured.first() <= measured.last() {
        level_index(measured, v)
    } else {
        let neg: Vec<f64> = measured.iter().map(|x| -x).collect();
        level_index(&neg, -v)
    }
}

/// The key's value at fractional level `u` (linear between levels).
fn nominal_at(levels: &[f64], u: f64) -> f64 {
    interpolate_vec(&[levels.len()], &levels.iter().map(|v| vec![*v]).collect::<Vec<_>>(), &[u], 1)[0]
}

#[cfg(test)]
#[path = "gap_tests.rs"]
mod tests;
