//! A real llama-server for the tests: the one `scripts/llm-server.sh start` runs when
//! `VLNBOUND_LLM_BASE_URL` is set, otherwise one started here from the binary and GGUF that
//! `scripts/setup.sh` caches (or `VLNBOUND_LLAMA_SERVER` / `VLNBOUND_LLM_GGUF`) on a free
//! loopback port and killed on drop.
//!
//! Missing pieces make [`LlamaServer::start`] print a notice and return `None`, unless
//! `VLNBOUND_REQUIRE_LLM=1`, in which case it panics (CI runs setup.sh first and sets it).
//!
//! Standard library only, so that other crates' tests and benches can include this file with
//! `#[path]` (the root package's `tests/harness_llm.rs` does).

use std::io::{Read, Write};
use std::net::TcpStream;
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
    std::env::var_os("VLNBOUND_CACHE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".cache").join("vlnbound"))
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
            let host = url.trim_start_matches("http://").split('/').next().unwrap_or_default().to_string();
            assert!(healthy(&host), "VLNBOUND_LLM_BASE_URL={url} is set but http://{host}/health does not answer");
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
        // Unique per process and test: several test binaries may start servers at once.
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
        let start = Instant::now();
        loop {
            if let Some(Ok(Some(status))) = self.child.as_mut().map(Child::try_wait) {
                panic!("llama-server exited with {status} during start-up; log: {}", self.log.display());
            }
            if healthy(&format!("127.0.0.1:{port}")) {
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

/// Whether `GET http://<host>/health` answers 200 within two seconds.
fn healthy(host: &str) -> bool {
    let Ok(addr) = host.parse::<std::net::SocketAddr>().or_else(|_| {
        std::net::ToSocketAddrs::to_socket_addrs(host).map_err(|_| ()).and_then(|mut a| a.next().ok_or(()))
    }) else {
        return false;
    };
    let Ok(mut s) = TcpStream::connect_timeout(&addr, Duration::from_secs(2)) else { return false };
    let _ = s.set_read_timeout(Some(Duration::from_secs(2)));
    if s.write_all(format!("GET /health HTTP/1.0\r\nHost: {host}\r\n\r\n").as_bytes()).is_err() {
        return false;
    }
    let mut head = Vec::new();
    let _ = s.read_to_end(&mut head);
    let text = String::from_utf8_lossy(&head);
    let mut status = text.lines().next().unwrap_or_default().split_whitespace();
    status.next().is_some_and(|v| v.starts_with("HTTP/1.")) && status.next() == Some("200")
}
