//! Issue 12, item 7: the perception audit recovers what the error-model plugins were told to do.
//! The false-positive rate comes back from the audit's unmatched detections, the aspect factor
//! from its matched boxes, over the time nodes of a small synthetic run.

mod harness_common;

use harness_common::{results, run};
use vlnbound_agent::episode::audit::aspect_factor;

/// Sums of the audit over one arm's episodes: (ideal, detections, matched, aspect_log_sum,
/// time nodes).
fn audit_sums(lines: &[serde_json::Value], arm: &str) -> (f64, f64, f64, f64, f64) {
    let mut s = (0.0, 0.0, 0.0, 0.0, 0.0);
    for r in lines.iter().filter(|r| r["arm"] == arm) {
        assert_ne!(r["outcome"], "failed", "{arm}: {}", r["failure"]);
        let a = &r["perception"];
        s.0 += a["ideal"].as_f64().unwrap();
        s.1 += a["detections"].as_f64().unwrap();
        s.2 += a["matched_25"].as_f64().unwrap();
        s.3 += a["aspect_log_sum"].as_f64().unwrap();
        s.4 += r["time_nodes"].as_f64().unwrap();
    }
    assert!(s.4 > 100.0, "{arm}: too few time nodes to measure anything ({})", s.4);
    s
}

#[test]
fn the_audit_recovers_the_false_positive_rate_and_the_aspect_factor() {
    let dir = vlnbound_testkit::TempDir::new("harness", "audit-recovery");
    let exp = dir.0.join("exp.toml");
    let stage =
        |plugin: &str, params: &str| format!("[[arms.perception]]\nplugin = \"{plugin}\"\nparams = {{ {params} }}\n");
    let keep = stage("ideal-masking", "retention = 1.0");
    let mut text = String::from(
        "[experiment]\nname = \"audit-recovery\"\naudit_perception = true\n\
         [dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 4\nsample = 30\n",
    );
    for (name, second) in [
        ("fp-mean", stage("ideal-false-positives", "mean_per_viewpoint = 2.0, seed = 3")),
        ("fp-ratio", stage("ideal-false-positives", "ratio = 0.5")),
        ("aspect-1.5", stage("ideal-aspect", "factor = 1.5")),
        ("aspect-2", stage("ideal-aspect", "factor = 2.0")),
    ] {
        text.push_str(&format!("[[arms]]\nname = \"{name}\"\n{keep}{second}"));
    }
    std::fs::write(&exp, text).unwrap();
    let out = dir.0.join("run");
    run(&exp, &out);
    let lines = results(&out);

    // Poisson mean 2 per viewpoint: false positives per time node (revisits redraw the same
    // ones, so the tolerance is wider than a Poisson standard error).
    let (ideal, dets, matched, _, nodes) = audit_sums(&lines, "fp-mean");
    assert_eq!(matched, ideal, "every true object is kept and matched");
    let per_node = (dets - matched) / nodes;
    assert!((per_node - 2.0).abs() < 0.4, "false positives per time node {per_node:.3}, configured 2.0");

    // Half a false positive per true object: measured precision 2/3.
    let (ideal, dets, matched, _, _) = audit_sums(&lines, "fp-ratio");
    assert_eq!(matched, ideal);
    let ratio = (dets - matched) / matched;
    assert!((ratio - 0.5).abs() < 0.08, "false positives per true object {ratio:.3}, configured 0.5");

    // The aspect factor from the matched boxes, exactly: every box is stretched alike.
    for (arm, factor) in [("aspect-1.5", 1.5), ("aspect-2", 2.0)] {
        let (ideal, dets, matched, log_sum, _) = audit_sums(&lines, arm);
        assert_eq!((matched, dets), (ideal, ideal), "{arm}: a stretch of {factor} keeps IoU above 0.25");
        let got = aspect_factor(log_sum / matched);
        assert!((got - factor).abs() < 1e-6, "{arm}: recovered factor {got}, configured {factor}");
    }
}
