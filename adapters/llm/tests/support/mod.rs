//! Test support: a scripted HTTP server on 127.0.0.1:0, planner inputs, a real llama-server.
#![allow(dead_code)]

pub mod episode;
pub mod llama;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use nalgebra::{Point3, Vector3};
use serde_json::{Value, json};
use vlnbound_core::modules::PlanReason;
use vlnbound_core::{Candidate, Detection, EpisodeContext, OrientedBox, PlannerInput, TemporalObjectGraph};

/// One scripted reply.
#[derive(Debug, Clone)]
pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
    /// Wait this long before answering.
    pub delay: Duration,
}

impl Reply {
    /// 200 with a chat completion whose content is `content`.
    pub fn answer(content: &str, prompt_tokens: u64, completion_tokens: u64) -> Self {
        let body = json!({
            "id": "x", "object": "chat.completion", "model": "scripted",
            "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                      "total_tokens": prompt_tokens + completion_tokens},
        });
        Self { status: 200, headers: vec![], body: body.to_string(), delay: Duration::ZERO }
    }
    /// A choice answer.
    pub fn choice(option: &str) -> Self {
        Self::answer(&json!({"choice": option}).to_string(), 100, 8)
    }
    pub fn status(status: u16, body: &str) -> Self {
        Self { status, headers: vec![], body: body.into(), delay: Duration::ZERO }
    }
    pub fn header(mut self, k: &str, v: &str) -> Self {
        self.headers.push((k.into(), v.into()));
        self
    }
    pub fn delayed(mut self, d: Duration) -> Self {
        self.delay = d;
        self
    }
}

/// One request the server received.
#[derive(Debug, Clone)]
pub struct Received {
    pub path: String,
    pub headers: Vec<(String, String)>,
    pub body: Value,
}

impl Received {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(k, _)| k.eq_ignore_ascii_case(name)).map(|(_, v)| v.as_str())
    }
}

/// A server that answers requests with the scripted replies, in order; after the script it
/// answers 500 "script exhausted".
pub struct ScriptedServer {
    pub base_url: String,
    received: Arc<Mutex<Vec<Received>>>,
}

impl ScriptedServer {
    pub fn start(script: Vec<Reply>) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        let received = Arc::new(Mutex::new(Vec::new()));
        let script = Arc::new(Mutex::new(std::collections::VecDeque::from(script)));
        let rec = Arc::clone(&received);
        thread::spawn(move || {
            for stream in listener.incoming() {
                let Ok(stream) = stream else { continue };
                let Some(req) = read_request(&stream) else { continue };
                // Pick the reply in arrival order, then answer on a thread so a slow reply
                // does not hold up the next connection.
                rec.lock().unwrap().push(req);
                let reply =
                    script.lock().unwrap().pop_front().unwrap_or_else(|| Reply::status(500, "script exhausted"));
                thread::spawn(move || write_reply(stream, reply));
            }
        });
        Self { base_url: format!("http://127.0.0.1:{port}/v1"), received }
    }

    pub fn received(&self) -> Vec<Received> {
        self.received.lock().unwrap().clone()
    }

    pub fn request_count(&self) -> usize {
        self.received.lock().unwrap().len()
    }
}

fn read_request(stream: &TcpStream) -> Option<Received> {
    let mut reader = BufReader::new(stream.try_clone().ok()?);
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    let path = line.split_whitespace().nth(1)?.to_string();
    let mut headers = Vec::new();
    loop {
        let mut h = String::new();
        reader.read_line(&mut h).ok()?;
        let h = h.trim_end();
        if h.is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            headers.push((k.trim().to_string(), v.trim().to_string()));
        }
    }
    let len: usize = headers
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case("content-length"))
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0);
    let mut body = vec![0u8; len];
    reader.read_exact(&mut body).ok()?;
    let body = serde_json::from_slice(&body).unwrap_or(Value::Null);
    Some(Received { path, headers, body })
}

fn write_reply(mut stream: TcpStream, reply: Reply) {
    thread::sleep(reply.delay);
    let reason = match reply.status {
        200 => "OK",
        429 => "Too Many Requests",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        400 => "Bad Request",
        _ => "Status",
    };
    let mut head = format!(
        "HTTP/1.1 {} {reason}\r\ncontent-type: application/json\r\ncontent-length: {}\r\nconnection: close\r\n",
        reply.status,
        reply.body.len()
    );
    for (k, v) in &reply.headers {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    // The client may have given up (timeout): write errors are expected then.
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(reply.body.as_bytes());
    let _ = stream.flush();
}

/// A fresh directory under the system temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vlnbound-llm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file under `dir`, recursively.
pub fn files_under(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() { stack.push(p) } else { out.push(p) }
        }
    }
    out.sort();
    out
}

