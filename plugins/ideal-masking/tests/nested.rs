//! The nested-subset property and determinism of `ideal-masking`, on generated scenes and
//! (when `VLNBOUND_DATA` is set) on the real scan 5q7pvUzZiYa with its R2R instructions.

mod common;

use std::collections::BTreeSet;

use common::*;
use nalgebra::Point3;
use proptest::prelude::*;
use serde_json::json;
use vlnbound_ideal_masking::order::{kept_count, mentioned};
use vlnbound_plugin_sdk::core::text::singular_tokens;
use vlnbound_plugin_sdk::core::{Perception, PerceptionInput, SceneObject};

const ORDERS: [&str; 3] = ["instruction-first", "distance", "random"];
const NAMES: [(&str, &str); 10] = [
    ("chair", "chair"),
    ("kitchen table", "table"),
    ("sliding door", "door"),
    ("couch", "sofa"),
    ("lamp", "lighting"),
    ("picture", "picture"),
    ("potted plant", "plant"),
    ("bed", "bed"),
    ("stair", "stairs"),
    ("box", "objects"),
];

fn ids(input: &PerceptionInput, m: &mut vlnbound_ideal_masking::IdealMasking) -> Vec<String> {
    m.observe(input).unwrap().detections.into_iter().map(|d| d.object_id.unwrap()).collect()
}

/// Checks every property at one viewpoint under one instruction.
fn check_viewpoint(input: &PerceptionInput, instruction: &str, seed: u64) -> Result<(), TestCaseError> {
    let all: BTreeSet<&str> = input.ideal.iter().map(|o| o.id.as_str()).collect();
    let rhos = [
        0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95,
        1.0,
    ];
    for order in ORDERS {
        let mut previous: Vec<String> = Vec::new();
        for rho in rhos {
            let mut m = module(json!({"retention": rho, "order": order, "seed": seed}));
            m.reset(&ctx(instruction, 7)).unwrap();
            let kept = ids(input, &mut m);
            prop_assert_eq!(kept.len(), kept_count(rho, input.ideal.len()));
            // Nested: the previous (smaller rho) output is a prefix of this one.
            prop_assert!(
                kept.starts_with(&previous),
                "{} rho {}: {:?} does not extend {:?}",
                order,
                rho,
                kept,
                previous
            );
            // Same parameters and seed: same output, also from a fresh instance.
            let mut again = module(json!({"retention": rho, "order": order, "seed": seed}));
            again.reset(&ctx(instruction, 7)).unwrap();
            prop_assert_eq!(&ids(input, &mut again), &kept);
            if rho == 0.0 {
                prop_assert!(kept.is_empty());
            }
            if rho == 1.0 {
                prop_assert_eq!(kept.iter().map(String::as_str).collect::<BTreeSet<_>>(), all.clone());
                prop_assert_eq!(kept.len(), input.ideal.len());
            }
            previous = kept;
        }
        // The order does not depend on the order objects arrive in.
        let mut reversed = input.clone();
        reversed.ideal.reverse();
        let mut m = module(json!({"retention": 1.0, "order": order, "seed": seed}));
        m.reset(&ctx(instruction, 7)).unwrap();
        prop_assert_eq!(ids(&reversed, &mut m), previous.clone());
        if order == "instruction-first" {
            check_instruction_first(input, instruction, &previous)?;
        }
    }
    Ok(())
}

/// Mentioned objects first, then the rest; each group by distance.
fn check_instruction_first(input: &PerceptionInput, instruction: &str, full: &[String]) -> Result<(), TestCaseError> {
    let tokens = singular_tokens(instruction);
    let by_id = |id: &str| input.ideal.iter().find(|o| o.id == id).unwrap();
    let key = |o: &SceneObject| (!mentioned(o, &tokens), (o.bbox.center - input.position_in_world).norm());
    for w in full.windows(2) {
        let (a, b) = (key(by_id(&w[0])), key(by_id(&w[1])));
        // (unmentioned, distance) never decreases: false (mentioned) sorts before true.
        prop_assert!(a <= b, "{:?} before {:?}", w[0], w[1]);
    }
    Ok(())
}

