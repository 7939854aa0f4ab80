//! The fast reactive navigator: executes the planner's subgoal with geometry-aware skills.
//!
//! Decisions this navigator makes (the paper leaves them open):
//! - **Target choice.** Among the detections carrying the subgoal's `target_label`, the first
//!   step of a subgoal picks the one nearest to the agent (box centre, 3D). When the subgoal
//!   also names a `target_viewpoint`, that viewpoint is a direction hint: the object whose
//!   horizontal heading from the agent is closest to the heading of that viewpoint is chosen
//!   (if the hint is not in `V_nav`, the nearest object is). On later steps of the same subgoal
//!   the same object is followed: same `object_id` when perception reports ids, otherwise the
//!   target-labelled box nearest to the last chosen centre. Equal costs (and several boxes with
//!   the followed id) go to the first detection in the canonical order ([`crate::order`]), not
//!   to the first in input order, so the choice does not depend on the order of the detections.
//! - **Done.** A box skill is done when `v*` is the current viewpoint ([`NavigatorOutput::Arrived`]),
//!   or when the move ends within `reach_radius_m` of `p_target` (`subgoal_done` on the move).
//!   MoveTo is done once its viewpoint is reached: in one move when the target is in `V_nav`;
//!   a target beyond it is walked to one hop per step along `NavigatorInput::route` (the loop's
//!   fewest-hop path), the subgoal kept until the move that reaches it.
//! - **Through keeps its direction.** The sign `sgn(u . n)` is fixed at the subgoal's first step;
//!   later steps orient the (re-observed) normal along that first direction, so an agent that has
//!   already passed the door is not sent back.
//! - **New plan.** No subgoal: `NeedPlan(Start)` at `t = 0`, `NeedPlan(SubgoalDone)` later.
//!   Target label not among the current detections: `NeedPlan(TargetLost)`. A box skill without
//!   `target_label`, a MoveTo without `target_viewpoint` or whose target is neither in `V_nav`
//!   nor the end of a route whose first hop is, or an empty `V_nav`: `NeedPlan(Infeasible)`.

pub mod skills;
#[cfg(test)]
mod tests;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use vlnbound_core::heading::angle_between;
use vlnbound_core::modules::{NavigatorOutput, PlanReason};
use vlnbound_core::{Detection, EpisodeContext, ModuleError, Navigator, NavigatorInput, Skill, Subgoal, heading_of};

use crate::AgentError;
use crate::order::cmp_detections;
use skills::{CollisionRadius, approach_point, heading_vector, nearest_navigable, through_point, unit_towards};

/// Parameters of the [`SkillNavigator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavigatorConfig {
    /// `delta_safe` of the Approach skill, metres.
    pub delta_safe_m: f64,
    /// `delta_pass` of the Through skill, metres.
    pub delta_pass_m: f64,
    /// How `r_coll` is derived from the box.
    pub collision_radius: CollisionRadius,
    /// A box skill is done when a move ends this close to `p_target`, metres.
    pub reach_radius_m: f64,
}

impl Default for NavigatorConfig {
    fn default() -> Self {
        Self {
            delta_safe_m: 0.5,
            delta_pass_m: 1.0,
            collision_radius: CollisionRadius::HorizontalHalfDiagonal,
            reach_radius_m: 1.0,
        }
    }
}

impl NavigatorConfig {
    /// Checks the values: finite, non-negative distances.
    pub fn validate(&self) -> Result<(), AgentError> {
        let check = |key: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(AgentError::bad("navigator", key, format!("{v} is not a finite distance >= 0")))
            }
        };
        check("delta_safe_m", self.delta_safe_m)?;
        check("delta_pass_m", self.delta_pass_m)?;
        check("reach_radius_m", self.reach_radius_m)?;
        if let CollisionRadius::Fixed(r) = self.collision_radius {
            check("collision_radius.fixed", r)?;
        }
        Ok(())
    }
}

/// The state of the subgoal being executed.
#[derive(Debug, Clone)]
struct Active {
    subgoal: Subgoal,
    object_id: Option<String>,
    center: Point3<f64>,
    /// Through: the traversal direction fixed at the first step.
    direction: Option<Vector3<f64>>,
}

/// The geometry-aware navigator of the paper (Approach, Through) plus MoveTo.
#[derive(Debug, Clone, Default)]
pub struct SkillNavigator {
    config: NavigatorConfig,
    active: Option<Active>,
}

impl SkillNavigator {
    /// A navigator with checked parameters.
    pub fn new(config: NavigatorConfig) -> Result<Self, AgentError> {
        config.validate()?;
        Ok(Self { config, active: None })
    }

    /// The parameters.
    pub fn config(&self) -> &NavigatorConfig {
        &self.config
    }

