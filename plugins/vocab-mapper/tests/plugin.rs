//! The plugin loaded dynamically by the host: the same answers across the C ABI.

use serde_json::json;
use vlnbound_plugin_host::{InstanceOptions, PluginKind, PluginLibrary, PluginVocabulary};
use vlnbound_plugin_sdk::core::VocabularyMapper;
use vlnbound_vocab_mapper::{Params, VocabMapper};

/// `target/<profile>/deps/libvlnbound_vocab_mapper.so`: `cargo test` builds the cdylib next to
/// the test binary.
fn library() -> PluginLibrary {
    let exe = std::env::current_exe().unwrap();
    let file = format!("{}vlnbound_vocab_mapper{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    let path = exe.parent().unwrap().join(file);
    PluginLibrary::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn maps_across_the_abi_as_in_process() {
    let lib = library();
    assert_eq!(lib.manifest().name, "vocab-mapper");
    assert_eq!(lib.kind(), PluginKind::Vocabulary);
    let remote = PluginVocabulary::new(&lib, &json!({"unknown": "pass"}), &InstanceOptions::default()).unwrap();
    let local = VocabMapper::new(Params { unknown: vlnbound_vocab_mapper::Unknown::Pass, core_k: None }).unwrap();
    for (vocabulary, label) in [
        ("instruction", "couch"),
        ("instruction", "wall"),
        ("scannet20", "showercurtrain"),
        ("scannet200", "mini fridge"),
        ("matterport-raw", "sofa#chair"),
        ("nav", "stairs"),
        ("mpcat40", "void"),
        ("scannet200", "gizmo_3"),
    ] {
        assert_eq!(remote.try_map(vocabulary, label).unwrap(), local.map(vocabulary, label), "{vocabulary} `{label}`");
    }
    assert_eq!(remote.map("instruction", "fridge").as_deref(), Some("refrigerator"));
    assert_eq!(remote.failures(), 0);
}

#[test]
fn bad_parameters_fail_creation_naming_the_key() {
    let lib = library();
    let e = PluginVocabulary::new(&lib, &json!({"unknown": "maybe"}), &InstanceOptions::default())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("vocab-mapper") && e.contains("unknown") && e.contains("maybe"), "{e}");
}
