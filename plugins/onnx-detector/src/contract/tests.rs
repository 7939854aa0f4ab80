use super::*;

fn ports() -> (Vec<Port>, Vec<Port>) {
    let p = |name: &str, dtype: &str, shape: &[i64]| Port {
        name: name.into(),
        dtype: Some(dtype.into()),
        shape: shape.to_vec(),
    };
    (
        vec![p(INPUT, "float32", &[-1, FEATURE_COUNT as i64])],
        vec![p(OUTPUT_LABEL, "int64", &[-1]), p(OUTPUT_SCORE, "float32", &[-1])],
    )
}

fn metadata(key: &str) -> Option<String> {
    let list = |v: Vec<String>| serde_json::to_string(&v).ok();
    match key {
        "vlnbound.contract" => Some(CONTRACT.into()),
        "vlnbound.vocabulary" => Some("scannet20".into()),
        "vlnbound.classes" => list(vec!["void".into(), "wall".into(), "chair".into()]),
        "vlnbound.void_classes" => list(vec!["void".into(), "wall".into()]),
        "vlnbound.features" => list(FEATURE_NAMES.iter().map(|s| s.to_string()).collect()),
        "vlnbound.feature_mean" => serde_json::to_string(&vec![0.0f32; FEATURE_COUNT]).ok(),
        "vlnbound.feature_std" => serde_json::to_string(&vec![2.0f32; FEATURE_COUNT]).ok(),
        _ => None,
    }
}

#[test]
fn a_conforming_model_gives_its_vocabulary_classes_and_constants() {
    let (i, o) = ports();
    let c = check(&i, &o, &metadata).unwrap();
    assert_eq!(c.vocabulary, "scannet20");
    assert_eq!(c.classes, ["void", "wall", "chair"]);
    assert_eq!(c.is_void, [true, true, false]);
    let mut x = vec![4.0f32; FEATURE_COUNT];
    c.standardise(&mut x);
    assert!(x.iter().all(|v| *v == 2.0));
}

#[test]
fn every_difference_is_listed_by_name() {
    let (mut i, mut o) = ports();
    i[0].shape = vec![-1, 7];
    o[0].dtype = Some("float32".into());
    o.remove(1);
    let meta = |k: &str| match k {
        "vlnbound.contract" => Some("someone-else/2".to_string()),
        "vlnbound.void_classes" => Some("[\"sky\"]".to_string()),
        "vlnbound.feature_std" => Some("[1, 2]".to_string()),
        "vlnbound.features" => Some("not json".to_string()),
        k => metadata(k),
    };
    let problems = check(&i, &o, &meta).unwrap_err();
    let all = problems.join("\n");
    for needle in [
        "`features`: shape is [-1, 7]",
        "`label`: element type is float32, expected int64",
        "no output `score`",
        "`vlnbound.contract` is `someone-else/2`",
        "void class `sky`",
        "`vlnbound.feature_std` has 2 values",
        "`vlnbound.features` is not a JSON list",
    ] {
        assert!(all.contains(needle), "missing {needle:?} in:\n{all}");
    }
}

#[test]
fn a_model_trained_on_other_features_is_refused() {
    let (i, o) = ports();
    let meta = |k: &str| match k {
        "vlnbound.features" => {
            let mut names: Vec<String> = FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
            names.swap(0, 1);
            serde_json::to_string(&names).ok()
        }
        k => metadata(k),
    };
    let problems = check(&i, &o, &meta).unwrap_err();
    assert!(problems.iter().any(|p| p.contains("differs first at position 0")), "{problems:?}");
}

#[test]
fn missing_metadata_is_named() {
    let (i, o) = ports();
    let problems = check(&i, &o, &|_| None).unwrap_err();
    for key in ["vlnbound.contract", "vlnbound.vocabulary", "vlnbound.classes", "vlnbound.feature_mean"] {
        assert!(problems.iter().any(|p| p.contains(&format!("no `{key}`"))), "{key}: {problems:?}");
    }
}

#[test]
fn a_vocabulary_the_mapper_does_not_know_is_refused() {
    let (i, o) = ports();
    let meta = |k: &str| if k == "vlnbound.vocabulary" { Some("coco".to_string()) } else { metadata(k) };
    let problems = check(&i, &o, &meta).unwrap_err();
    assert!(problems.iter().any(|p| p.contains("`coco` is unknown to the vocab-mapper")), "{problems:?}");
    // Compared as the mapper compares names: case-insensitive, `_` for `-`.
    let meta = |k: &str| if k == "vlnbound.vocabulary" { Some("Matterport_Raw".to_string()) } else { metadata(k) };
    assert_eq!(check(&i, &o, &meta).unwrap().vocabulary, "matterport-raw");
}
