//! Hand-computed skill geometry and the navigator's decisions on small layouts.

use std::f64::consts::FRAC_PI_6;

use nalgebra::{Point3, Vector3};
use vlnbound_core::modules::{NavigableViewpoint, NavigatorOutput, PlanReason};
use vlnbound_core::{Detection, Navigator, NavigatorInput, OrientedBox, Skill, Subgoal};

use super::skills::*;
use super::*;

fn close(a: &Point3<f64>, b: &Point3<f64>) -> bool {
    (a - b).norm() < 1e-6
}

/// A 1 m wide, 0.1 m thick, 2 m tall door at (0, 3, 1), yawed 30 deg counter-clockwise: its thin
/// axis (box y) points along (-sin 30, cos 30, 0) = (-0.5, 0.866, 0).
fn yawed_door() -> OrientedBox {
    OrientedBox::from_yaw(Point3::new(0.0, 3.0, 1.0), Vector3::new(1.0, 0.1, 2.0), FRAC_PI_6)
}

#[test]
fn approach_point_by_hand() {
    // u = (0.6, 0.8, 0); r_coll = 0.5 * sqrt(2^2 + 1^2) = 1.118034; r + delta = 1.618034.
    let b = OrientedBox::axis_aligned(Point3::new(3.0, 4.0, 0.0), Vector3::new(2.0, 1.0, 1.0));
    let r = CollisionRadius::HorizontalHalfDiagonal.of(&b);
    assert!((r - 1.118034).abs() < 1e-6);
    let p = approach_point(&Point3::origin(), &b, r, 0.5, &Vector3::y());
    assert!(close(&p, &Point3::new(3.0 - 0.970820, 4.0 - 1.294427, 0.0)), "{p}");
    // A fixed radius ignores the box.
    assert_eq!(CollisionRadius::Fixed(0.3).of(&b), 0.3);
    // Standing at the centre: u falls back on the heading direction.
    let p = approach_point(&b.center, &b, 1.0, 0.0, &Vector3::x());
    assert!(close(&p, &Point3::new(2.0, 4.0, 0.0)), "{p}");
}

#[test]
fn through_point_yawed_door_from_both_sides() {
    let door = yawed_door();
    assert_eq!(thinnest_axis(&door), 1);
    // From the south, u = +y, u . n = 0.866 > 0: p = c + n (0.05 + 1.0).
    let south = Point3::new(0.0, 0.0, 1.0);
    let t = through_point(&door, &unit_towards(&south, &door.center, &Vector3::y()), 1.0);
    assert!(close(&t.point, &Point3::new(-0.525, 3.0 + 0.909327, 1.0)), "{}", t.point);
    assert!((t.direction - Vector3::new(-0.5, 0.8660254, 0.0)).norm() < 1e-6);
    // From the north, u = -y, the sign flips: p = c - n (0.05 + 1.0).
    let north = Point3::new(0.0, 6.0, 1.0);
    let t = through_point(&door, &unit_towards(&north, &door.center, &Vector3::y()), 1.0);
    assert!(close(&t.point, &Point3::new(0.525, 3.0 - 0.909327, 1.0)), "{}", t.point);
    // u perpendicular to n: sgn(0) = +1.
    let along = door.axis(0);
    let t = through_point(&door, &along, 0.0);
    assert!(close(&t.point, &(door.center + door.axis(1) * 0.05)));
}

#[test]
fn thinnest_axis_ties_take_the_first() {
    let b = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(0.2, 0.2, 1.0));
    assert_eq!(thinnest_axis(&b), 0);
    let b = OrientedBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 0.1));
    assert_eq!(thinnest_axis(&b), 2);
}

fn nav(id: &str, x: f64, y: f64, hops: u32) -> NavigableViewpoint {
    NavigableViewpoint { viewpoint: id.into(), position_in_world: Point3::new(x, y, 1.0), hops }
}

fn det(id: &str, label: &str, b: OrientedBox) -> Detection {
    Detection { object_id: Some(id.into()), label: label.into(), score: 1.0, bbox: b, achieved_iou: None }
}

fn input(
    at: &str,
    pos: Point3<f64>,
    detections: Vec<Detection>,
    navigable: Vec<NavigableViewpoint>,
    subgoal: Option<Subgoal>,
) -> NavigatorInput {
    NavigatorInput {
        t: 1,
        viewpoint: at.into(),
        position_in_world: pos,
        heading_rad: 0.0,
        detections,
        subgoal,
        navigable,
        route: Vec::new(),
    }
}

fn through(label: &str) -> Subgoal {
    Subgoal { skill: Skill::Through, target_label: Some(label.into()), target_viewpoint: None, stop_after: false }
}

#[test]
fn nearest_navigable_breaks_ties_by_order() {
    let vs = [nav("a", 0.0, 0.0, 0), nav("b", 2.0, 0.0, 1), nav("c", 0.0, 2.0, 1)];
    assert_eq!(nearest_navigable(&Point3::new(1.9, 0.3, 1.0), &vs), Some(1));
    assert_eq!(nearest_navigable(&Point3::new(1.0, 1.0, 1.0), &vs[1..]), Some(0));
    assert_eq!(nearest_navigable(&Point3::origin(), &[]), None);
}