    fn box_skill(&mut self, input: &NavigatorInput, sg: &Subgoal) -> NavigatorOutput {
        let Some(label) = sg.target_label.as_deref() else {
            return NavigatorOutput::NeedPlan(PlanReason::Infeasible);
        };
        let fresh = self.active.as_ref().is_none_or(|a| a.subgoal != *sg);
        let chosen = if fresh {
            choose_target(input, label, sg.target_viewpoint.as_deref())
        } else {
            self.active.as_ref().and_then(|a| track_target(input, label, a))
        };
        let Some(det) = chosen else {
            self.active = None;
            return NavigatorOutput::NeedPlan(PlanReason::TargetLost);
        };
        let agent = input.position_in_world;
        let fallback = heading_vector(input.heading_rad);
        let (point, direction) = match sg.skill {
            Skill::Through => {
                let forward = match self.active.as_ref().and_then(|a| if fresh { None } else { a.direction }) {
                    Some(d) => d,
                    None => unit_towards(&agent, &det.bbox.center, &fallback),
                };
                let t = through_point(&det.bbox, &forward, self.config.delta_pass_m);
                (t.point, Some(t.direction))
            }
            _ => {
                let r = self.config.collision_radius.of(&det.bbox);
                (approach_point(&agent, &det.bbox, r, self.config.delta_safe_m, &fallback), None)
            }
        };
        let Some(k) = nearest_navigable(&point, &input.navigable) else {
            self.active = None;
            return NavigatorOutput::NeedPlan(PlanReason::Infeasible);
        };
        let v = &input.navigable[k];
        if v.viewpoint == input.viewpoint {
            self.active = None;
            return NavigatorOutput::Arrived;
        }
        let subgoal_done = (v.position_in_world - point).norm() <= self.config.reach_radius_m;
        self.active = if subgoal_done {
            None
        } else {
            Some(Active { subgoal: sg.clone(), object_id: det.object_id.clone(), center: det.bbox.center, direction })
        };
        NavigatorOutput::Move { to: v.viewpoint.clone(), skill: sg.skill, target_point: Some(point), subgoal_done }
    }
}

/// The first target of a subgoal: nearest, or closest in heading to the hint viewpoint.
fn choose_target<'a>(input: &'a NavigatorInput, label: &str, hint: Option<&str>) -> Option<&'a Detection> {
    let agent = input.position_in_world;
    let hint_heading = hint.and_then(|h| input.navigable.iter().find(|v| v.viewpoint == h)).and_then(|v| {
        let d = v.position_in_world - agent;
        (d.x.hypot(d.y) > 1e-9).then(|| heading_of(d.x, d.y))
    });
    let cost = |d: &Detection| match hint_heading {
        Some(h) => {
            let c = d.bbox.center - agent;
            angle_between(heading_of(c.x, c.y), h)
        }
        None => (d.bbox.center - agent).norm(),
    };
    argmin(input.detections.iter().filter(|d| d.label == label), cost)
}

/// The same target on a later step: same id if reported, else the nearest box to the last centre.
fn track_target<'a>(input: &'a NavigatorInput, label: &str, active: &Active) -> Option<&'a Detection> {
    let same_label = || input.detections.iter().filter(move |d| d.label == label);
    if let Some(id) = active.object_id.as_deref()
        && let Some(d) = same_label().filter(|d| d.object_id.as_deref() == Some(id)).min_by(|a, b| cmp_detections(a, b))
    {
        return Some(d);
    }
    argmin(same_label(), |d| (d.bbox.center - active.center).norm())
}

/// The detection of least cost; equal costs go to the first in the canonical order, so the
/// result does not depend on the order of `items`.
fn argmin<'a>(items: impl Iterator<Item = &'a Detection>, cost: impl Fn(&Detection) -> f64) -> Option<&'a Detection> {
    let mut best: Option<(&Detection, f64)> = None;
    for d in items {
        let c = cost(d);
        let better = match best {
            None => true,
            Some((bd, bc)) => c.total_cmp(&bc).then_with(|| cmp_detections(d, bd)).is_lt(),
        };
        if better {
            best = Some((d, c));
        }
    }
    best.map(|b| b.0)
}

impl Navigator for SkillNavigator {
    fn reset(&mut self, _ctx: &EpisodeContext) -> Result<(), ModuleError> {
        self.active = None;
        Ok(())
    }

    fn step(&mut self, input: &NavigatorInput) -> Result<NavigatorOutput, ModuleError> {
        let Some(sg) = input.subgoal.as_ref() else {
            self.active = None;
            return Ok(NavigatorOutput::NeedPlan(if input.t == 0 {
                PlanReason::Start
            } else {
                PlanReason::SubgoalDone
            }));
        };
        Ok(match sg.skill {
            Skill::MoveTo => {
                self.active = None;
                match sg.target_viewpoint.as_deref() {
                    Some(v) if v == input.viewpoint => NavigatorOutput::Arrived,
                    Some(v) if input.navigable.iter().any(|n| n.viewpoint == v) => NavigatorOutput::Move {
                        to: v.to_string(),
                        skill: Skill::MoveTo,
                        target_point: None,
                        subgoal_done: true,
                    },
                    Some(v) => match (input.route.first(), input.route.last()) {
                        (Some(next), Some(last))
                            if last == v && input.navigable.iter().any(|n| n.viewpoint == *next) =>
                        {
                            NavigatorOutput::Move {
                                to: next.clone(),
                                skill: Skill::MoveTo,
                                target_point: None,
                                subgoal_done: false,
                            }
                        }
                        _ => NavigatorOutput::NeedPlan(PlanReason::Infeasible),
                    },
                    None => NavigatorOutput::NeedPlan(PlanReason::Infeasible),
                }
            }
            Skill::Approach | Skill::Through => self.box_skill(input, sg),
        })
    }
}
