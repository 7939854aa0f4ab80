//! Crafted trajectories on a straight corridor with hand-computed metrics.

use nalgebra::Point3;

use super::*;
use crate::graph::NavGraph;

/// Viewpoints a..f every 2 m along x, each joined to the next.
fn corridor() -> NavGraph {
    let vps =
        (0..6).map(|i| (format!("{}", (b'a' + i as u8) as char), Point3::new(2.0 * i as f64, 0.0, 0.0))).collect();
    NavGraph::new("corridor", vps, (0..5).map(|i| (i, i + 1))).unwrap()
}

const A: u32 = 0;
const B: u32 = 1;
const C: u32 = 2;
const D: u32 = 3;
const E: u32 = 4;
const F: u32 = 5;
const REF: [u32; 4] = [A, B, C, D];

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn stop_at_start() {
    let g = corridor();
    let m = score_episode(&g, &REF, &[A]);
    assert!(close(m.nav_error_m, 6.0) && close(m.oracle_error_m, 6.0));
    assert!(!m.success && !m.oracle_success);
    assert!(close(m.trajectory_length_m, 0.0) && close(m.spl, 0.0));
    assert_eq!(m.steps, 0);
    // DTW aligns the single point with every reference point: 0 + 2 + 4 + 6.
    assert!(close(m.ndtw, (-12.0f64 / 12.0).exp()));
    let pc = [0.0f64, 2.0, 4.0, 6.0].iter().map(|d| (-d / 3.0).exp()).sum::<f64>() / 4.0;
    // EPL = 6 * PC, PL = 0: LS = EPL / (2 EPL) = 0.5.
    assert!(close(m.cls, pc * 0.5));
}

#[test]
fn overshoot_by_one_viewpoint_still_succeeds() {
    let g = corridor();
    let m = score_episode(&g, &REF, &[A, B, C, D, E]);
    assert!(close(m.nav_error_m, 2.0) && m.success && m.oracle_success);
    assert!(close(m.trajectory_length_m, 8.0));
    assert!(close(m.spl, 6.0 / 8.0));
    assert!(close(m.spl_ref, 6.0 / 8.0));
    assert!(close(m.ndtw, (-2.0f64 / 12.0).exp()));
    assert!(close(m.sdtw, m.ndtw));
    // PC = 1; EPL = 6, PL = 8: LS = 6 / 8.
    assert!(close(m.cls, 6.0 / 8.0));
}

#[test]
fn loop_back_costs_length() {
    let g = corridor();
    let m = score_episode(&g, &REF, &[A, B, C, B, C, D]);
    assert!(close(m.nav_error_m, 0.0) && m.success);
    assert!(close(m.trajectory_length_m, 10.0));
    assert!(close(m.spl, 0.6));
    assert_eq!(m.steps, 5);
    // The extra c->b->c costs DTW 2 (b against c once).
    assert!(close(m.ndtw, (-2.0f64 / 12.0).exp()));
}

#[test]
fn oracle_success_without_final_success() {
    let g = corridor();
    let m = score_episode(&g, &REF, &[A, B, C, D, E, F]);
    assert!(close(m.nav_error_m, 4.0) && !m.success);
    assert!(close(m.oracle_error_m, 0.0) && m.oracle_success);
    assert!(close(m.spl, 0.0) && close(m.sdtw, 0.0));
    assert!(close(m.trajectory_length_m, 10.0));
}

#[test]
fn success_is_strict_at_three_metres() {
    let vps = vec![("s".to_string(), Point3::new(0.0, 0.0, 0.0)), ("g".to_string(), Point3::new(3.0, 0.0, 0.0))];
    let g = NavGraph::new("x", vps, [(0, 1)]).unwrap();
    let m = score_episode(&g, &[0, 1], &[0]);
    assert!(close(m.nav_error_m, 3.0));
    assert!(!m.success && !m.oracle_success);
}

#[test]
fn turning_in_place_counts_steps_not_length() {
    let g = corridor();
    let m = score_episode(&g, &REF, &[A, A, B, B, C, D]);
    assert_eq!(m.steps, 5);
    assert!(close(m.trajectory_length_m, 6.0) && close(m.spl, 1.0) && close(m.ndtw, 1.0));
}

#[test]
fn validation_names_the_instruction() {
    let g = corridor();
    let e = validate_trajectory(&g, "7_1", &REF, &[B, C]).unwrap_err().to_string();
    assert!(e.contains("7_1") && e.contains("`a`") && e.contains("`b`"), "{e}");
    let e = validate_trajectory(&g, "7_2", &REF, &[A, C]).unwrap_err().to_string();
    assert!(e.contains("7_2") && e.contains("no edge"), "{e}");
    assert!(validate_trajectory(&g, "7_3", &REF, &[]).unwrap_err().to_string().contains("7_3"));
    assert!(validate_trajectory(&g, "7_4", &REF, &[A, A, B]).is_ok());
}

#[test]
fn step_lengths_are_shortest_path_distances_even_off_edges() {
    // Scoring does not require a validated trajectory: a jump a -> c costs d(a, c) = 4 m, as
    // the official evaluation's TL (a sum of shortest-path distances) does.
    let g = corridor();
    let m = score_episode(&g, &REF, &[A, C, D]);
    assert!(close(m.trajectory_length_m, 6.0) && close(m.spl, 1.0));
    // DTW against a, b, c, d: a-a 0, c-b 2, c-c 0, d-d 0.
    assert!(close(m.ndtw, (-2.0f64 / 12.0).exp()));
}