#[test]
fn through_moves_past_the_door_and_keeps_its_direction() {
    let door = yawed_door();
    // Viewpoints south of the door, in the doorway's direction beyond it, and off to the side.
    let navigable =
        vec![nav("s", 0.0, 0.0, 0), nav("m", 0.0, 2.0, 1), nav("beyond", -0.6, 4.2, 2), nav("side", 3.0, 3.0, 1)];
    let mut n = SkillNavigator::default();
    let sg = through("door");
    let out = n
        .step(&input(
            "s",
            Point3::new(0.0, 0.0, 1.0),
            vec![det("d", "door", door)],
            navigable.clone(),
            Some(sg.clone()),
        ))
        .unwrap();
    match out {
        NavigatorOutput::Move { to, skill, target_point, subgoal_done } => {
            assert_eq!(to, "beyond");
            assert_eq!(skill, Skill::Through);
            assert!(close(&target_point.unwrap(), &Point3::new(-0.525, 3.909327, 1.0)));
            // |(-0.6, 4.2) - (-0.525, 3.909)| = 0.30 m <= reach radius 1.0 m.
            assert!(subgoal_done);
        }
        other => panic!("expected a move, got {other:?}"),
    }
}

#[test]
fn through_not_reached_keeps_the_first_direction_from_beyond() {
    let door = yawed_door();
    let cfg = NavigatorConfig { reach_radius_m: 0.1, ..NavigatorConfig::default() };
    let mut n = SkillNavigator::new(cfg).unwrap();
    let sg = through("door");
    let step1 = vec![nav("s", 0.0, 0.0, 0), nav("n1", 0.0, 4.5, 1)];
    let out =
        n.step(&input("s", Point3::new(0.0, 0.0, 1.0), vec![det("d", "door", door)], step1, Some(sg.clone()))).unwrap();
    assert!(matches!(out, NavigatorOutput::Move { ref to, subgoal_done: false, .. } if to == "n1"), "{out:?}");
    // Now north of the door: a fresh Through would point back south; the kept direction does not.
    let step2 = vec![nav("n1", 0.0, 4.5, 0), nav("s", 0.0, 0.0, 1), nav("n2", -1.0, 5.5, 1)];
    let out = n
        .step(&input("n1", Point3::new(0.0, 4.5, 1.0), vec![det("d", "door", door)], step2.clone(), Some(sg.clone())))
        .unwrap();
    // p = (-0.525, 3.909): n1 (0.0, 4.5) is nearest of the three: arrived.
    assert_eq!(out, NavigatorOutput::Arrived);
    // A fresh navigator at n1 would aim south of the door, at (0.525, 2.091): s (0, 0) vs n1 (0, 4.5)
    // -> n1 is 2.47 m, s is 2.16 m away: it would go back.
    let mut fresh = SkillNavigator::new(cfg).unwrap();
    let out =
        fresh.step(&input("n1", Point3::new(0.0, 4.5, 1.0), vec![det("d", "door", door)], step2, Some(sg))).unwrap();
    assert!(matches!(out, NavigatorOutput::Move { ref to, .. } if to == "s"), "{out:?}");
}

#[test]
fn approach_arrives_when_the_current_viewpoint_is_nearest() {
    let table = OrientedBox::axis_aligned(Point3::new(0.0, 2.0, 0.5), Vector3::new(1.0, 1.0, 0.8));
    let navigable = vec![nav("a", 0.0, 0.0, 0), nav("b", 0.0, 3.5, 1)];
    let sg = Subgoal {
        skill: Skill::Approach,
        target_label: Some("table".into()),
        target_viewpoint: None,
        stop_after: true,
    };
    let mut n = SkillNavigator::default();
    // p = c - u (0.707 + 0.5), u nearly +y: p ~ (0, 0.8, ...): a is nearest.
    let out =
        n.step(&input("a", Point3::new(0.0, 0.0, 1.0), vec![det("t", "table", table)], navigable, Some(sg))).unwrap();
    assert_eq!(out, NavigatorOutput::Arrived);
}

#[test]
fn several_targets_nearest_or_hinted() {
    let near = OrientedBox::axis_aligned(Point3::new(3.0, 0.0, 1.0), Vector3::new(0.5, 0.5, 0.5));
    let far = OrientedBox::axis_aligned(Point3::new(0.0, 5.0, 1.0), Vector3::new(0.5, 0.5, 0.5));
    let navigable = vec![nav("o", 0.0, 0.0, 0), nav("east", 2.0, 0.0, 1), nav("north", 0.0, 4.0, 1)];
    let dets = vec![det("f", "chair", far), det("n", "chair", near)];
    let mut sg = Subgoal {
        skill: Skill::Approach,
        target_label: Some("chair".into()),
        target_viewpoint: None,
        stop_after: false,
    };
    let mut n = SkillNavigator::default();
    let out =
        n.step(&input("o", Point3::new(0.0, 0.0, 1.0), dets.clone(), navigable.clone(), Some(sg.clone()))).unwrap();
    assert!(matches!(out, NavigatorOutput::Move { ref to, .. } if to == "east"), "{out:?}");
    sg.target_viewpoint = Some("north".into());
    let mut n = SkillNavigator::default();
    let out = n.step(&input("o", Point3::new(0.0, 0.0, 1.0), dets, navigable, Some(sg))).unwrap();
    assert!(matches!(out, NavigatorOutput::Move { ref to, .. } if to == "north"), "{out:?}");
}

