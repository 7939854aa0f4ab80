//! The ONNX Runtime side: loading the library once per process, opening a model, checking it
//! against the contract, and classifying points.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ort::environment::Environment;
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::{Tensor, ValueType};
use sha2::{Digest, Sha256};

use crate::contract::{self, INPUT, ModelContract, OUTPUT_LABEL, OUTPUT_SCORE, Port};
use crate::features::FEATURE_COUNT;

/// The environment variable naming the ONNX Runtime library (`scripts/setup.sh ort` sets it).
pub const LIBRARY_ENV: &str = "ORT_DYLIB_PATH";

/// The process's ONNX Runtime: a library can be loaded once per process, so the first path
/// wins and a later, different one is an error.
static RUNTIME: OnceLock<Result<(PathBuf, Environment), String>> = OnceLock::new();

/// Where the library is: the parameter, else [`LIBRARY_ENV`].
pub fn library_path(param: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = param {
        return Ok(p.to_path_buf());
    }
    match std::env::var_os(LIBRARY_ENV) {
        Some(p) if !p.is_empty() => Ok(PathBuf::from(p)),
        _ => Err(format!(
            "the ONNX Runtime library is not set: set {LIBRARY_ENV} (eval \"$(bash scripts/setup.sh ort)\" does) \
             or the parameter `ort_library` to libonnxruntime.so 1.{}+",
            ort::MINOR_VERSION
        )),
    }
}

fn environment(library: &Path) -> Result<&'static Environment, String> {
    let loaded = RUNTIME.get_or_init(|| {
        if !library.is_file() {
            return Err(format!("the ONNX Runtime library {} does not exist", library.display()));
        }
        let builder = ort::init_from(library)
            .map_err(|e| format!("cannot load the ONNX Runtime library {}: {e}", library.display()))?;
        let env = builder.with_name("vlnbound-onnx-detector").build().map_err(|e| e.to_string())?;
        Ok((library.to_path_buf(), env))
    });
    match loaded {
        Ok((path, env)) if path == library => Ok(env),
        Ok((path, _)) => Err(format!(
            "this process already loaded the ONNX Runtime library {}; cannot also load {}",
            path.display(),
            library.display()
        )),
        Err(e) => Err(e.clone()),
    }
}

/// Why a model could not be opened: the runtime library, or the model file itself.
#[derive(Debug, Clone, PartialEq)]
pub enum OpenError {
    /// The ONNX Runtime library is missing, not ONNX Runtime, or too old.
    Library(String),
    /// The model file is missing, corrupt, or breaks the contract.
    Model(String),
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OpenError::Library(e) | OpenError::Model(e) => f.write_str(e),
        }
    }
}

/// An opened, checked model.
pub struct Model {
    session: Session,
    /// What the metadata says.
    pub contract: ModelContract,
    /// SHA-256 of the model file, hex (cache keys, cards).
    pub sha256: String,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model").field("contract", &self.contract).field("sha256", &self.sha256).finish()
    }
}

impl Model {
    /// Opens `path` with the library at `library`, `threads` intra-op threads. Errors name the
    /// file and every way it breaks the contract.
    pub fn open(path: &Path, library: &Path, threads: usize) -> Result<Self, OpenError> {
        let bytes = std::fs::read(path)
            .map_err(|e| OpenError::Model(format!("cannot read the model {}: {e}", path.display())))?;
        let env = environment(library).map_err(OpenError::Library)?;
        let fail = |e: String| OpenError::Model(format!("cannot open the model {}: {e}", path.display()));
        let session = Session::builder(env)
            .map_err(|e| fail(e.to_string()))?
            .with_optimization_level(GraphOptimizationLevel::Level3)
            .map_err(|e| fail(e.to_string()))?
            .with_intra_threads(threads.max(1))
            .map_err(|e| fail(e.to_string()))?
            .with_inter_threads(1)
            .map_err(|e| fail(e.to_string()))?
            .commit_from_memory(&bytes)
            .map_err(|e| fail(e.to_string()))?;
        let port = |name: &str, t: &ValueType| Port {
            name: name.to_string(),
            dtype: t.tensor_type().map(|e| format!("{e:?}").to_lowercase()),
            shape: t.tensor_shape().map(|s| s.to_vec()).unwrap_or_default(),
        };
        let inputs: Vec<Port> = session.inputs().iter().map(|o| port(o.name(), o.dtype())).collect();
        let outputs: Vec<Port> = session.outputs().iter().map(|o| port(o.name(), o.dtype())).collect();
        let meta = session.metadata().map_err(|e| fail(e.to_string()))?;
        let contract = contract::check(&inputs, &outputs, &|k| meta.custom(k)).map_err(|problems| {
            OpenError::Model(format!(
                "the model {} breaks the vlnbound-point-classifier contract (see plugins/onnx-detector/CONTRACT.md):\n  {}",
                path.display(),
                problems.join("\n  ")
            ))
        })?;
        drop(meta);
        let sha256 = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        Ok(Self { session, contract, sha256 })
    }

    /// Class index and score per row of a standardised `n x FEATURE_COUNT` matrix.
    pub fn classify(&mut self, features: Vec<f32>) -> Result<(Vec<i64>, Vec<f32>), String> {
        let n = features.len() / FEATURE_COUNT;
        if n == 0 {
            return Ok((Vec::new(), Vec::new()));
        }
        let input = Tensor::from_array(([n, FEATURE_COUNT], features)).map_err(|e| e.to_string())?;
        let outputs = self.session.run(ort::inputs![INPUT => input]).map_err(|e| format!("inference failed: {e}"))?;
        let (_, labels) = outputs[OUTPUT_LABEL].try_extract_tensor::<i64>().map_err(|e| e.to_string())?;
        let (_, scores) = outputs[OUTPUT_SCORE].try_extract_tensor::<f32>().map_err(|e| e.to_string())?;
        if labels.len() != n || scores.len() != n {
            return Err(format!(
                "the model returned {} labels and {} scores for {n} points",
                labels.len(),
                scores.len()
            ));
        }
        let classes = self.contract.classes.len() as i64;
        if let Some(bad) = labels.iter().find(|&&l| l < 0 || l >= classes) {
            return Err(format!("the model returned class index {bad}, it has {classes} classes"));
        }
        // A NaN score fails every threshold test, so its points vanished without a word
        // (issue 25): the episode fails instead, naming the point.
        if let Some(k) = scores.iter().position(|s| !s.is_finite()) {
            return Err(format!("model output `score` is not finite at point {k} ({})", scores[k]));
        }
        Ok((labels.to_vec(), scores.to_vec()))
    }
}
