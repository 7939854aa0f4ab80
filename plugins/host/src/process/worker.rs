//! The worker side of `isolation = "process"`: a child that loads one plugin library and serves
//! it over the process protocol with postcard calls, the C ABI's bytes passed through untouched.
//! `vlnbound plugin-worker LIBRARY` (and the host crate's `vlnbound-plugin-worker` program) run
//! [`serve`].

use std::fs::File;
use std::io::Write;
use std::os::fd::FromRawFd;
use std::path::Path;
use std::sync::Mutex;

use vlnbound_plugin_sdk::abi::{Method, level, status};
use vlnbound_plugin_sdk::core::ModuleError;
use vlnbound_plugin_sdk::process::{
    Encoding, ErrorStatus, HostMessage, PROTOCOL_VERSION, PluginMessage, ProcessDescriptor, read_frame, write_frame,
};
use vlnbound_plugin_sdk::wire;

use crate::instance::RawInstance;
use crate::{HostError, InstanceOptions, PluginLibrary};

/// The protocol stream (the original stdout); the log callback writes here too.
static OUT: Mutex<Option<File>> = Mutex::new(None);

/// Serves `library` on stdin/stdout until shutdown or end of input; returns the exit code.
pub fn serve(library: &Path) -> i32 {
    // The protocol keeps the real stdout; the library's own prints go to stderr.
    // SAFETY: dup/dup2 on the standard descriptors of this process.
    let proto = unsafe {
        let fd = libc::dup(1);
        if fd < 0 || libc::dup2(2, 1) < 0 {
            eprintln!("vlnbound plugin-worker: cannot set up the protocol stream");
            return 1;
        }
        File::from_raw_fd(fd)
    };
    *OUT.lock().unwrap_or_else(|p| p.into_inner()) = Some(proto);
    let mut input = std::io::stdin().lock();
    let mut server = Server { library: None, instance: None, path: library };
    loop {
        let (header, payload) = match read_frame(&mut input) {
            Ok(Some(frame)) => frame,
            Ok(None) => return 0,
            Err(e) => {
                eprintln!("vlnbound plugin-worker: reading the host's message: {e}");
                return 1;
            }
        };
        let message: HostMessage = match serde_json::from_slice(&header) {
            Ok(m) => m,
            Err(e) => {
                reply(&bad_request(format!("not a host message: {e}")), &[]);
                continue;
            }
        };
        if let HostMessage::Shutdown = message {
            reply(&PluginMessage::Ok { value: None }, &[]);
            return 0;
        }
        let (answer, bytes) = server.handle(message, &payload);
        if !reply(&answer, &bytes) {
            return 1;
        }
    }
}

struct Server<'a> {
    path: &'a Path,
    library: Option<PluginLibrary>,
    instance: Option<RawInstance>,
}

impl Server<'_> {
    fn library(&mut self) -> Result<&PluginLibrary, PluginMessage> {
        if self.library.is_none() {
            let lib = PluginLibrary::load(self.path).map_err(|e| bad_request(e.to_string()))?;
            self.library = Some(lib);
        }
        self.library.as_ref().ok_or_else(|| bad_request("no library".into()))
    }

    fn handle(&mut self, message: HostMessage, payload: &[u8]) -> (PluginMessage, Vec<u8>) {
        let none = Vec::new();
        match message {
            HostMessage::Hello { encodings, .. } => {
                if !encodings.contains(&Encoding::Postcard) {
                    return (bad_request("the worker speaks the postcard encoding only".into()), none);
                }
                let hello = PluginMessage::Hello {
                    protocol: PROTOCOL_VERSION,
                    encoding: Encoding::Postcard,
                    sdk: "vlnbound-worker".into(),
                    version: env!("CARGO_PKG_VERSION").into(),
                };
                (hello, none)
            }
            HostMessage::Describe => match self.library() {
                Ok(lib) => {
                    let d = ProcessDescriptor { kind: lib.kind(), manifest: lib.manifest().clone() };
                    (PluginMessage::Ok { value: serde_json::to_value(d).ok() }, none)
                }
                Err(e) => (e, none),
            },
            HostMessage::Create { params, .. } => {
                if self.instance.is_some() {
                    return (bad_request("create came twice: one process is one instance".into()), none);
                }
                let lib = match self.library() {
                    Ok(lib) => lib.clone(),
                    Err(e) => return (e, none),
                };
                // No deadline here: the host keeps it on the pipes.
                let options = InstanceOptions { call_timeout: std::time::Duration::MAX, ..InstanceOptions::default() };
                match RawInstance::create_with_log(&lib, &params, &options, worker_log) {
                    Ok(instance) => {
                        self.instance = Some(instance);
                        (PluginMessage::Ok { value: None }, none)
                    }
                    Err(e) => (error_of_host(e), none),
                }
            }
            HostMessage::Call { method, .. } => {
                let Some(instance) = self.instance.as_ref() else {
                    return (bad_request(format!("{method} before create")), none);
                };
                let Some(m) = Method::ALL.into_iter().find(|m| m.name() == method) else {
                    let message = Some(format!("unknown method `{method}`"));
                    return (PluginMessage::Error { status: ErrorStatus::BadMethod, error: None, message }, none);
                };
                let (code, bytes) = instance.call_bytes(m, payload);
                answer_of_status(code, bytes)
            }
            HostMessage::Shutdown => (PluginMessage::Ok { value: None }, none),
        }
    }
}