#[test]
fn asks_for_a_plan_with_the_right_reason() {
    let navigable = vec![nav("a", 0.0, 0.0, 0), nav("b", 2.0, 0.0, 1)];
    let mut n = SkillNavigator::default();
    let mut inp = input("a", Point3::new(0.0, 0.0, 1.0), vec![], navigable.clone(), None);
    inp.t = 0;
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Start));
    inp.t = 3;
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::SubgoalDone));
    inp.subgoal = Some(through("door"));
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::TargetLost));
    inp.subgoal =
        Some(Subgoal { skill: Skill::Through, target_label: None, target_viewpoint: None, stop_after: false });
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
    let mv = |v: &str| {
        Some(Subgoal { skill: Skill::MoveTo, target_label: None, target_viewpoint: Some(v.into()), stop_after: false })
    };
    inp.subgoal = mv("zz");
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
    inp.subgoal = mv("a");
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::Arrived);
    inp.subgoal = mv("b");
    assert_eq!(
        n.step(&inp).unwrap(),
        NavigatorOutput::Move { to: "b".into(), skill: Skill::MoveTo, target_point: None, subgoal_done: true }
    );
    inp.navigable.clear();
    inp.subgoal = Some(through("door"));
    inp.detections = vec![det("d", "door", yawed_door())];
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
}

#[test]
fn a_far_move_to_walks_the_route_one_hop_at_a_time() {
    let navigable = vec![nav("a", 0.0, 0.0, 0), nav("b", 2.0, 0.0, 1)];
    let mut n = SkillNavigator::default();
    let far = Some(Subgoal {
        skill: Skill::MoveTo,
        target_label: None,
        target_viewpoint: Some("d".into()),
        stop_after: false,
    });
    let mut inp = input("a", Point3::new(0.0, 0.0, 1.0), vec![], navigable, far);
    // No route: the target is out of reach.
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
    // A route to it: the first hop, the subgoal not done yet.
    inp.route = vec!["b".into(), "c".into(), "d".into()];
    assert_eq!(
        n.step(&inp).unwrap(),
        NavigatorOutput::Move { to: "b".into(), skill: Skill::MoveTo, target_point: None, subgoal_done: false }
    );
    // A route that leads elsewhere, or whose first hop is not navigable, is refused.
    inp.route = vec!["b".into(), "c".into()];
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
    inp.route = vec!["x".into(), "d".into()];
    assert_eq!(n.step(&inp).unwrap(), NavigatorOutput::NeedPlan(PlanReason::Infeasible));
}

#[test]
fn tracks_the_same_object_by_id() {
    // Two doors; the first step picks the near one (id "n"); on the next step the far one is
    // nearer to the agent but the navigator keeps following "n".
    let near = OrientedBox::axis_aligned(Point3::new(0.0, 3.0, 1.0), Vector3::new(1.0, 0.1, 2.0));
    let far = OrientedBox::axis_aligned(Point3::new(4.0, 0.0, 1.0), Vector3::new(0.1, 1.0, 2.0));
    let cfg = NavigatorConfig { reach_radius_m: 0.01, ..NavigatorConfig::default() };
    let mut n = SkillNavigator::new(cfg).unwrap();
    let sg = through("door");
    let dets = vec![det("f", "door", far), det("n", "door", near)];
    let nav1 = vec![nav("o", 0.0, 0.0, 0), nav("p", 2.5, 1.0, 1)];
    let out = n.step(&input("o", Point3::new(0.0, 0.0, 1.0), dets.clone(), nav1, Some(sg.clone()))).unwrap();
    // p_target of the near door = (0, 4.05): "p" is 3.94 m, "o" 4.05 m away.
    assert!(matches!(out, NavigatorOutput::Move { ref to, subgoal_done: false, .. } if to == "p"), "{out:?}");
    let nav2 = vec![nav("p", 2.5, 1.0, 0), nav("q", 0.5, 4.0, 1), nav("r", 5.5, 0.0, 1)];
    let out = n.step(&input("p", Point3::new(2.5, 1.0, 1.0), dets, nav2, Some(sg))).unwrap();
    assert!(matches!(out, NavigatorOutput::Move { ref to, .. } if to == "q"), "{out:?}");
}

#[test]
fn config_rejects_negative_and_nan() {
    let bad = NavigatorConfig { delta_pass_m: -1.0, ..NavigatorConfig::default() };
    assert!(SkillNavigator::new(bad).unwrap_err().to_string().contains("delta_pass_m"));
    let bad = NavigatorConfig { collision_radius: CollisionRadius::Fixed(f64::NAN), ..NavigatorConfig::default() };
    assert!(SkillNavigator::new(bad).unwrap_err().to_string().contains("collision_radius"));
}
