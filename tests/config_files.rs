//! Experiment files: every `tests/config/valid-*.toml` parses; every `invalid-*.toml` fails
//! with a message containing each of its `# expect:` lines.

use std::path::{Path, PathBuf};

use vlnbound::config;

fn fixtures(prefix: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/config");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/config exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(prefix) && n.ends_with(".toml"))
        })
        .collect();
    out.sort();
    out
}

#[test]
fn invalid_files_name_the_key_and_position() {
    let files = fixtures("invalid-");
    assert!(files.len() >= 10, "expected the invalid fixtures, found {}", files.len());
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let expects: Vec<&str> = text.lines().filter_map(|l| l.strip_prefix("# expect: ")).collect();
        assert!(!expects.is_empty(), "{} has no `# expect:` line", f.display());
        let err = config::load(&f).expect_err(&format!("{} must be rejected", f.display())).to_string();
        assert!(err.contains(&*f.to_string_lossy()), "{}: message must name the file: {err}", f.display());
        for e in expects {
            assert!(err.contains(e), "{}: expected `{e}` in: {err}", f.display());
        }
    }
}

#[test]
fn valid_sweeps_expand_in_order() {
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/config/valid-sweeps.toml");
    let exp = config::load(&f).unwrap();
    let names: Vec<&str> = exp.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names.len(), 6 + 5 + 4);
    assert_eq!(names[0], "masking[retention=0.0]");
    assert_eq!(names[5], "masking[retention=1.0]");
    assert_eq!(names[6], "drift[target_iou=0.05]");
    assert_eq!(
        &names[11..],
        [
            "stacked[retention=0.4,target_iou=0.2]",
            "stacked[retention=0.4,target_iou=0.6]",
            "stacked[retention=0.8,target_iou=0.2]",
            "stacked[retention=0.8,target_iou=0.6]"
        ]
    );
    let stacked = &exp.arms[12];
    assert_eq!(stacked.stages[0].params["retention"], 0.4);
    assert_eq!(stacked.stages[1].params["target_iou"], 0.6);
    assert_eq!(stacked.control("retention"), Some(0.4));
    assert_eq!(exp.arms[1].stages[0].params["order"], "instruction-first");
    assert_eq!(exp.seeds, vec![0, 1]);
    assert_eq!(exp.max_steps, 15);
    assert_eq!(exp.output_dir, PathBuf::from("runs/valid-sweeps"));
}

#[test]
fn shipped_configs_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            config::load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 1, "configs/ holds no experiment file");
}

#[test]
fn json_schema_is_committed_and_current() {
    let generated = serde_json::to_string_pretty(&config::json_schema()).unwrap() + "\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/experiment.schema.json");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    let schema = config::json_schema();
    for key in ["experiment", "dataset", "arms"] {
        assert!(schema["properties"].get(key).is_some(), "schema lacks `{key}`");
    }
    assert_eq!(
        committed, generated,
        "configs/experiment.schema.json is stale: run `vlnbound config schema > configs/experiment.schema.json`"
    );
}

#[test]
fn relative_plugin_dirs_and_data_are_taken_from_the_file() {
    let text = r#"
[experiment]
name = "rel"
plugin_dirs = ["plugins", "/opt/vlnbound/plugins"]
[dataset]
kind = "r2r"
split = "val_seen"
data = "../data"
[[arms]]
name = "a"
[[arms.perception]]
plugin = "ideal-masking"
"#;
    let exp = config::parse(Path::new("/work/exps/rel.toml"), text).unwrap();
    assert_eq!(exp.plugin_dirs, vec![PathBuf::from("/work/exps/plugins"), PathBuf::from("/opt/vlnbound/plugins")]);
    match exp.dataset {
        config::DatasetSpec::R2r { data, .. } => assert_eq!(data, Some(PathBuf::from("/work/exps/../data"))),
        other => panic!("{other:?}"),
    }
    // The output directory stays relative to where vlnbound runs.
    assert_eq!(exp.output_dir, PathBuf::from("runs/rel"));
}

#[test]
fn an_arms_planner_and_vocabulary_sweep_with_its_stages() {
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/config/valid-module-sweeps.toml");
    let exp = config::load(&f).unwrap();
    let names: Vec<&str> = exp.arms.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names.len(), 8);
    assert_eq!(names[0], "modes[retention=0.5,grounded=false,core_k=5]");
    assert_eq!(names[7], "modes[retention=1.0,grounded=true,core_k=40]");
    let last = &exp.arms[7];
    assert_eq!(last.planner.as_ref().unwrap().params["grounded"], true);
    assert_eq!(last.vocabulary.as_ref().unwrap().params["core_k"], 40);
    assert_eq!(last.stages[0].params["retention"], 1.0);
    assert_eq!(last.swept["core_k"], 40);
    assert_eq!(exp.arms[0].planner.as_ref().unwrap().params["grounded"], false);
}
