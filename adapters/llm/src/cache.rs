//! The content-addressed response cache.
//!
//! Key: sha256 of a version tag and the canonical request body ([`crate::wire::request_body`]:
//! model, messages, sampling parameters, constraint). The API key is a header, never part of
//! the body, so it never reaches a key or a file. Value: the raw response JSON, written to a
//! temporary file and renamed into place so a reader never sees half a file. Layout:
//! `<dir>/<key[..2]>/<key>.json`.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Condvar, LazyLock, Mutex, PoisonError};

use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::error::LlmError;

/// Bump when the key derivation or the stored value changes meaning.
const KEY_VERSION: &str = "vlnbound-llm-cache-v1";

/// Keys being fetched in this process (dir and key). A multi-slot server batches concurrent
/// requests and batching changes its floating-point sums, so two identical requests in flight
/// (two arms at the same state) could get different answers and the last one would win the
/// cache: a cached re-run would then not reproduce the run that filled it. With a claim, the
/// second identical request waits for the first and reads its answer from the cache.
static IN_FLIGHT: LazyLock<(Mutex<BTreeSet<String>>, Condvar)> =
    LazyLock::new(|| (Mutex::new(BTreeSet::new()), Condvar::new()));

/// A claim on a key (see [`ResponseCache::claim`]); released on drop.
#[derive(Debug)]
pub struct KeyClaim {
    id: String,
}

impl Drop for KeyClaim {
    fn drop(&mut self) {
        let (set, cv) = &*IN_FLIGHT;
        set.lock().unwrap_or_else(PoisonError::into_inner).remove(&self.id);
        cv.notify_all();
    }
}

/// The on-disk cache.
#[derive(Debug, Clone)]
pub struct ResponseCache {
    dir: PathBuf,
}

impl ResponseCache {
    /// A cache in `dir` (created on first write).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The cache directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The key of a request body.
    pub fn key(body: &Value) -> String {
        Self::key_in(None, body)
    }

    /// The key of a request body in `namespace` (`None`: [`ResponseCache::key`]'s, unchanged
    /// from earlier versions). Requests of different namespaces never share an entry, even
    /// when their bodies are equal: the `llm` planner's grounded mode has its own.
    pub fn key_in(namespace: Option<&str>, body: &Value) -> String {
        let mut h = Sha256::new();
        h.update(KEY_VERSION.as_bytes());
        h.update(b"\n");
        if let Some(ns) = namespace {
            h.update(b"namespace=");
            h.update(ns.as_bytes());
            h.update(b"\n");
        }
        // serde_json writes a Value deterministically for a given construction order.
        h.update(body.to_string().as_bytes());
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Where the value of `key` lives.
    pub fn path_of(&self, key: &str) -> PathBuf {
        self.dir.join(&key[..2.min(key.len())]).join(format!("{key}.json"))
    }

    /// Claims `key` for this thread until the claim is dropped, waiting while another thread
    /// of this process holds it: one request per key in flight.
    pub fn claim(&self, key: &str) -> KeyClaim {
        let id = format!("{}\n{key}", self.dir.display());
        let (set, cv) = &*IN_FLIGHT;
        let mut held = set.lock().unwrap_or_else(PoisonError::into_inner);
        while held.contains(&id) {
            held = cv.wait(held).unwrap_or_else(PoisonError::into_inner);
        }
        held.insert(id.clone());
        KeyClaim { id }
    }

    /// The raw response stored under `key`; `None` on a miss. An unreadable entry is a miss
    /// (it is overwritten by the next `put`).
    pub fn get(&self, key: &str) -> Option<String> {
        let path = self.path_of(key);
        let text = fs::read_to_string(&path).ok()?;
        if serde_json::from_str::<Value>(&text).is_err() {
            tracing::warn!(path = %path.display(), "llm cache: ignoring an entry that is not JSON");
            return None;
        }
        Some(text)
    }

    /// Stores the raw response under `key` atomically.
    pub fn put(&self, key: &str, raw_response: &str) -> Result<(), LlmError> {
        let path = self.path_of(key);
        let parent = path.parent().unwrap_or(&self.dir);
        let err = |detail: &str, p: &Path, e: std::io::Error| LlmError::Cache {
            detail: format!("{detail} ({e})"),
            path: p.to_path_buf(),
        };
        fs::create_dir_all(parent).map_err(|e| err("cannot create directory", parent, e))?;
        vlnbound_io::write_atomic(&path, raw_response.as_bytes()).map_err(|e| {
            let detail = match e {
                vlnbound_io::IoError::Write { error, .. } => format!("cannot write ({error})"),
                other => other.to_string(),
            };
            LlmError::Cache { detail, path: path.clone() }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_claimed_key_waits_for_its_holder() {
        let cache = ResponseCache::new(tmpdir("claim"));
        let first = cache.claim("k");
        let c2 = cache.clone();
        let waiter = std::thread::spawn(move || {
            let _second = c2.claim("k");
            c2.get("k")
        });
        std::thread::sleep(std::time::Duration::from_millis(50));
        cache.put("k", "{\"answer\": 1}").unwrap();
        let _other = cache.claim("other key");
        drop(first);
        assert_eq!(waiter.join().unwrap().as_deref(), Some("{\"answer\": 1}"), "the waiter reads the first answer");
    }

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vlnbound-llm-cache-unit-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn keys_depend_on_every_answer_relevant_field() {
        let a = json!({"model": "m", "messages": [{"role": "user", "content": "hi"}], "temperature": 0.0});
        let k = ResponseCache::key(&a);
        assert_eq!(k.len(), 64);
        assert_eq!(k, ResponseCache::key(&a.clone()));
        let mut b = a.clone();
        b["model"] = json!("n");
        assert_ne!(k, ResponseCache::key(&b));
        let mut c = a.clone();
        c["temperature"] = json!(0.5);
        assert_ne!(k, ResponseCache::key(&c));
        let mut d = a.clone();
        d["grammar"] = json!("root ::= \"x\"");
        assert_ne!(k, ResponseCache::key(&d));
    }

    #[test]
    fn put_then_get_round_trips_and_leaves_no_temp_files() {
        let dir = tmpdir("roundtrip");
        let cache = ResponseCache::new(&dir);
        let key = ResponseCache::key(&json!({"x": 1}));
        assert_eq!(cache.get(&key), None);
        cache.put(&key, r#"{"choices":[]}"#).unwrap();
        assert_eq!(cache.get(&key).as_deref(), Some(r#"{"choices":[]}"#));
        let names: Vec<String> = fs::read_dir(cache.path_of(&key).parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec![format!("{key}.json")]);
        fs::write(cache.path_of(&key), "truncated{").unwrap();
        assert_eq!(cache.get(&key), None, "a corrupt entry is a miss");
        let _ = fs::remove_dir_all(&dir);
    }
}
