//! Loading one plugin library: ABI version first, then the vtable, then the descriptor.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use libloading::Library;
use vlnbound_plugin_sdk::abi::{self, ABI_VERSION, FfiBuffer, PluginVTable, status};
use vlnbound_plugin_sdk::{Control, Hello, Manifest, ParamType, PluginDescriptor, PluginKind};

use std::time::Duration;

use vlnbound_plugin_sdk::process::PROTOCOL_VERSION;

use crate::process::{CommandSpec, Isolation, Launch};
use crate::{HostError, InstanceOptions};

/// A plugin: a loaded library, or a command speaking the process protocol
/// (`plugins/PROTOCOL.md`). Cheap to clone; a library stays mapped while any clone, or any
/// instance created from it, lives (instances hold a clone). A clone may carry its own
/// isolation ([`PluginLibrary::isolated`]).
#[derive(Clone)]
pub struct PluginLibrary {
    inner: Arc<Inner>,
    isolation: Isolation,
    memory_limit_bytes: Option<u64>,
}

struct Inner {
    path: PathBuf,
    library_name: String,
    descriptor: PluginDescriptor,
    source: Source,
}

enum Source {
    Library {
        vtable: PluginVTable,
        // Dropped last: unmapping the code while a vtable pointer is in use would be fatal.
        _library: Library,
    },
    Command(CommandSpec),
}

/// The library name cargo encodes in a plugin's file name: `lib<name>.so` (`<name>.dll` on
/// Windows), dashes already turned into underscores.
pub fn library_name(path: &Path) -> Option<&str> {
    let file = path.file_name()?.to_str()?;
    let stem = file.strip_prefix(std::env::consts::DLL_PREFIX)?.strip_suffix(std::env::consts::DLL_SUFFIX)?;
    let valid = !stem.is_empty() && stem.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    valid.then_some(stem)
}

