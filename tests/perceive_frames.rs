//! `vlnbound perceive` with sensor frames: a plugin that reads frames gets a rendered turn at
//! the viewpoint (of a written synthetic world, with `--synth-seed` for its geometry), and a
//! scan without geometry is refused with the reason.

use std::path::{Path, PathBuf};
use std::process::Command;

use vlnbound_synth::{SynthConfig, World};

fn vlnbound(args: &[&str]) -> std::process::Output {
    Command::new(vlnbound_testkit::vlnbound_bin!()).args(args).env_remove("VLNBOUND_PLUGIN_PATH").output().unwrap()
}

/// A directory with the misbehaving library under its `fixture_frames` file name.
fn frames_plugin(dir: &Path) -> PathBuf {
    let lib = |n: &str| format!("{}{n}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let from = vlnbound_testkit::vlnbound_bin!().parent().unwrap().join(lib("vlnbound_fixture_misbehaving"));
    assert!(from.is_file(), "{} missing: run `cargo build --workspace` first", from.display());
    let plugins = dir.join("plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    std::fs::copy(from, plugins.join(lib("fixture_frames"))).unwrap();
    plugins
}

#[test]
fn a_frames_plugin_sees_the_turn_of_a_synthetic_viewpoint() {
    let dir = vlnbound_testkit::TempDir::new("cli", "perceive-frames");
    let config = SynthConfig { seed: 3, houses: 2, ..SynthConfig::default() };
    let world = World::generate(&config).unwrap();
    let data = dir.0.join("world");
    world.write(&data).unwrap();
    let house = &world.houses()[0];
    let (scan, vp) = (house.scan().to_string(), house.viewpoints()[0].id.clone());
    let sensor = dir.0.join("sensor.toml");
    std::fs::write(&sensor, "width = 40\nheight = 30\nframes_per_turn = 8\n").unwrap();
    let plugins = frames_plugin(&dir.0);
    let args = |params: &str| {
        vec![
            "perceive".to_string(),
            "--plugin".into(),
            "fixture-frames".into(),
            "--params".into(),
            params.into(),
            "--scan".into(),
            scan.clone(),
            "--viewpoint".into(),
            vp.clone(),
            "--data".into(),
            data.to_string_lossy().into_owned(),
            "--synth-seed".into(),
            "3".into(),
            "--synth-houses".into(),
            "2".into(),
            "--sensor".into(),
            sensor.to_string_lossy().into_owned(),
            "--plugin-dir".into(),
            plugins.to_string_lossy().into_owned(),
        ]
    };
    let owned = args("frames = 8");
    let o = vlnbound(&owned.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(printed["frames"], 8);
    assert_eq!(printed["detections"].as_array().unwrap().len(), 1);
    // The fixture checks the turn's size: 12 expected, 8 rendered.
    let owned = args("frames = 12");
    let o = vlnbound(&owned.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("12 expected), got 8"), "{err}");
    // Without --synth-seed the written world has no geometry: refused with the reason.
    let owned: Vec<String> = args("frames = 8").into_iter().filter(|a| a != "--synth-seed" && a != "3").collect();
    let o = vlnbound(&owned.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("no geometry") && err.contains(&scan), "{err}");
}

#[test]
fn the_conformance_suite_renders_frames_for_a_plugin_that_reads_them() {
    let dir = vlnbound_testkit::TempDir::new("cli", "check-frames");
    let plugins = frames_plugin(&dir.0);
    let o =
        vlnbound(&["plugins", "check", "fixture-frames", "--calls", "3", "--plugin-dir", &plugins.to_string_lossy()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let frames_line = out.lines().find(|l| l.contains(" frames ")).unwrap_or_else(|| panic!("no frames check: {out}"));
    assert!(frames_line.trim_start().starts_with("ok"), "{frames_line}");
    assert!(
        frames_line.contains("refuses an input without frames") && frames_line.contains("40 frames"),
        "{frames_line}"
    );
    // A plugin that reads no frames gets no frames check.
    let o = vlnbound(&["plugins", "check", "ideal-masking", "--params", "retention = 0.5", "--calls", "3"]);
    assert!(o.status.success());
    assert!(!String::from_utf8_lossy(&o.stdout).lines().any(|l| l.contains(" frames ")));
}
