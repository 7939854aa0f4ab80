//! A bad library is refused with an error naming it; the host never crashes.

mod support;

use vlnbound_plugin_host::{HostError, InstanceOptions, PluginLibrary, PluginPlanner, SearchPath};
use vlnbound_plugin_sdk::PluginKind;

#[test]
fn a_file_that_is_not_a_shared_library_is_refused() {
    let dir = support::temp_dir("not-a-library");
    let path = dir.join(format!("{}fake_plugin{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    std::fs::write(&path, "this is not an ELF file\n").unwrap();
    let e = PluginLibrary::load(&path).unwrap_err();
    assert!(matches!(e, HostError::Open { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("`fake_plugin`") && msg.contains(&path.display().to_string()), "{msg}");
}

#[test]
fn a_file_name_that_is_not_a_library_name_is_refused() {
    let e = PluginLibrary::load(std::path::Path::new("/tmp/plugin.txt")).unwrap_err();
    assert!(matches!(e, HostError::BadFileName { .. }), "{e}");
}

#[test]
fn a_library_without_the_vtable_symbol_is_refused() {
    let path = support::raw_abi_as("missing-symbol", "missing_vtable");
    let e = PluginLibrary::load(&path).unwrap_err();
    match &e {
        HostError::MissingSymbol { library, symbol, .. } => {
            assert_eq!(library, "missing_vtable");
            assert_eq!(symbol, "vlnbound_plugin_vtable_missing_vtable");
        }
        other => panic!("expected MissingSymbol, got {other}"),
    }
}

#[test]
fn a_renamed_library_misses_its_abi_symbol() {
    let path = support::raw_abi_as("renamed", "renamed_plugin");
    let e = PluginLibrary::load(&path).unwrap_err();
    assert!(e.to_string().contains("vlnbound_abi_version_renamed_plugin"), "{e}");
    assert!(e.to_string().contains("keep the file name"), "{e}");
}

#[test]
fn a_library_of_another_abi_version_is_refused_before_anything_else() {
    let path = support::raw_abi_as("wrong-abi", "wrong_abi");
    match PluginLibrary::load(&path).unwrap_err() {
        HostError::AbiMismatch { library, found, expected, .. } => {
            assert_eq!((library.as_str(), found, expected), ("wrong_abi", 999, vlnbound_plugin_sdk::abi::ABI_VERSION));
        }
        other => panic!("expected AbiMismatch, got {other}"),
    }
}

#[test]
fn a_descriptor_that_is_not_json_is_refused() {
    let path = support::raw_abi_as("bad-descriptor", "bad_descriptor");
    let e = PluginLibrary::load(&path).unwrap_err();
    assert!(matches!(e, HostError::BadDescriptor { .. }), "{e}");
    assert!(e.to_string().contains("`bad_descriptor`") && e.to_string().contains("not a valid descriptor"), "{e}");
}

#[test]
fn a_plugin_of_another_kind_is_refused_by_the_wrapper() {
    let lib = PluginLibrary::load(&support::cdylib("vlnbound_nearest_k")).unwrap();
    assert_eq!(lib.kind(), PluginKind::Perception);
    let e = PluginPlanner::new(&lib, &serde_json::Value::Null, &InstanceOptions::default()).err().unwrap();
    assert_eq!(e.to_string(), "plugin `nearest-k` is a perception plugin, not a planner plugin");
}

#[test]
fn discovery_reports_every_library_and_find_skips_the_broken_ones() {
    let dir = support::temp_dir("discovery");
    std::fs::copy(support::raw_abi_as("discovery-src", "wrong_abi"), dir.join("libwrong_abi.so")).unwrap();
    std::fs::copy(support::cdylib("vlnbound_nearest_k"), dir.join("libvlnbound_nearest_k.so")).unwrap();
    std::fs::write(dir.join("README.md"), "not a library").unwrap();
    let search = SearchPath::from_dirs([dir.join("missing-dir"), dir.clone()]);
    let found = search.discover().unwrap();
    let names: Vec<_> = found.iter().map(|f| f.path.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["libvlnbound_nearest_k.so", "libwrong_abi.so"]);
    assert!(found[0].library.is_ok() && found[1].library.is_err());
    assert_eq!(search.find("nearest-k").unwrap().path(), dir.join("libvlnbound_nearest_k.so"));
    let e = search.find("no-such-plugin").unwrap_err();
    assert!(
        e.to_string().contains("plugin `no-such-plugin` not found")
            && e.to_string().contains(&dir.display().to_string()),
        "{e}"
    );
}