fn det(label: &str, x: f64, y: f64) -> Detection {
    Detection {
        object_id: None,
        label: label.into(),
        score: 1.0,
        bbox: OrientedBox::axis_aligned(Point3::new(x, y, 1.0), Vector3::new(1.0, 0.2, 2.0)),
        achieved_iou: None,
    }
}

pub fn context() -> EpisodeContext {
    EpisodeContext {
        instr_id: "synthetic_0".into(),
        scan: "synthetic".into(),
        instruction: "Walk past the sofa, go through the door and stop next to the table.".into(),
        start_viewpoint: "vp0".into(),
        heading_rad: 0.0,
        seed: 7,
    }
}

/// A mid-episode planner input: three time nodes, three candidates, four visible objects.
pub fn planner_input() -> PlannerInput {
    let mut graph = TemporalObjectGraph::new();
    graph.push("vp0", ["bed", "lamp", "window"]);
    graph.push("vp1", ["door", "picture", "sofa"]);
    graph.push("vp2", ["door", "sofa", "table", "chair"]);
    PlannerInput {
        t: 2,
        viewpoint: "vp2".into(),
        heading_rad: 0.3,
        graph,
        detections: vec![det("door", 1.0, 2.0), det("sofa", -1.0, 1.0), det("table", 2.0, 0.0), det("chair", 2.5, 0.5)],
        candidates: vec![
            Candidate {
                viewpoint: "vp1".into(),
                heading_rad: 3.4,
                distance_m: 2.1,
                rise_m: 0.0,
                objects: vec!["picture".into()],
                further: vec![],
            },
            Candidate {
                viewpoint: "vp3".into(),
                heading_rad: 0.4,
                distance_m: 1.8,
                rise_m: 0.0,
                objects: vec!["door".into()],
                further: vec![],
            },
            Candidate {
                viewpoint: "vp4".into(),
                heading_rad: 1.9,
                distance_m: 2.6,
                rise_m: 0.0,
                objects: vec!["table".into(), "chair".into()],
                further: vec![],
            },
        ],
        visited: vec!["vp0".into(), "vp1".into(), "vp2".into()],
        reason: PlanReason::SubgoalDone,
    }
}

/// One request and the upstream's answer, as a [`RecordingProxy`] saw them.
#[derive(Debug, Clone)]
pub struct Exchange {
    pub request: Value,
    pub response: Value,
}

/// A proxy on 127.0.0.1:0 that forwards every request to `upstream` (a real server) and
/// records the exchanges, in order: how a real-server transcript is recorded.
pub struct RecordingProxy {
    pub base_url: String,
    exchanges: Arc<Mutex<Vec<Exchange>>>,
}

impl RecordingProxy {
    pub fn start(upstream: &str) -> Self {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = listener.local_addr().unwrap().port();
        let exchanges = Arc::new(Mutex::new(Vec::new()));
        let ex = Arc::clone(&exchanges);
        let upstream = upstream.trim_end_matches("/v1").to_string();
        thread::spawn(move || {
            let client = reqwest::blocking::Client::builder().timeout(Duration::from_secs(600)).build().unwrap();
            // One request at a time: the transcript's order is the order of the calls.
            for stream in listener.incoming() {
                let Ok(stream) = stream else { continue };
                let Some(req) = read_request(&stream) else { continue };
                let resp = client.post(format!("{upstream}{}", req.path)).json(&req.body).send();
                let (status, body) = match resp {
                    Ok(r) => (r.status().as_u16(), r.text().unwrap_or_default()),
                    Err(e) => (502, e.to_string()),
                };
                if status == 200 {
                    let response = serde_json::from_str(&body).unwrap_or(Value::Null);
                    ex.lock().unwrap().push(Exchange { request: req.body.clone(), response });
                }
                write_reply(stream, Reply { status, headers: vec![], body, delay: Duration::ZERO });
            }
        });
        Self { base_url: format!("http://127.0.0.1:{port}/v1"), exchanges }
    }

    pub fn exchanges(&self) -> Vec<Exchange> {
        self.exchanges.lock().unwrap().clone()
    }
}