/// The answer of a C ABI status and its out-buffer bytes.
fn answer_of_status(code: i32, bytes: Vec<u8>) -> (PluginMessage, Vec<u8>) {
    let text = || Some(String::from_utf8_lossy(&bytes).into_owned());
    let error = |status, message| (PluginMessage::Error { status, error: None, message }, Vec::new());
    match code {
        status::OK => (PluginMessage::Ok { value: None }, bytes),
        status::MODULE_ERROR => match wire::decode::<ModuleError>(&bytes) {
            Ok(e) => (PluginMessage::Error { status: ErrorStatus::Module, error: Some(e), message: None }, Vec::new()),
            Err(d) => error(ErrorStatus::BadRequest, Some(format!("undecodable module error: {d}"))),
        },
        status::PANIC => error(ErrorStatus::Panic, text()),
        status::BAD_METHOD => error(ErrorStatus::BadMethod, text()),
        _ => error(ErrorStatus::BadRequest, text()),
    }
}

/// The answer of a failed creation in this process.
fn error_of_host(e: HostError) -> PluginMessage {
    match e {
        HostError::Module { error, .. } => {
            PluginMessage::Error { status: ErrorStatus::Module, error: Some(error), message: None }
        }
        HostError::Panicked { message, .. } => {
            PluginMessage::Error { status: ErrorStatus::Panic, error: None, message: Some(message) }
        }
        other => bad_request(other.to_string()),
    }
}

fn bad_request(message: String) -> PluginMessage {
    PluginMessage::Error { status: ErrorStatus::BadRequest, error: None, message: Some(message) }
}

/// Writes one answer; `false` if the host is gone.
fn reply(message: &PluginMessage, payload: &[u8]) -> bool {
    let Ok(header) = serde_json::to_vec(message) else { return false };
    let mut out = OUT.lock().unwrap_or_else(|p| p.into_inner());
    match out.as_mut() {
        Some(f) => write_frame(f, &header, payload).is_ok(),
        None => false,
    }
}

/// The log callback of the worker's instance: a `log` message to the host. Never unwinds.
extern "C" fn worker_log(lvl: u32, _plugin: *const u8, _plugin_len: usize, msg: *const u8, msg_len: usize) {
    let _ = std::panic::catch_unwind(|| {
        let text = if msg.is_null() {
            String::new()
        } else {
            // SAFETY: the SDK passes a UTF-8 string borrowed for the duration of this call.
            String::from_utf8_lossy(unsafe { std::slice::from_raw_parts(msg, msg_len) }).into_owned()
        };
        let level = match lvl {
            level::ERROR => "error",
            level::WARN => "warn",
            level::INFO => "info",
            level::DEBUG => "debug",
            _ => "trace",
        };
        let _ = reply(&PluginMessage::Log { level: level.into(), message: text }, &[]);
        let _ = std::io::stderr().flush();
    });
}
