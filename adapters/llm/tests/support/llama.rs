//! A real llama-server for the tests: the one `scripts/llm-server.sh start` runs when
//! `VLNBOUND_LLM_BASE_URL` is set, otherwise one started here from the binary and GGUF that
//! `scripts/setup.sh` caches (or `VLNBOUND_LLAMA_SERVER` / `VLNBOUND_LLM_GGUF`) on a free
//! loopback port and killed on drop.
//!
//! Missing pieces make [`LlamaServer::start`] print a notice and return `None`, unless
//! `VLNBOUND_REQUIRE_LLM=1`, in which case it panics (CI runs setup.sh first and sets it).

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub struct LlamaServer {
    /// `None` for an external server.
    child: Option<Child>,
    pub base_url: String,
    pub log: PathBuf,
}

fn cache_dir() -> PathBuf {
    std::env::var_os("VLNBOUND_CACHE").map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".cache").join("vlnbound")
    })
}

fn required() -> bool {
    std::env::var("VLNBOUND_REQUIRE_LLM").is_ok_and(|v| v == "1")
}

fn path_from(var: &str, default: PathBuf) -> PathBuf {
    std::env::var_os(var).map(PathBuf::from).unwrap_or(default)
}

impl LlamaServer {
    pub fn start(test: &str) -> Option<Self> {
        if let Ok(url) = std::env::var("VLNBOUND_LLM_BASE_URL") {
            let health = format!("{}/health", url.trim_end_matches('/').trim_end_matches("/v1"));
            let ok = reqwest::blocking::get(&health).is_ok_and(|r| r.status().is_success());
            assert!(ok, "VLNBOUND_LLM_BASE_URL={url} is set but {health} does not answer");
            eprintln!("{test}: using the server at {url}");
            return Some(Self { child: None, base_url: url, log: PathBuf::new() });
        }
        let bin = path_from("VLNBOUND_LLAMA_SERVER", cache_dir().join("llama/bin/llama-server"));
        let gguf = path_from("VLNBOUND_LLM_GGUF", cache_dir().join("llama/gemma-3-270m-q4_k_m.gguf"));
        for (what, p) in [("llama-server binary", &bin), ("GGUF weights", &gguf)] {
            if !p.is_file() {
                let msg = format!("{test}: no {what} at {} (run scripts/setup.sh)", p.display());
                if required() {
                    panic!("{msg}; VLNBOUND_REQUIRE_LLM=1 makes this a failure");
                }
                eprintln!("notice: {msg}; skipping the real-server test");
                return None;
            }
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let log = std::env::temp_dir().join(format!("vlnbound-llm-{test}-{}.log", std::process::id()));
        let threads = std::env::var("VLNBOUND_LLM_THREADS").unwrap_or_else(|_| "1".into());
        let child = Command::new(&bin)
            .args(["-m", &gguf.to_string_lossy(), "--host", "127.0.0.1", "--port", &port.to_string()])
            .args(["--threads", &threads, "--ctx-size", "2048", "--parallel", "1", "--no-webui"])
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&log).unwrap())
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", bin.display()));
        let mut server = Self { child: Some(child), base_url: format!("http://127.0.0.1:{port}/v1"), log };
        server.wait_healthy(port, Duration::from_secs(180));
        Some(server)
    }

    fn wait_healthy(&mut self, port: u16, limit: Duration) {
        let http = reqwest::blocking::Client::builder().timeout(Duration::from_secs(2)).build().unwrap();
        let start = Instant::now();
        loop {
            if let Some(Ok(Some(status))) = self.child.as_mut().map(Child::try_wait) {
                panic!("llama-server exited with {status} during start-up; log: {}", self.log.display());
            }
            if http.get(format!("http://127.0.0.1:{port}/health")).send().is_ok_and(|r| r.status().is_success()) {
                eprintln!("llama-server healthy on port {port} after {:.1} s", start.elapsed().as_secs_f64());
                return;
            }
            assert!(start.elapsed() < limit, "llama-server not healthy after {limit:?}; log: {}", self.log.display());
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

impl Drop for LlamaServer {
    fn drop(&mut self) {
        if let Some(child) = &mut self.child {
            let _ = child.kill();
            let _ = child.wait();
            // Keep the server's log only when a test failed.
            if !std::thread::panicking() {
                let _ = std::fs::remove_file(&self.log);
            }
        }
    }
}
