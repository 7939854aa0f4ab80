//! Writes a training set for the onnx-detector's per-point classifier: synthetic houses are
//! rendered with the sensor, every frame goes through the plugin's own feature code, and each
//! sampled point is labelled from the sensor's instance images (ground truth the plugin never
//! sees) through `models/onnx-detector/synth_labels.tsv`.
//!
//! ```text
//! cargo run --release -p vlnbound-onnx-detector --example training_data -- \
//!     --seed 9001 --houses 12 --viewpoints 8 --vocabulary scannet200 --view multi \
//!     --points-per-frame 100 --out target/detector-data/s200-multi
//! ```
//!
//! Output: `dataset.npz` (`features` float32 [N, 18], `labels` int64 [N], `group` int64 [N],
//! the viewpoint index) and `dataset.json` (feature names, classes, vocabulary, void classes,
//! provenance), the input of `scripts/train/train_detector.py`.
//! `--view single` takes one frame per viewpoint (at a seeded heading) and all its points: the
//! single-view training data of Table I; `multi` takes every frame, `--points-per-frame` of each.

use std::collections::BTreeMap;
use std::path::PathBuf;

use vlnbound_onnx_detector::features::{FEATURE_COUNT, FEATURE_NAMES, frame_points};
use vlnbound_sensor::{NpyArray, Sensor, SensorConfig, SensorScene, is_open_class, write_arrays_npz};
use vlnbound_synth::{SynthConfig, World};

