//! An arm's own vocabulary (issue 12, item 5): the core vocabulary keeps only the top-K terms
//! of the arm's detections, while instruction words and the other arms keep every term.

mod harness_common;

use harness_common::{results, run};

#[test]
fn a_core_vocabulary_arm_keeps_only_its_top_terms_and_leaves_the_other_arms_alone() {
    let dir = vlnbound_testkit::TempDir::new("harness", "core-vocabulary");
    let exp = dir.0.join("exp.toml");
    std::fs::write(
        &exp,
        "[experiment]\nname = \"core\"\n[dataset]\nkind = \"synthetic\"\nseed = 5\nhouses = 3\nsample = 12\n\
         [[arms]]\nname = \"all\"\n[[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n\
         [[arms]]\nname = \"core\"\nvocabulary = { plugin = \"vocab-mapper\", sweep = { core_k = [2, 100] } }\n\
         [[arms.perception]]\nplugin = \"ideal-masking\"\nparams = { retention = 1.0 }\n",
    )
    .unwrap();
    let out = dir.0.join("run");
    run(&exp, &out);
    let lines = results(&out);
    let detections = |arm: &str| -> u64 {
        lines.iter().filter(|r| r["arm"] == arm).map(|r| r["detections"].as_u64().unwrap()).sum()
    };
    let (all, k2, k100) = (detections("all"), detections("core[core_k=2]"), detections("core[core_k=100]"));
    assert!(all > 0 && k2 < all / 2, "the top two terms (door, stairs) are a small share: {k2} of {all}");
    assert_eq!(k100, all, "K = 100 is the whole vocabulary, the same as the experiment's mapper");
    // The same instructions are parsed with every term: the arms differ only by what they see.
    let trajectories = |arm: &str| -> Vec<serde_json::Value> {
        lines.iter().filter(|r| r["arm"] == arm).map(|r| r["trajectory"].clone()).collect()
    };
    assert_eq!(trajectories("all"), trajectories("core[core_k=100]"));
}
