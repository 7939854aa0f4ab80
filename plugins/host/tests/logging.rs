//! A plugin's log lines reach the host's `tracing` subscriber through the log callback.
//!
//! Alone in its own test binary: `tracing` caches per-callsite interest process-wide, and a
//! scoped subscriber racing with other test threads could miss the event.

mod support;

use serde_json::json;
use vlnbound_core::{EpisodeContext, Perception};
use vlnbound_plugin_host::{InstanceOptions, PluginLibrary, PluginPerception};

#[test]
fn a_plugin_logs_through_the_host_callback_into_tracing() {
    #[derive(Clone, Default)]
    struct Capture(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
    impl std::io::Write for Capture {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let capture = Capture::default();
    let writer = capture.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_max_level(tracing::Level::DEBUG)
        .with_ansi(false)
        .with_writer(move || writer.clone())
        .finish();
    tracing::subscriber::with_default(subscriber, || {
        let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
        let mut p = PluginPerception::new(&lib, &json!({}), &InstanceOptions::default()).unwrap();
        let ctx = EpisodeContext {
            instr_id: "42_1".into(),
            scan: "s".into(),
            instruction: "".into(),
            start_viewpoint: "all".into(),
            heading_rad: 0.0,
            seed: 1,
        };
        p.reset(&ctx).unwrap();
    });
    let text = String::from_utf8(capture.0.lock().unwrap().clone()).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("reset for episode 42_1"))
        .unwrap_or_else(|| panic!("no plugin log line in:\n{text}"));
    assert!(line.contains("DEBUG") && line.contains("plugin=nearest-k"), "{line}");
}
