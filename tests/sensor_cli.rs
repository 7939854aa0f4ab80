//! `vlnbound sensor render` end to end: a synthetic viewpoint's turn as PNGs and an NPZ whose
//! arrays have the configured shapes, and bad settings named with file, line and key.

use std::process::Command;

fn vlnbound(args: &[&str]) -> std::process::Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).env_remove("VLNBOUND_DATA").output().unwrap()
}

#[test]
fn renders_a_synthetic_viewpoint_to_png_and_npz() {
    let dir = vlnbound_testkit::TempDir::new("cli", "sensor-render");
    let cfg = dir.0.join("sensor.toml");
    std::fs::write(&cfg, "width = 32\nheight = 24\nframes_per_turn = 8\n").unwrap();
    let out = dir.0.join("turn");
    let o = vlnbound(&[
        "sensor",
        "render",
        "--seed",
        "3",
        "--houses",
        "2",
        "--sensor",
        &cfg.to_string_lossy(),
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("8 frames, 6144 rays"), "{stdout}");
    // Three images per frame (colour, depth, instances) and a contact sheet of each.
    let pngs =
        std::fs::read_dir(&out).unwrap().filter(|e| e.as_ref().unwrap().path().extension() == Some("png".as_ref()));
    assert_eq!(pngs.count(), 3 * 8 + 3);
    let arrays = vlnbound_sensor::read_npz(&out.join("turn.npz")).unwrap();
    assert_eq!(arrays["depth_m"].shape, [8, 24, 32]);
    assert_eq!(arrays["rgb"].shape, [8, 24, 32, 3]);
    assert_eq!(arrays["instance"].shape, [8, 24, 32]);
    assert_eq!(arrays["world_from_camera"].shape, [8, 4, 4]);
    // Depth is in metres and something is hit in every frame of a closed house.
    let depth = arrays["depth_m"].to_f32().unwrap();
    for f in depth.chunks(24 * 32) {
        assert!(f.iter().any(|d| *d > 0.1 && *d < 10.0));
    }
}

#[test]
fn bad_settings_name_the_file_and_the_key() {
    let dir = vlnbound_testkit::TempDir::new("cli", "sensor-bad");
    let cfg = dir.0.join("sensor.toml");
    let out = dir.0.join("x").to_string_lossy().into_owned();
    std::fs::write(&cfg, "width = 32\nhfov = 90.0\n").unwrap();
    let o = vlnbound(&["sensor", "render", "--sensor", &cfg.to_string_lossy(), "--out", &out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("sensor.toml:2:1") && err.contains("hfov"), "{err}");
    std::fs::write(&cfg, "hfov_deg = 180.0\n").unwrap();
    let o = vlnbound(&["sensor", "render", "--sensor", &cfg.to_string_lossy(), "--out", &out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("sensor.toml") && err.contains("hfov_deg"), "{err}");
    std::fs::write(&cfg, "width = 0\n").unwrap();
    let o = vlnbound(&["sensor", "render", "--sensor", &cfg.to_string_lossy(), "--out", &out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("width"), "{err}");
}