struct Args {
    seed: u64,
    houses: u32,
    viewpoints: usize,
    vocabulary: String,
    /// Single-view frames (one per viewpoint, every point).
    single: bool,
    /// Multi-view frames (every frame, `points_per_frame` of each).
    multi: bool,
    points_per_frame: usize,
    stride: usize,
    labels: PathBuf,
    out: PathBuf,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        seed: 9001,
        houses: 12,
        viewpoints: 8,
        vocabulary: "scannet200".into(),
        single: false,
        multi: true,
        points_per_frame: 100,
        stride: 4,
        labels: PathBuf::from("models/onnx-detector/synth_labels.tsv"),
        out: PathBuf::from("target/detector-data"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || it.next().ok_or(format!("{k} needs a value"));
        let num = |s: String| s.parse::<u64>().map_err(|e| format!("{k}: {e}"));
        match k.as_str() {
            "--seed" => a.seed = num(v()?)?,
            "--houses" => a.houses = num(v()?)? as u32,
            "--viewpoints" => a.viewpoints = num(v()?)? as usize,
            "--vocabulary" => a.vocabulary = v()?,
            "--view" => match v()?.as_str() {
                "single" => (a.single, a.multi) = (true, false),
                "multi" => (a.single, a.multi) = (false, true),
                "both" => (a.single, a.multi) = (true, true),
                other => return Err(format!("--view {other}: expected single, multi or both")),
            },
            "--points-per-frame" => a.points_per_frame = num(v()?)? as usize,
            "--stride" => a.stride = num(v()?)? as usize,
            "--labels" => a.labels = v()?.into(),
            "--out" => a.out = v()?.into(),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(a)
}

/// The vocabulary's class list (void first) and the raw-name -> class mapping.
fn classes(args: &Args) -> Result<(Vec<String>, BTreeMap<String, String>), String> {
    let text = std::fs::read_to_string(&args.labels).map_err(|e| format!("{}: {e}", args.labels.display()))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or_default().split('\t').collect();
    let col = header.iter().position(|h| *h == args.vocabulary).ok_or(format!(
        "{}: no column `{}`",
        args.labels.display(),
        args.vocabulary
    ))?;
    let map: BTreeMap<String, String> = lines
        .map(|l| l.split('\t').collect::<Vec<_>>())
        .filter(|c| c.len() > col)
        .map(|c| (c[0].to_string(), c[col].to_string()))
        .collect();
    let names = vocabulary_names(&args.vocabulary)?;
    let mut classes = vec!["void".to_string()];
    classes.extend(names);
    Ok((classes, map))
}

/// The full class list of a vocabulary, from the vocab-mapper's tables (their `label` column).
fn vocabulary_names(vocabulary: &str) -> Result<Vec<String>, String> {
    let path = PathBuf::from(format!("plugins/vocab-mapper/data/{vocabulary}.tsv"));
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .filter_map(|l| l.split('\t').next())
        .map(String::from)
        .collect())
}

fn main() -> Result<(), String> {
    let args = parse()?;
    let (classes, map) = classes(&args)?;
    let index_of = |raw: &str| -> Result<i64, String> {
        if is_open_class(raw) {
            return Ok(0); // openings are never solids: the sensor sees through them
        }
        let name = map.get(raw).ok_or(format!("{}: no row for `{raw}`", args.labels.display()))?;
        Ok(classes.iter().position(|c| c == name).unwrap_or(0) as i64)
    };
    let world = World::generate(&SynthConfig { seed: args.seed, houses: args.houses, ..SynthConfig::default() })
        .map_err(|e| e.to_string())?;
    let sensor = Sensor::new(SensorConfig::default()).map_err(|e| e.to_string())?;
    let mut rng = args.seed ^ 0x5eed;
    let mut next = move || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (rng >> 33) as usize
    };
    let (mut features, mut labels, mut group) = (Vec::<f32>::new(), Vec::<i64>::new(), Vec::<i64>::new());
    let mut viewpoint = 0i64;
    for house in world.houses() {
        let scene = SensorScene::from_synth_house(house).map_err(|e| e.to_string())?;
        let object_class: Vec<i64> =
            house.objects().objects().iter().map(|o| index_of(&o.raw_name)).collect::<Result<_, _>>()?;
        let vps = house.viewpoints();
        let step = (vps.len() / args.viewpoints.max(1)).max(1);
        for vp in vps.iter().step_by(step).take(args.viewpoints) {
            let turn =
                sensor.render_turn(&scene, house.scan(), &vp.id, &vp.position_in_world).map_err(|e| e.to_string())?;
            let structural: Vec<i64> =
                turn.class_names.iter().map(|n| map.get(n).map_or(Ok(0), |_| index_of(n))).collect::<Result<_, _>>()?;
            // (frame, every point?): the single-view frame at a seeded heading, then the turn.
            let mut frames: Vec<(usize, bool)> = Vec::new();
            if args.single {
                frames.push((next() % turn.frames.len(), true));
            }
            if args.multi {
                frames.extend((0..turn.frames.len()).map(|f| (f, false)));
            }
            for (f, every) in frames {
                let points = frame_points(&turn.frames[f], args.stride)?;
                let truth = &turn.truth[f];
                let mut picks: Vec<usize> = (0..points.len()).collect();
                if !every && picks.len() > args.points_per_frame {
                    // Partial Fisher-Yates: a seeded sample without replacement.
                    for i in 0..args.points_per_frame {
                        let j = i + next() % (picks.len() - i);
                        picks.swap(i, j);
                    }
                    picks.truncate(args.points_per_frame);
                    picks.sort_unstable();
                }
                for i in picks {
                    let px = points.pixel[i] as usize;
                    let inst = truth.instance[px];
                    let label = if inst < 0 {
                        continue;
                    } else if (inst as u32) < turn.object_count {
                        object_class[inst as usize]
                    } else {
                        let c = truth.class_id[px];
                        if c < 0 { 0 } else { structural[c as usize] }
                    };
                    features.extend_from_slice(&points.features[i * FEATURE_COUNT..(i + 1) * FEATURE_COUNT]);
                    labels.push(label);
                    group.push(viewpoint);
                }
            }
            viewpoint += 1;
        }
    }
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let n = labels.len();
    let bytes_f: Vec<u8> = features.iter().flat_map(|x| x.to_le_bytes()).collect();
    let bytes_l: Vec<u8> = labels.iter().flat_map(|x| x.to_le_bytes()).collect();
    let bytes_g: Vec<u8> = group.iter().flat_map(|x| x.to_le_bytes()).collect();
    write_arrays_npz(
        &args.out.join("dataset.npz"),
        &[
            ("features", NpyArray::new("<f4", vec![n, FEATURE_COUNT], bytes_f)),
            ("labels", NpyArray::new("<i8", vec![n], bytes_l)),
            ("group", NpyArray::new("<i8", vec![n], bytes_g)),
        ],
    )
    .map_err(|e| e.to_string())?;
    let void: Vec<&String> =
        classes.iter().filter(|c| ["void", "wall", "floor", "ceiling"].contains(&c.as_str())).collect();
    let meta = serde_json::json!({
        "feature_names": FEATURE_NAMES,
        "classes": classes,
        "vocabulary": args.vocabulary,
        "void_classes": void,
        "source": {
            "generator": "vlnbound-synth", "world_seed": args.seed, "houses": args.houses,
            "viewpoints_per_house": args.viewpoints, "view": match (args.single, args.multi) { (true, true) => "both", (true, false) => "single", _ => "multi" },
            "points_per_frame": if args.multi { args.points_per_frame.into() } else { serde_json::Value::Null },
            "stride": args.stride, "sensor": "160x120, hfov 90, 40 frames, no noise",
            "viewpoints": viewpoint, "samples": n,
        },
    });
    let text = serde_json::to_string_pretty(&meta).map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("dataset.json"), text).map_err(|e| e.to_string())?;
    eprintln!("wrote {} samples of {viewpoint} viewpoints to {}", n, args.out.display());
    Ok(())
}
