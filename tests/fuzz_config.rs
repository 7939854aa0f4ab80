//! Fuzzing the experiment parser and validator (`vlnbound::config`) on the stable toolchain:
//! every `configs/*.toml` and `tests/config/*.toml`, then mutated copies (see
//! `vlnbound_testkit::fuzz`). No input may panic or hang; every rejection names the file and
//! where in it (a position or a key path). `VLNBOUND_FUZZ_SECS=600` runs it for ten minutes.

use std::path::{Path, PathBuf};

use vlnbound::config;
use vlnbound_testkit::fuzz::{self, Seed, Verdict};

/// The name every fuzzed source is parsed under; errors must carry it.
const FILE: &str = "fuzzed-experiment.toml";

/// Keys and tables of the experiment format, so mutations reach the validator's branches.
const TOKENS: &[&[u8]] = &[
    b"\n[[arms]]\nname = \"x\"\n",
    b"\n[[arms.perception]]\nplugin = \"ideal-masking\"\n",
    b"sweep = { retention = [0.0, 0.5, 1.0], order = [\"a\", \"b\"] }\n",
    b"\n[sensor]\n",
    b"\n[analysis]\nsmatch_buckets = [0.0, 1.0]\n",
    b"\n[planner]\nkind = \"llm\"\n",
    b"call_timeout_s = ",
    b"max_steps = ",
    b"workers = ",
    b"lambda = ",
    b"seeds = [",
    b"cache_mb = ",
    b"houses = ",
    b"sample = ",
    b"ideal = \"sensor\"\n",
    b"hfov_deg = ",
    b"width = ",
    b"+inf",
    b"1979-05-27T07:32:00Z",
    b"0x7fffffffffffffff",
    b"1_000_000",
    b"[[",
    b"]]",
    b"\"\\u00e9\"",
];

fn seeds() -> Vec<Seed> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = ["configs", "tests/config"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap_or_else(|e| panic!("{d}: {e}")))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "expected the shipped configs and the fixtures, found {}", files.len());
    files.iter().map(|f| Seed::new(f.display().to_string(), std::fs::read(f).expect("seed file"))).collect()
}

/// The verdict on one experiment source: a rejection must name [`FILE`] and say where.
fn check(file: &Path, bytes: &[u8]) -> Verdict {
    let result = match std::str::from_utf8(bytes) {
        Ok(text) => config::parse(file, text),
        // Bytes that are not UTF-8 only reach the parser through a file.
        Err(_) => {
            let written = file.with_extension("bin.toml");
            std::fs::write(&written, bytes).expect("write the fuzzed file");
            return judge(&written, config::load(&written));
        }
    };
    judge(file, result)
}

fn judge(file: &Path, result: Result<config::Experiment, config::ConfigError>) -> Verdict {
    match result {
        Ok(exp) if exp.arms.is_empty() => Verdict::Violation("accepted an experiment without arms".into()),
        Ok(_) => Verdict::Accepted,
        Err(e) => {
            let text = e.to_string();
            let name = file.file_name().and_then(|n| n.to_str()).unwrap_or(FILE);
            if !text.contains(name) {
                Verdict::Violation(format!("the error does not name the file: {text}"))
            } else if e.location.is_none() && e.key_path.is_empty() {
                Verdict::Violation(format!("the error says neither where nor which key: {text}"))
            } else if e.message.trim().is_empty() {
                Verdict::Violation(format!("the error says nothing: {text}"))
            } else {
                Verdict::Rejected
            }
        }
    }
}

#[test]
fn fuzzed_experiment_files_never_panic_and_rejections_name_the_file_and_key() {
    let dir = vlnbound_testkit::TempDir::new("fuzz", "config");
    let file = dir.0.join(FILE);
    let report = fuzz::run("experiment-toml", seeds(), TOKENS, 3000, move |bytes| check(&file, bytes));
    assert!(report.accepted > 0 && report.rejected > 0, "{report}");
}

#[test]
fn call_timeout_beyond_a_duration_is_rejected_not_a_panic() {
    // `Duration::from_secs_f64(1e300)` panics; the validator must refuse such a timeout.
    let source = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/quickstart.toml"))
        .expect("quickstart config")
        .replace("lambda = 0.5", "lambda = 0.5\ncall_timeout_s = 1e300");
    let e = config::parse(Path::new(FILE), &source).expect_err("a timeout of 1e300 s must be rejected");
    assert_eq!(e.key_path, "experiment.call_timeout_s", "{e}");
    assert!(e.to_string().contains(FILE) && e.location.is_some(), "{e}");
}

#[test]
fn sweep_expanding_into_too_many_arms_is_rejected_not_expanded() {
    // Ten stages sweeping ten values each would expand into 10^10 arms (a hang, then out of
    // memory); the validator refuses the product before building any.
    let mut source = String::from("[experiment]\nname = \"x\"\n[dataset]\nkind = \"synthetic\"\nhouses = 1\n");
    source.push_str("[[arms]]\nname = \"huge\"\n");
    for s in 0..10 {
        source
            .push_str(&format!("[[arms.perception]]\nplugin = \"p{s}\"\nsweep = {{ k{s} = [0,1,2,3,4,5,6,7,8,9] }}\n"));
    }
    let started = std::time::Instant::now();
    let e = config::parse(Path::new(FILE), &source).expect_err("10^10 arms must be rejected");
    assert!(started.elapsed().as_secs() < 5, "rejected only after {:?}", started.elapsed());
    assert_eq!(e.key_path, "arms[0].perception", "{e}");
    assert!(e.to_string().contains(FILE) && e.message.contains("arms"), "{e}");
}

#[test]
fn invalid_utf8_is_rejected_at_its_position() {
    let dir = vlnbound_testkit::TempDir::new("fuzz", "config-utf8");
    let file = dir.0.join(FILE);
    std::fs::write(&file, b"[experiment]\nname = \"a\xff\"\n").expect("write");
    let e = config::load(&file).expect_err("invalid UTF-8 must be rejected");
    assert_eq!(e.location, Some(config::Location { line: 2, column: 10 }), "{e}");
    assert!(e.to_string().contains(FILE), "{e}");
}