impl PluginLibrary {
    /// Loads the library at `path` and reads its descriptor.
    ///
    /// Loading runs the library's initialisers, as any `dlopen` does; everything after that is
    /// checked: the ABI version is read before any other symbol, and a version mismatch stops
    /// there.
    pub fn load(path: &Path) -> Result<Self, HostError> {
        let expected = format!("{}<crate>{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
        let name = library_name(path).ok_or_else(|| HostError::BadFileName { expected, path: path.to_path_buf() })?;
        let library_name = name.to_string();
        let err_path = || path.to_path_buf();
        // SAFETY: loading a library runs its initialisers; plugins are trusted code, and the
        // rest of the ABI is checked before use.
        let library = unsafe { Library::new(path) }.map_err(|e| HostError::Open {
            library: library_name.clone(),
            reason: e.to_string(),
            path: err_path(),
        })?;

        let missing =
            |symbol: String| HostError::MissingSymbol { library: library_name.clone(), symbol, path: err_path() };
        let abi_symbol = abi::abi_symbol(name);
        // SAFETY: the symbol's type is fixed by every ABI version: `extern "C" fn() -> u32`.
        let found = unsafe {
            let f = library
                .get::<extern "C" fn() -> u32>(abi_symbol.as_bytes())
                .map_err(|_| missing(abi_symbol.clone()))?;
            f()
        };
        if found != ABI_VERSION {
            return Err(HostError::AbiMismatch {
                library: library_name,
                found,
                expected: ABI_VERSION,
                path: err_path(),
            });
        }
        let vtable_symbol = abi::vtable_symbol(name);
        // SAFETY: this ABI version fixes the vtable symbol's type; the table is 'static in the
        // library and is copied out while the library is mapped.
        let vtable = unsafe {
            let f = library
                .get::<extern "C" fn() -> *const PluginVTable>(vtable_symbol.as_bytes())
                .map_err(|_| missing(vtable_symbol.clone()))?;
            let table = f();
            if table.is_null() {
                return Err(bad(&library_name, path, "the vtable symbol returned a null pointer"));
            }
            *table
        };
        if vtable.abi_version != ABI_VERSION {
            let detail =
                format!("vtable ABI version {} differs from the exported version {ABI_VERSION}", vtable.abi_version);
            return Err(bad(&library_name, path, detail));
        }
        let descriptor = describe(&vtable, &library_name, path)?;
        let source = Source::Library { vtable, _library: library };
        let inner = Arc::new(Inner { path: path.to_path_buf(), library_name, descriptor, source });
        Ok(Self { inner, isolation: Isolation::InProcess, memory_limit_bytes: None })
    }

    /// A command plugin: starts it once to read its kind and manifest (within `timeout`), and
    /// checks the manifest as a library's. `expected_name`: the name its file promises.
    pub fn from_command(spec: CommandSpec, expected_name: Option<&str>, timeout: Duration) -> Result<Self, HostError> {
        let (d, sdk) = crate::process::describe(&spec, timeout)?;
        let bad = |detail: String| HostError::BadDescriptor {
            library: spec.command_line(),
            detail,
            path: spec.declared_in.clone(),
        };
        check_manifest(&d.manifest).map_err(bad)?;
        if let Some(name) = expected_name.filter(|n| *n != d.manifest.name) {
            return Err(bad(format!("the file is named for plugin `{name}`, the manifest says `{}`", d.manifest.name)));
        }
        let hello =
            Hello { abi_version: 0, version: sdk, features: vec![format!("process-protocol-{PROTOCOL_VERSION}")] };
        let descriptor = PluginDescriptor { hello, kind: d.kind, manifest: d.manifest };
        let inner = Arc::new(Inner {
            path: spec.declared_in.clone(),
            library_name: descriptor.manifest.name.clone(),
            descriptor,
            source: Source::Command(spec),
        });
        Ok(Self { inner, isolation: Isolation::Process, memory_limit_bytes: None })
    }

    /// This plugin with its instances run in `isolation` (a command always runs in its own
    /// process) and, in a process, an address-space limit of `memory_limit_bytes`.
    pub fn isolated(&self, isolation: Isolation, memory_limit_bytes: Option<u64>) -> Self {
        let isolation = if self.command().is_some() { Isolation::Process } else { isolation };
        Self { inner: Arc::clone(&self.inner), isolation, memory_limit_bytes }
    }

    /// Where instances run.
    pub fn isolation(&self) -> Isolation {
        self.isolation
    }

    /// The address-space limit of its processes, if any.
    pub fn memory_limit_bytes(&self) -> Option<u64> {
        self.memory_limit_bytes
    }

    /// The command, for a command plugin.
    pub fn command(&self) -> Option<&CommandSpec> {
        match &self.inner.source {
            Source::Command(c) => Some(c),
            Source::Library { .. } => None,
        }
    }

    /// Whether instances are created in this process.
    pub(crate) fn runs_in_process(&self) -> bool {
        self.isolation == Isolation::InProcess && self.command().is_none()
    }

    /// How to start a process of this plugin.
    pub(crate) fn launch(&self, options: &InstanceOptions) -> Result<Launch, HostError> {
        Ok(match &self.inner.source {
            Source::Command(spec) => Launch::command(spec, self.memory_limit_bytes),
            Source::Library { .. } => {
                Launch::worker(&crate::process::worker_command(options)?, &self.inner.path, self.memory_limit_bytes)
            }
        })
    }

    /// `library`, `library, isolated in a process` or `command (process protocol)`.
    pub fn transport(&self) -> &'static str {
        match (&self.inner.source, self.isolation) {
            (Source::Command(_), _) => "command (process protocol)",
            (Source::Library { .. }, Isolation::Process) => "library, isolated in a process",
            (Source::Library { .. }, Isolation::InProcess) => "library",
        }
    }

    /// The plugin's name (from its manifest).
    pub fn name(&self) -> &str {
        &self.inner.descriptor.manifest.name
    }

    /// The plugin's kind.
    pub fn kind(&self) -> PluginKind {
        self.inner.descriptor.kind
    }

    /// The plugin's manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.inner.descriptor.manifest
    }

    /// The plugin's control variable: which parameter sets which quantity (from the manifest).
    pub fn control(&self) -> Option<&Control> {
        self.inner.descriptor.manifest.control.as_ref()
    }

    /// What the plugin reads (a perception plugin: ideal objects, frames or both).
    pub fn inputs(&self) -> vlnbound_plugin_sdk::Inputs {
        self.inner.descriptor.manifest.inputs
    }

    /// The plugin's side of the handshake (ABI and SDK versions, features); for a command, ABI
    /// version 0, the SDK named in its hello, and the process protocol's version as a feature.
    pub fn hello(&self) -> &Hello {
        &self.inner.descriptor.hello
    }

    /// The library file, or the file that declared a command.
    pub fn path(&self) -> &Path {
        &self.inner.path
    }

    /// The library name derived from the file name (the crate name).
    pub fn library_name(&self) -> &str {
        &self.inner.library_name
    }

    /// The entry points of a library (valid while `self` lives); `None` for a command.
    pub(crate) fn vtable(&self) -> Option<&PluginVTable> {
        match &self.inner.source {
            Source::Library { vtable, .. } => Some(vtable),
            Source::Command(_) => None,
        }
    }

    /// Fails unless the plugin is of `kind`.
    pub fn require_kind(&self, kind: PluginKind) -> Result<(), HostError> {
        if self.kind() == kind {
            return Ok(());
        }
        Err(HostError::WrongKind {
            plugin: self.name().into(),
            found: self.kind().to_string(),
            expected: kind.to_string(),
        })
    }
}