fn arb_scene() -> impl Strategy<Value = (Vec<SceneObject>, Point3<f64>, String)> {
    let obj = (0..NAMES.len(), prop::array::uniform3(-6.0f64..6.0), 0u32..40);
    (
        prop::collection::vec(obj, 0..25),
        prop::array::uniform3(-3.0f64..3.0),
        prop::collection::vec(0..NAMES.len(), 0..4),
    )
        .prop_map(|(objs, cam, words)| {
            // Ids may repeat the distance of another object (same centre): ties go by id.
            let objects = objs
                .iter()
                .enumerate()
                .map(|(i, (n, c, d))| object(&format!("o{d}-{i}"), NAMES[*n].0, NAMES[*n].1, Point3::from(*c)))
                .collect();
            let instruction =
                words.iter().map(|w| format!("walk past the {}s and turn", NAMES[*w].0)).collect::<Vec<_>>().join(". ");
            (objects, Point3::from(cam), instruction)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn nested_and_deterministic_on_generated_scenes((objects, camera, instruction) in arb_scene(), seed in any::<u64>(), vp in 0u32..1000) {
        check_viewpoint(&input("gen", &format!("vp{vp}"), camera, objects), &instruction, seed)?;
    }
}

#[test]
fn random_order_differs_between_viewpoints() {
    let objects: Vec<SceneObject> =
        (0..10).map(|i| object(&format!("o{i}"), "chair", "chair", Point3::new(f64::from(i), 0.0, 0.0))).collect();
    let mut m = module(json!({"retention": 1.0, "order": "random", "seed": 4}));
    m.reset(&ctx("", 0)).unwrap();
    let perms: BTreeSet<Vec<String>> =
        (0..50).map(|v| ids(&input("s", &format!("vp{v}"), Point3::origin(), objects.clone()), &mut m)).collect();
    assert_eq!(perms.len(), 50, "viewpoints share a permutation");
    // Revisiting a viewpoint, or a new instance with the same seeds, repeats it.
    let first = ids(&input("s", "vp0", Point3::origin(), objects.clone()), &mut m);
    assert!(perms.contains(&first));
    // Another plugin seed or episode seed changes it.
    let mut other = module(json!({"retention": 1.0, "order": "random", "seed": 5}));
    other.reset(&ctx("", 0)).unwrap();
    assert_ne!(ids(&input("s", "vp0", Point3::origin(), objects.clone()), &mut other), first);
    m.reset(&ctx("", 1)).unwrap();
    assert_ne!(ids(&input("s", "vp0", Point3::origin(), objects.clone()), &mut m), first);
}

#[test]
fn instruction_mentions_come_first() {
    let objects = vec![
        object("1", "chair", "chair", Point3::new(1.0, 0.0, 0.0)),
        object("2", "sliding door", "door", Point3::new(5.0, 0.0, 0.0)),
        object("3", "lamp", "lighting", Point3::new(2.0, 0.0, 0.0)),
        object("4", "armchair", "chair", Point3::new(9.0, 0.0, 0.0)),
        object("5", "box", "objects", Point3::new(0.5, 0.0, 0.0)),
        object("6", "table_2", "table", Point3::new(3.0, 0.0, 0.0)),
    ];
    let mut m = module(json!({"retention": 0.5}));
    // "doors" mentions the category of the sliding door (its raw name is a longer phrase);
    // "chairs" the chair and, by category, the armchair; "tables" the table (instance suffix
    // dropped). "objects" must not pull in the box by its non-descriptive category.
    m.reset(&ctx("Go through the doors, pass the chairs and the tables, ignore other objects.", 0)).unwrap();
    let kept = ids(&input("s", "v", Point3::origin(), objects), &mut m);
    assert_eq!(kept, ["1", "6", "2"], "K = round(0.5 * 6) = 3 of mentioned 1, 6, 2, 4 by distance");
}

/// Real object tables: the annotated scan and two val_unseen scans with estimated boxes. Each
/// episode is replayed along its reference path (as the harness observes it), and one
/// instruction is checked at every viewpoint of the table.
#[test]
fn real_scans_keep_nested_subsets() {
    let Some(dir) = data_dir() else { return };
    let mut reordered = 0;
    for scan in [SCAN, "zsNo4HB9uLZ", "2azQ1b91cZZ"] {
        let real = real_scan(&dir, scan);
        assert!(
            real.table.objects().len() > 50 && real.episodes.len() >= 7,
            "{scan}: {} objects, {} episodes",
            real.table.objects().len(),
            real.episodes.len()
        );
        for (k, episode) in real.episodes.iter().enumerate().step_by(15) {
            for (t, vp) in episode.path.iter().enumerate() {
                let inp = real.input(vp, t as u32);
                check_viewpoint(&inp, &episode.instruction, k as u64).unwrap();
                let mut first = module(json!({"retention": 1.0}));
                let mut near = module(json!({"retention": 1.0, "order": "distance"}));
                first.reset(&ctx(&episode.instruction, 0)).unwrap();
                reordered += usize::from(ids(&inp, &mut first) != ids(&inp, &mut near));
            }
        }
        let instruction = &real.episodes[0].instruction;
        let viewpoints: Vec<String> = real.table.viewpoints().map(str::to_string).collect();
        for vp in viewpoints.iter().step_by(3) {
            check_viewpoint(&real.input(vp, 0), instruction, 1).unwrap();
        }
    }
    // Real instructions mention real objects: instruction-first must differ from plain
    // distance order somewhere along the reference paths.
    assert!(reordered > 0, "no viewpoint put a mentioned object first");
    eprintln!("{reordered} path viewpoints reordered by mentions");
}
