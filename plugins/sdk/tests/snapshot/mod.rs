#![allow(dead_code)]
//! A tiny snapshot helper for the wire tests: compares an encoding with the committed file
//! `tests/snapshots/<name>.snap`, which records the bytes and the ABI version they were taken
//! at, and ties any change of the bytes to a bump of [`ABI_VERSION`].
//!
//! - Bytes and version equal to the file: pass.
//! - Bytes changed, version unchanged: fail, asking for a bump, also when renewing (a renewed
//!   snapshot without a bump would let a host and a plugin of one ABI version disagree).
//! - Version bumped: fail until the snapshot is renewed with [`UPDATE_ENV`]` = 1`, which then
//!   writes the new bytes and version.

pub mod values;

use std::path::PathBuf;

use vlnbound_plugin_sdk::abi::ABI_VERSION;

/// Set to `1` to write missing snapshots and renew those taken at an older ABI version.
pub const UPDATE_ENV: &str = "VLNBOUND_UPDATE_SNAPSHOTS";

const RENEW: &str = "VLNBOUND_UPDATE_SNAPSHOTS=1 cargo test -p vlnbound-plugin-sdk";

/// How the body of a snapshot is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// postcard bytes, as lowercase hex, 64 digits a line.
    PostcardHex,
    /// JSON text exactly as encoded.
    Json,
    /// Plain text (ABI constants).
    Text,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Encoding::PostcardHex => "postcard-hex",
            Encoding::Json => "json",
            Encoding::Text => "text",
        }
    }
}

/// Hex of `bytes`, 32 bytes a line.
pub fn hex(bytes: &[u8]) -> String {
    let digits: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    digits.chunks(32).map(|c| c.concat()).collect::<Vec<_>>().join("\n")
}

/// A parsed snapshot file.
struct Snapshot {
    abi_version: u32,
    encoding: String,
    body: String,
}

fn parse(text: &str) -> Option<Snapshot> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let abi_version = lines.next()?.strip_prefix("abi_version: ")?.parse().ok()?;
    let encoding = lines.next()?.strip_prefix("encoding: ")?.to_string();
    let body = lines.collect::<Vec<_>>().join("\n");
    Some(Snapshot { abi_version, encoding, body })
}

fn render(name: &str, encoding: Encoding, body: &str) -> String {
    format!(
        "# Wire snapshot `{name}`: the encoding of a fixed value (plugins/sdk/tests/wire_snapshots.rs).\n\
         # Taken at the ABI version below; renewed only after a bump: {RENEW}\n\
         abi_version: {ABI_VERSION}\nencoding: {}\n{body}\n",
        encoding.name()
    )
}

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("snapshots").join(format!("{name}.snap"))
}

/// Compares `body` (the encoding of a fixed value) with snapshot `name`; panics with what to do
/// when they differ (see the module docs).
pub fn assert_snapshot(name: &str, encoding: Encoding, body: &str) {
    let update = std::env::var(UPDATE_ENV).is_ok_and(|v| v == "1");
    let file = path(name);
    let old = match std::fs::read_to_string(&file) {
        Ok(text) => Some(parse(&text).unwrap_or_else(|| panic!("snapshot {} is malformed", file.display()))),
        Err(_) => None,
    };
    match decide(name, old.as_ref(), encoding, body, ABI_VERSION, update) {
        Ok(Action::Keep) => {}
        Ok(Action::Write) => {
            let written = std::fs::create_dir_all(file.parent().unwrap_or(&file))
                .and_then(|_| std::fs::write(&file, render(name, encoding, body)));
            if let Err(e) = written {
                panic!("cannot write snapshot {}: {e}", file.display());
            }
        }
        Err(why) => panic!("{why}\n(snapshot file: {})", file.display()),
    }
}

/// What to do with a snapshot file.
#[derive(Debug, PartialEq, Eq)]
pub enum Action {
    /// It matches.
    Keep,
    /// Write it (missing, or renewed after a bump, in update mode).
    Write,
}

/// The rules of the module docs, for snapshot `old` (if any) against `body` encoded at ABI
/// version `abi_version`; `Err` says what the developer must do.
fn decide(
    name: &str,
    old: Option<&Snapshot>,
    encoding: Encoding,
    body: &str,
    abi_version: u32,
    update: bool,
) -> Result<Action, String> {
    let Some(old) = old else {
        return if update { Ok(Action::Write) } else { Err(format!("no snapshot `{name}`: create it with {RENEW}")) };
    };
    let same = old.encoding == encoding.name() && old.body == body;
    if old.abi_version == abi_version {
        return if same {
            Ok(Action::Keep)
        } else {
            Err(format!(
                "the encoding of `{name}` changed but ABI_VERSION is still {abi_version}: bump \
                 vlnbound_plugin_sdk::abi::ABI_VERSION (and its history note), then renew the snapshot with \
                 {RENEW}\n--- snapshot\n{}\n+++ now\n{body}",
                old.body
            ))
        };
    }
    if old.abi_version > abi_version {
        return Err(format!(
            "snapshot `{name}` was taken at ABI version {}, newer than this SDK's {abi_version}",
            old.abi_version
        ));
    }
    if update {
        return Ok(Action::Write);
    }
    let what = if same { "same bytes" } else { "the encoding changed" };
    Err(format!(
        "ABI_VERSION is {abi_version} but snapshot `{name}` was taken at {} ({what}): renew it with {RENEW}",
        old.abi_version
    ))
}

#[test]
fn a_changed_encoding_needs_a_version_bump_even_when_renewing() {
    let old = Snapshot { abi_version: 7, encoding: "text".into(), body: "a".into() };
    let text = Encoding::Text;
    assert_eq!(decide("n", Some(&old), text, "a", 7, false), Ok(Action::Keep));
    for update in [false, true] {
        let e = decide("n", Some(&old), text, "b", 7, update).unwrap_err();
        assert!(e.contains("bump") && e.contains("ABI_VERSION is still 7"), "{e}");
    }
    // Bumped: fails until renewed, then the renewal writes.
    assert!(decide("n", Some(&old), text, "b", 8, false).unwrap_err().contains("renew"));
    assert!(decide("n", Some(&old), text, "a", 8, false).unwrap_err().contains("same bytes"));
    assert_eq!(decide("n", Some(&old), text, "b", 8, true), Ok(Action::Write));
    assert!(decide("n", Some(&old), text, "a", 6, true).is_err());
    // Missing: written only in update mode.
    assert!(decide("n", None, text, "a", 7, false).unwrap_err().contains("create"));
    assert_eq!(decide("n", None, text, "a", 7, true), Ok(Action::Write));
    let rendered = render("n", text, "x\ny");
    let back = parse(&rendered).unwrap();
    assert_eq!((back.abi_version, back.encoding.as_str(), back.body.as_str()), (ABI_VERSION, "text", "x\ny"));
}
