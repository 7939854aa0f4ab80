//! Colours: per-class albedo (a stable hash of the class name into a palette), per-instance
//! variation, and the colour maps of the PNG writers.

use vlnbound_core::hash::stable_hash;

/// Distinct, mid-saturation albedos (linear 0..1). A class keeps its colour across scans and runs
/// because the index is a stable hash of its name, so colour carries class signal.
const PALETTE: [[f32; 3]; 24] = [
    [0.80, 0.25, 0.20],
    [0.20, 0.55, 0.80],
    [0.30, 0.70, 0.30],
    [0.85, 0.65, 0.15],
    [0.55, 0.30, 0.70],
    [0.15, 0.70, 0.65],
    [0.90, 0.45, 0.60],
    [0.50, 0.35, 0.20],
    [0.65, 0.80, 0.25],
    [0.25, 0.30, 0.65],
    [0.85, 0.50, 0.25],
    [0.40, 0.60, 0.55],
    [0.70, 0.20, 0.45],
    [0.95, 0.85, 0.45],
    [0.35, 0.45, 0.30],
    [0.60, 0.60, 0.85],
    [0.75, 0.40, 0.35],
    [0.20, 0.45, 0.45],
    [0.55, 0.75, 0.70],
    [0.45, 0.20, 0.30],
    [0.80, 0.70, 0.60],
    [0.30, 0.85, 0.50],
    [0.60, 0.50, 0.10],
    [0.40, 0.40, 0.40],
];

/// Albedo of a structural class, chosen to look like a room (pale walls, wooden floor, white
/// ceiling); `None` for other classes.
fn structural_albedo(class: &str) -> Option<[f32; 3]> {
    match class {
        "wall" => Some([0.78, 0.76, 0.70]),
        "floor" => Some([0.55, 0.42, 0.30]),
        "ceiling" => Some([0.92, 0.92, 0.92]),
        _ => None,
    }
}

/// Albedo of instance `instance_key` of `class`: the class colour scaled by a per-instance
/// factor in `[0.85, 1.15]` (structure varies less, by `[0.95, 1.05]`).
pub(crate) fn albedo(class: &str, instance_key: &str) -> [f32; 3] {
    let (base, spread) = match structural_albedo(class) {
        Some(c) => (c, 0.05),
        None => (PALETTE[(stable_hash(&[b"class-colour", class.as_bytes()]) % PALETTE.len() as u64) as usize], 0.15),
    };
    let h = stable_hash(&[b"instance-colour", class.as_bytes(), instance_key.as_bytes()]);
    let unit = (h >> 11) as f32 / (1u64 << 53) as f32;
    let k = 1.0 - spread + 2.0 * spread * unit;
    base.map(|c| (c * k).clamp(0.0, 1.0))
}

/// A vivid colour for instance id `instance` (black for no return, `instance < 0`).
pub(crate) fn instance_colour(instance: i32) -> [u8; 3] {
    if instance < 0 {
        return [0, 0, 0];
    }
    let h = stable_hash(&[b"instance-map", &instance.to_le_bytes()]);
    // Keep every channel above 40 so that no instance looks like "no return".
    [(40 + (h & 0xff) % 216) as u8, (40 + ((h >> 8) & 0xff) % 216) as u8, (40 + ((h >> 16) & 0xff) % 216) as u8]
}

/// A turbo-like colour map of depth: near red, far blue, black for no return.
pub(crate) fn depth_colour(depth_m: f32, range_m: f64) -> [u8; 3] {
    if depth_m <= 0.0 || !depth_m.is_finite() {
        return [0, 0, 0];
    }
    let x = (f64::from(depth_m) / range_m).clamp(0.0, 1.0);
    // Piecewise-linear stops: red, yellow, green, cyan, blue, dark blue.
    const STOPS: [[f64; 3]; 6] = [
        [230.0, 40.0, 30.0],
        [240.0, 220.0, 40.0],
        [60.0, 200.0, 70.0],
        [40.0, 200.0, 220.0],
        [40.0, 70.0, 220.0],
        [30.0, 20.0, 110.0],
    ];
    let s = x * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    let c = |k: usize| (STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f).round() as u8;
    [c(0), c(1), c(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_colour_is_stable_and_instances_vary_a_little() {
        let a = albedo("chair", "3");
        let b = albedo("chair", "4");
        assert_eq!(a, albedo("chair", "3"));
        assert_ne!(a, b);
        // Same hue: the ratio of channels is preserved by the scalar factor.
        assert!(((a[0] / a[1]) - (b[0] / b[1])).abs() < 1e-3 || a[0] >= 1.0 || b[0] >= 1.0);
        assert_eq!(instance_colour(-1), [0, 0, 0]);
        assert!(instance_colour(7).iter().all(|&c| c >= 40));
        assert_eq!(depth_colour(0.0, 10.0), [0, 0, 0]);
    }
}
