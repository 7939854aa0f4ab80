//! Heading arithmetic in the Matterport convention: radians clockwise from +y (see the crate
//! docs). One home for the wrap-arounds that every planner, navigator and prompt needs, so a
//! turn of 359 degrees is never mistaken for a turn of -1 degree in one place and not another.

use std::f64::consts::{PI, TAU};

/// Navigation heading of the vector `(dx, dy)` in the Matterport convention: radians clockwise
/// from +y, in `[0, 2*pi)`.
pub fn heading_of(dx: f64, dy: f64) -> f64 {
    let h = dx.atan2(dy);
    if h < 0.0 { h + TAU } else { h }
}

/// `a_rad` wrapped to `[-pi, pi)`.
pub fn wrap_pi(a_rad: f64) -> f64 {
    (a_rad + PI).rem_euclid(TAU) - PI
}

/// `deg` wrapped to `(-180, 180]`.
pub fn wrap_deg(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

/// Absolute angle between two headings, in `[0, pi]`.
pub fn angle_between(a_rad: f64, b_rad: f64) -> f64 {
    let d = (a_rad - b_rad).rem_euclid(TAU);
    d.min(TAU - d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_is_clockwise_from_north() {
        assert!((heading_of(0.0, 1.0)).abs() < 1e-15);
        assert!((heading_of(1.0, 0.0) - PI / 2.0).abs() < 1e-15);
        assert!((heading_of(-1.0, 0.0) - 1.5 * PI).abs() < 1e-15);
    }

    #[test]
    fn wraps_stay_in_range() {
        for k in -40..40 {
            let a = f64::from(k) * 0.37;
            let w = wrap_pi(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
            let d = wrap_deg(a.to_degrees());
            assert!(d > -180.0 && d <= 180.0);
        }
        assert_eq!(wrap_deg(180.0), 180.0);
        assert_eq!(wrap_deg(-180.0), 180.0);
    }

    #[test]
    fn angle_between_is_symmetric_and_short() {
        assert!((angle_between(0.1, TAU - 0.1) - 0.2).abs() < 1e-12);
        assert!((angle_between(TAU - 0.1, 0.1) - 0.2).abs() < 1e-12);
        assert!((angle_between(0.0, PI) - PI).abs() < 1e-12);
    }
}
