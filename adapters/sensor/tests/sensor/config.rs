//! Config validation names the field at fault; unknown keys are rejected.

use vlnbound_sensor::{DepthNoise, RedwoodNoise, Sensor, SensorConfig, SensorError};

fn field_of(c: SensorConfig) -> &'static str {
    match c.validate() {
        Err(SensorError::Config { field, .. }) => field,
        other => panic!("expected a config error, got {other:?}"),
    }
}

#[test]
fn validation_errors_name_the_field() {
    let d = SensorConfig::default;
    assert!(d().validate().is_ok());
    assert_eq!(field_of(SensorConfig { hfov_deg: 0.0, ..d() }), "hfov_deg");
    assert_eq!(field_of(SensorConfig { hfov_deg: 180.0, ..d() }), "hfov_deg");
    assert_eq!(field_of(SensorConfig { hfov_deg: f64::NAN, ..d() }), "hfov_deg");
    assert_eq!(field_of(SensorConfig { width: 0, ..d() }), "width");
    assert_eq!(field_of(SensorConfig { height: 0, ..d() }), "height");
    assert_eq!(field_of(SensorConfig { frames_per_turn: 0, ..d() }), "frames_per_turn");
    assert_eq!(field_of(SensorConfig { elevations_deg: vec![], ..d() }), "elevations_deg");
    assert_eq!(field_of(SensorConfig { elevations_deg: vec![0.0, 95.0], ..d() }), "elevations_deg");
    assert_eq!(field_of(SensorConfig { elevations_deg: vec![f64::INFINITY], ..d() }), "elevations_deg");
    assert_eq!(field_of(SensorConfig { range_m: f64::INFINITY, ..d() }), "range_m");
    assert_eq!(field_of(SensorConfig { range_m: -1.0, ..d() }), "range_m");
    let bad_noise = RedwoodNoise { grazing_cos: 2.0, ..RedwoodNoise::default() };
    assert_eq!(field_of(SensorConfig { noise: DepthNoise::Redwood(bad_noise), ..d() }), "noise.grazing_cos");
    let msg = Sensor::new(SensorConfig { hfov_deg: 200.0, ..d() }).unwrap_err().to_string();
    assert!(msg.contains("`hfov_deg`"), "{msg}");
}

#[test]
fn config_parses_strictly_with_defaults() {
    let c: SensorConfig =
        serde_json::from_str(r#"{"width": 64, "noise": {"model": "redwood", "jitter_px": 0.5}}"#).unwrap();
    assert_eq!(c.width, 64);
    assert_eq!(c.height, 120);
    assert_eq!(c.noise, DepthNoise::Redwood(RedwoodNoise { jitter_px: 0.5, ..RedwoodNoise::default() }));
    let off: SensorConfig = serde_json::from_str(r#"{"noise": {"model": "off"}}"#).unwrap();
    assert_eq!(off.noise, DepthNoise::Off);
    let err = serde_json::from_str::<SensorConfig>(r#"{"widht": 64}"#).unwrap_err().to_string();
    assert!(err.contains("widht"), "{err}");
    let err = serde_json::from_str::<SensorConfig>(r#"{"noise": {"model": "redwood", "jiter": 1}}"#).unwrap_err();
    assert!(err.to_string().contains("jiter"), "{err}");
}
