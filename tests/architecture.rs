//! Architecture tests (after rust-analyzer's tidy): the invariants of ARCHITECTURE.md that a
//! reviewer would otherwise have to check by eye, checked on every test run from the manifests
//! and sources of the workspace.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The workspace root (this crate's manifest directory).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read_toml(path: &Path) -> toml::Table {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.parse::<toml::Table>().unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// One workspace member: its directory, package name and manifest.
struct Member {
    dir: PathBuf,
    name: String,
    manifest: toml::Table,
}

fn members() -> Vec<Member> {
    let root_manifest = read_toml(&root().join("Cargo.toml"));
    let mut dirs = vec![String::new()];
    dirs.extend(
        root_manifest["workspace"]["members"]
            .as_array()
            .expect("workspace.members")
            .iter()
            .map(|m| m.as_str().expect("member path").to_string()),
    );
    dirs.into_iter()
        .map(|d| {
            let dir = root().join(&d);
            let manifest = read_toml(&dir.join("Cargo.toml"));
            let name = manifest["package"]["name"].as_str().expect("package.name").to_string();
            Member { dir, name, manifest }
        })
        .collect()
}

fn deps(m: &Member, table: &str) -> BTreeSet<String> {
    m.manifest.get(table).and_then(|t| t.as_table()).map(|t| t.keys().cloned().collect()).unwrap_or_default()
}

/// Every `.rs` file under `dir` (recursively), skipping `target`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else { return out };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                out.extend(rust_files(&p));
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The text of every source file of a member in the given sub-directories (other members
/// nested inside it, like `plugins/fixtures/*` under nothing, are not special: members are
/// never nested here).
fn sources(m: &Member, subdirs: &[&str]) -> String {
    let mut text = String::new();
    for sub in subdirs {
        for f in rust_files(&m.dir.join(sub)) {
            text.push_str(&std::fs::read_to_string(&f).unwrap_or_default());
            text.push('\n');
        }
    }
    text
}

fn is_internal(dep: &str) -> bool {
    dep.starts_with("vlnbound")
}

#[test]
fn plugins_depend_on_the_sdk_only() {
    for m in members() {
        let rel = m.dir.strip_prefix(root()).unwrap_or(&m.dir).to_string_lossy().into_owned();
        let is_plugin = (rel.starts_with("plugins/") && rel != "plugins/sdk" && rel != "plugins/host")
            || rel.starts_with("examples/");
        if !is_plugin {
            continue;
        }
        let internal: Vec<String> =
            deps(&m, "dependencies").into_iter().filter(|d| is_internal(d) && d != "vlnbound-plugin-sdk").collect();
        assert!(internal.is_empty(), "{rel} ({}) depends on {internal:?}: plugins depend on the SDK only", m.name);
    }
}

#[test]
fn core_does_no_io() {
    let core = members().into_iter().find(|m| m.name == "vlnbound-core").expect("core is a member");
    let allowed: BTreeSet<String> = ["nalgebra", "serde", "thiserror"].iter().map(|s| s.to_string()).collect();
    let extra: Vec<String> = deps(&core, "dependencies").difference(&allowed).cloned().collect();
    assert!(extra.is_empty(), "core declares {extra:?}; core has no I/O and few dependencies (see ARCHITECTURE.md)");
    for f in rust_files(&core.dir.join("src")) {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for needle in ["std::fs", "std::net", "std::process", "std::env", "File::"] {
            assert!(!text.contains(needle), "{} uses `{needle}`: core does no I/O", f.display());
        }
    }
}

/// A dependency counts as used when its crate name appears as a path (`name::`), in a `use`
/// (`use name;`) or in a re-export (`pub use name as alias;`).
fn mentions(text: &str, dep: &str) -> bool {
    let ident = dep.replace('-', "_");
    text.match_indices(&ident).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = &text[i + ident.len()..];
        !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
            && (after.starts_with("::") || after.starts_with(';') || after.starts_with(" as "))
    })
}

#[test]
fn no_crate_declares_a_dependency_it_does_not_use() {
    let mut unused = Vec::new();
    for m in members() {
        let lib = sources(&m, &["src"]);
        let all = sources(&m, &["src", "tests", "benches", "examples"]);
        for d in deps(&m, "dependencies") {
            if !mentions(&lib, &d) {
                unused.push(format!("{}: [dependencies] {d}", m.name));
            }
        }
        for d in deps(&m, "dev-dependencies") {
            if !mentions(&all, &d) {
                unused.push(format!("{}: [dev-dependencies] {d}", m.name));
            }
        }
    }
    assert!(unused.is_empty(), "declared but never used:\n{}", unused.join("\n"));
}

#[test]
fn every_library_denies_missing_docs() {
    for m in members() {
        let lib = m.dir.join("src/lib.rs");
        let Ok(text) = std::fs::read_to_string(&lib) else { continue };
        assert!(
            text.contains("#![deny(missing_docs)]"),
            "{}: every public item is documented, so lib.rs says #![deny(missing_docs)]",
            lib.display()
        );
    }
}

#[test]
fn every_member_is_described() {
    for m in members() {
        let described =
            m.manifest["package"].get("description").and_then(|d| d.as_str()).is_some_and(|d| !d.is_empty());
        assert!(described, "{}: package.description is missing (the crate map in ARCHITECTURE.md lists it)", m.name);
    }
}

#[test]
fn architecture_md_maps_every_member() {
    let map = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    for m in members() {
        let rel = m.dir.strip_prefix(root()).unwrap_or(&m.dir).to_string_lossy().into_owned();
        let needle = if rel.is_empty() { "`src/`".to_string() } else { format!("`{rel}/`") };
        let fixture = rel.starts_with("plugins/fixtures/");
        assert!(
            map.contains(&needle) || (fixture && map.contains("`plugins/fixtures/`")),
            "ARCHITECTURE.md's crate map has no row for {} ({needle})",
            m.name
        );
    }
}
