//! One plugin process: spawn, hello, request/answer with a deadline, death and kill.
//!
//! The child runs in a process group of its own, so a kill also ends whatever it started; its
//! stderr is read by one small thread that forwards each line to the log and keeps the last
//! lines for the error of a crash.

use std::collections::VecDeque;
use std::os::fd::AsRawFd;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{ChildStdin, ChildStdout, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::process::{
    Encoding, ErrorStatus, HostMessage, PROTOCOL_VERSION, PluginMessage, frame_prefix, parse_prefix,
};

use super::io::{PipeError, Reader, set_nonblocking, write_all};
use super::launch::Launch;
use crate::HostError;

/// Lines of stderr kept for a crash report.
const TAIL_LINES: usize = 12;
/// Longest line kept (a binary dump must not fill an error message).
const TAIL_LINE_CHARS: usize = 400;
/// How long a process gets to exit after `shutdown` before it is killed.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);

/// A live plugin process.
pub(crate) struct Child {
    /// The plugin's name (the command line until the manifest is known).
    pub(crate) label: String,
    process: std::process::Child,
    stdin: Option<ChildStdin>,
    /// Held open for `reader`, which reads its descriptor.
    _stdout: ChildStdout,
    reader: Reader,
    tail: Arc<Mutex<VecDeque<String>>>,
    stderr_thread: Option<JoinHandle<()>>,
    /// How calls are encoded (the plugin's choice in its hello).
    pub(crate) encoding: Encoding,
    memory_limit_bytes: Option<u64>,
    /// The plugin side's SDK and version, from its hello.
    pub(crate) sdk: String,
    /// Why the process is gone, once it is.
    ended: Option<String>,
}

impl Child {
    /// Starts `launch` and does the hello within `timeout`.
    pub(crate) fn start(launch: &Launch, label: &str, timeout: Duration) -> Result<Self, HostError> {
        let mut cmd = std::process::Command::new(&launch.program);
        cmd.args(&launch.args)
            .current_dir(&launch.cwd)
            .envs(&launch.env)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        if let Some(limit) = launch.memory_limit_bytes {
            // SAFETY: setrlimit is async-signal-safe; the closure touches nothing else.
            unsafe {
                cmd.pre_exec(move || {
                    let r = libc::rlimit { rlim_cur: limit as libc::rlim_t, rlim_max: limit as libc::rlim_t };
                    if libc::setrlimit(libc::RLIMIT_AS, &r) != 0 {
                        return Err(std::io::Error::last_os_error());
                    }
                    Ok(())
                });
            }
        }
        let spawn_error = |error| HostError::Spawn { command: launch.command_line(), error, cwd: launch.cwd.clone() };
        let mut process = cmd.spawn().map_err(spawn_error)?;
        let (Some(stdin), Some(stdout), Some(stderr)) =
            (process.stdin.take(), process.stdout.take(), process.stderr.take())
        else {
            let _ = process.kill();
            return Err(spawn_error(std::io::Error::other("the child's pipes are missing")));
        };
        for fd in [stdin.as_raw_fd(), stdout.as_raw_fd()] {
            set_nonblocking(&fd).map_err(spawn_error)?;
        }
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let stderr_thread = spawn_stderr_reader(stderr, label.to_string(), Arc::clone(&tail));
        let reader = Reader::new(stdout.as_raw_fd());
        let mut child = Child {
            label: label.to_string(),
            process,
            stdin: Some(stdin),
            _stdout: stdout,
            reader,
            tail,
            stderr_thread,
            encoding: Encoding::Json,
            memory_limit_bytes: launch.memory_limit_bytes,
            sdk: String::new(),
            ended: None,
        };
        child.hello(launch.encodings.clone(), timeout)?;
        Ok(child)
    }

    fn hello(&mut self, encodings: Vec<Encoding>, timeout: Duration) -> Result<(), HostError> {
        let hello = HostMessage::Hello {
            protocol: PROTOCOL_VERSION,
            host: "vlnbound".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            encodings: encodings.clone(),
        };
        let header = serde_json::to_vec(&hello).map_err(|e| self.protocol("hello", e.to_string()))?;
        let (reply, _) = self.exchange("hello", &header, &[], timeout)?;
        match reply {
            PluginMessage::Hello { protocol, encoding, sdk, version } => {
                self.sdk = format!("{sdk} {version}").trim().to_string();
                if protocol != PROTOCOL_VERSION {
                    let detail = format!(
                        "the plugin speaks process protocol version {protocol}, this host speaks {PROTOCOL_VERSION}"
                    );
                    return Err(self.protocol_fatal("hello", detail));
                }
                if !encodings.contains(&encoding) {
                    return Err(
                        self.protocol_fatal("hello", format!("the plugin chose encoding {encoding:?}, not offered"))
                    );
                }
                self.encoding = encoding;
                Ok(())
            }
            other => Err(self.protocol_fatal("hello", format!("expected a hello, got {other:?}"))),
        }
    }

    /// Sends one message and returns the answer (log messages on the way are logged), all
    /// within `timeout`. A timeout kills the process; a dead process is reported with its exit.
    pub(crate) fn exchange(
        &mut self,
        method: &'static str,
        header: &[u8],
        payload: &[u8],
        timeout: Duration,
    ) -> Result<(PluginMessage, Vec<u8>), HostError> {
        if let Some(why) = &self.ended {
            return Err(HostError::Ended { plugin: self.label.clone(), method, why: why.clone() });
        }
        let started = Instant::now();
        let deadline = started.checked_add(timeout);
        match self.exchange_inner(header, payload, deadline) {
            Ok(answer) => Ok(answer),
            Err(PipeError::Timeout) => {
                self.kill();
                self.ended = Some(format!("killed after {method} timed out"));
                Err(HostError::Killed { plugin: self.label.clone(), method, elapsed: started.elapsed() })
            }
            Err(PipeError::Closed) => Err(self.died(method)),
            Err(PipeError::Io(e)) => Err(self.protocol_fatal(method, e.to_string())),
        }
    }

    fn exchange_inner(
        &mut self,
        header: &[u8],
        payload: &[u8],
        deadline: Option<Instant>,
    ) -> Result<(PluginMessage, Vec<u8>), PipeError> {
        let fd = self.stdin.as_ref().map(AsRawFd::as_raw_fd).ok_or(PipeError::Closed)?;
        let mut head = Vec::with_capacity(8 + header.len());
        head.extend_from_slice(&frame_prefix(header.len(), payload.len()));
        head.extend_from_slice(header);
        write_all(fd, &head, deadline)?;
        write_all(fd, payload, deadline)?;
        loop {
            let mut prefix = [0u8; 8];
            self.reader.read_exact(&mut prefix, deadline)?;
            let (h, p) = parse_prefix(prefix).map_err(|e| PipeError::Io(std::io::Error::other(e.to_string())))?;
            let mut header = vec![0u8; h];
            self.reader.read_exact(&mut header, deadline)?;
            let mut payload = vec![0u8; p];
            self.reader.read_exact(&mut payload, deadline)?;
            let message: PluginMessage = serde_json::from_slice(&header).map_err(|e| {
                PipeError::Io(std::io::Error::other(format!(
                    "a header that is not a plugin message: {e}: {}",
                    String::from_utf8_lossy(&header[..header.len().min(200)])
                )))
            })?;
            match message {
                PluginMessage::Log { level, message } => log(&self.label, &level, &message),
                answer => return Ok((answer, payload)),
            }
        }
    }

    /// Decodes an answer: `ok` with its JSON value (`null` when absent), or the error.
    pub(crate) fn json_value<T: DeserializeOwned>(
        &self,
        method: &'static str,
        answer: PluginMessage,
    ) -> Result<T, HostError> {
        match answer {
            PluginMessage::Ok { value } => {
                let value = value.unwrap_or(serde_json::Value::Null);
                serde_json::from_value(value).map_err(|e| HostError::Malformed {
                    plugin: self.label.clone(),
                    method,
                    detail: e.to_string(),
                })
            }
            other => Err(self.error_of(method, other)),
        }
    }

    /// The host error of a non-`ok` answer.
    pub(crate) fn error_of(&self, method: &'static str, answer: PluginMessage) -> HostError {
        let plugin = self.label.clone();
        match answer {
            PluginMessage::Error { status, error, message } => {
                let text = message.unwrap_or_default();
                match status {
                    ErrorStatus::Module => {
                        let error = error.unwrap_or_else(|| ModuleError::failed(text));
                        HostError::Module { method, error: crate::instance::without_own_prefix(&plugin, error), plugin }
                    }
                    ErrorStatus::Panic => HostError::Panicked { plugin, method, message: text },
                    ErrorStatus::BadRequest | ErrorStatus::BadMethod => {
                        HostError::Rejected { plugin, method, detail: text }
                    }
                }
            }
            other => HostError::Protocol { plugin, method, detail: format!("expected ok or error, got {other:?}") },
        }
    }

    /// A protocol error that leaves the stream in an unknown state: the process is killed.
    pub(crate) fn protocol_fatal(&mut self, method: &'static str, detail: String) -> HostError {
        self.kill();
        self.ended = Some(format!("killed after a protocol error in {method}"));
        self.protocol(method, detail)
    }

    fn protocol(&self, method: &'static str, detail: String) -> HostError {
        HostError::Protocol { plugin: self.label.clone(), method, detail }
    }

    /// The error of a process that closed its stdout: its exit status and stderr tail.
    fn died(&mut self, method: &'static str) -> HostError {
        let status = wait_for(&mut self.process, SHUTDOWN_GRACE).or_else(|| {
            self.kill();
            self.process.wait().ok()
        });
        self.join_stderr();
        let mut status = status.map_or_else(|| "ended".to_string(), describe_exit);
        if let Some(limit) = self.memory_limit_bytes {
            status.push_str(&format!(" (its memory limit: {} MiB)", limit >> 20));
        }
        self.ended = Some(status.clone());
        let stderr = self.tail.lock().map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n")).unwrap_or_default();
        HostError::Crashed { plugin: self.label.clone(), method, status, stderr }
    }

    /// Kills the process group and reaps the child.
    fn kill(&mut self) {
        // SAFETY: kill(2) with the child's process group id (its pid, from `process_group(0)`).
        unsafe { libc::kill(-(self.process.id() as i32), libc::SIGKILL) };
        let _ = self.process.kill();
        let _ = self.process.wait();
    }

    fn join_stderr(&mut self) {
        // The thread ends at the stderr's end, which may be held open by a grandchild: wait a
        // little, never forever.
        let until = Instant::now() + Duration::from_millis(500);
        while let Some(t) = &self.stderr_thread {
            if t.is_finished() {
                if let Some(t) = self.stderr_thread.take() {
                    let _ = t.join();
                }
                break;
            }
            if Instant::now() > until {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

impl Drop for Child {
    fn drop(&mut self) {
        if self.ended.is_none() {
            let bye = br#"{"type":"shutdown"}"#;
            let deadline = Instant::now().checked_add(Duration::from_millis(200));
            if let Some(fd) = self.stdin.as_ref().map(AsRawFd::as_raw_fd) {
                let mut frame = frame_prefix(bye.len(), 0).to_vec();
                frame.extend_from_slice(bye);
                let _ = write_all(fd, &frame, deadline);
            }
            // End of input is a shutdown too, for a plugin that missed the message.
            self.stdin = None;
            if wait_for(&mut self.process, SHUTDOWN_GRACE).is_none() {
                tracing::warn!(plugin = %self.label, "the plugin process did not exit after shutdown; killed");
            }
        }
        // Also ends anything the plugin started in its group.
        self.kill();
    }
}

/// Waits up to `grace` for the child to exit.
fn wait_for(process: &mut std::process::Child, grace: Duration) -> Option<ExitStatus> {
    let until = Instant::now() + grace;
    loop {
        match process.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(2)),
            _ => return None,
        }
    }
}

/// `exited with status 1` or `was killed by signal 11 (SIGSEGV)`.
fn describe_exit(status: ExitStatus) -> String {
    if let Some(code) = status.code() {
        return format!("exited with status {code}");
    }
    match status.signal() {
        Some(sig) => format!("was killed by signal {sig} ({})", signal_name(sig)),
        None => format!("ended ({status})"),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGKILL => "SIGKILL",
        libc::SIGBUS => "SIGBUS",
        libc::SIGILL => "SIGILL",
        libc::SIGFPE => "SIGFPE",
        libc::SIGTERM => "SIGTERM",
        libc::SIGPIPE => "SIGPIPE",
        _ => "signal",
    }
}

/// Forwards a plugin's log message to `tracing`.
fn log(plugin: &str, level: &str, message: &str) {
    match level {
        "error" => tracing::error!(target: "vlnbound::plugin", plugin = %plugin, "{message}"),
        "warn" => tracing::warn!(target: "vlnbound::plugin", plugin = %plugin, "{message}"),
        "info" => tracing::info!(target: "vlnbound::plugin", plugin = %plugin, "{message}"),
        "debug" => tracing::debug!(target: "vlnbound::plugin", plugin = %plugin, "{message}"),
        _ => tracing::trace!(target: "vlnbound::plugin", plugin = %plugin, "{message}"),
    }
}

fn spawn_stderr_reader(
    stderr: std::process::ChildStderr,
    plugin: String,
    tail: Arc<Mutex<VecDeque<String>>>,
) -> Option<JoinHandle<()>> {
    use std::io::BufRead;
    std::thread::Builder::new()
        .name(format!("stderr {plugin}"))
        .spawn(move || {
            let mut lines = std::io::BufReader::new(stderr);
            let mut line = Vec::new();
            loop {
                line.clear();
                match lines.read_until(b'\n', &mut line) {
                    Ok(0) | Err(_) => break,
                    Ok(_) => {}
                }
                let text = String::from_utf8_lossy(&line);
                let text = text.trim_end();
                tracing::info!(target: "vlnbound::plugin", plugin = %plugin, "{text}");
                let kept: String = text.chars().take(TAIL_LINE_CHARS).collect();
                if let Ok(mut t) = tail.lock() {
                    if t.len() == TAIL_LINES {
                        t.pop_front();
                    }
                    t.push_back(kept);
                }
            }
        })
        .ok()
}