impl std::fmt::Debug for PluginLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginLibrary")
            .field("name", &self.name())
            .field("kind", &self.kind())
            .field("path", &self.path())
            .finish()
    }
}

fn bad(library: &str, path: &Path, detail: impl Into<String>) -> HostError {
    HostError::BadDescriptor { library: library.into(), detail: detail.into(), path: path.to_path_buf() }
}

/// Calls `describe`, decodes the JSON descriptor and checks it.
fn describe(vtable: &PluginVTable, library: &str, path: &Path) -> Result<PluginDescriptor, HostError> {
    let mut out = FfiBuffer::empty();
    // SAFETY: `describe` writes an owned buffer into `out`, which is freed by the same library.
    let (code, parsed) = unsafe {
        let code = (vtable.describe)(&mut out);
        let bytes = out.as_slice();
        let parsed = if code == status::OK {
            serde_json::from_slice::<PluginDescriptor>(bytes).map_err(|e| format!("not a valid descriptor: {e}"))
        } else {
            Err(String::from_utf8_lossy(bytes).into_owned())
        };
        (vtable.free_buffer)(out);
        (code, parsed)
    };
    let descriptor = parsed.map_err(|detail| bad(library, path, format!("describe (status {code}): {detail}")))?;
    if descriptor.hello.abi_version != ABI_VERSION {
        let detail =
            format!("hello says ABI version {}, the library exports {ABI_VERSION}", descriptor.hello.abi_version);
        return Err(bad(library, path, detail));
    }
    check_manifest(&descriptor.manifest).map_err(|detail| bad(library, path, detail))?;
    Ok(descriptor)
}

/// The sanity rules every manifest must follow (also a conformance check).
pub fn check_manifest(m: &Manifest) -> Result<(), String> {
    let name_ok = !m.name.is_empty()
        && m.name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_' || c == '.');
    if !name_ok {
        return Err(format!(
            "plugin name `{}` must be non-empty lowercase ASCII letters, digits, `-`, `_` or `.`",
            m.name
        ));
    }
    let prefix = format!("plugin `{}`: manifest", m.name);
    if m.version.trim().is_empty() {
        return Err(format!("{prefix}: empty version"));
    }
    let mut seen = std::collections::BTreeSet::new();
    for p in &m.params {
        if p.name.is_empty() || !seen.insert(p.name.as_str()) {
            return Err(format!("{prefix}: parameter name `{}` is empty or repeated", p.name));
        }
        if let Some(d) = p.default.as_ref().filter(|d| !p.ty.admits(d)) {
            return Err(format!("{prefix}: default `{d}` of parameter `{}` is not of type {:?}", p.name, p.ty));
        }
    }
    if let Some(c) = &m.control {
        // The harness reads the control's value as a number from this parameter.
        let numeric =
            m.params.iter().any(|p| p.name == c.param && matches!(p.ty, ParamType::Float | ParamType::Integer));
        if !numeric {
            return Err(format!("{prefix}: control `{}` is not a numeric parameter of the manifest", c.param));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use vlnbound_plugin_sdk::{ParamSpec, Quantity};

    use super::*;

    #[test]
    fn a_control_must_name_a_numeric_parameter() {
        let spec = |name: &str, ty| ParamSpec { name: name.into(), ty, default: None, doc: String::new() };
        let mut m = Manifest::new("p", "1", "d");
        m.params = vec![spec("keep_fraction", ParamType::Float), spec("order", ParamType::String)];
        assert_eq!(check_manifest(&m.clone().control("keep_fraction", Quantity::Retention)), Ok(()));
        for bad in ["order", "missing"] {
            let e = check_manifest(&m.clone().control(bad, Quantity::Iou)).unwrap_err();
            assert!(e.contains(&format!("control `{bad}`")), "{e}");
        }
    }
}
