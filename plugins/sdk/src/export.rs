//! The export macros: one line turns a plain Rust module into a plugin library.
//!
//! Each macro emits the two symbols of the ABI (see [`crate::abi`]) with the crate name as
//! suffix, so a crate built as `["cdylib", "rlib"]` can also be linked into a program next to
//! other plugin crates. One plugin per crate: invoke one macro once.

/// Exports `T: Perception + PluginInfo` as the plugin of this crate.
#[macro_export]
macro_rules! export_perception {
    ($t:ty) => {
        $crate::__export_vtable!($crate::shim::PerceptionExport<$t>);
    };
}

/// Exports `T: Planner + PluginInfo` as the plugin of this crate.
#[macro_export]
macro_rules! export_planner {
    ($t:ty) => {
        $crate::__export_vtable!($crate::shim::PlannerExport<$t>);
    };
}

/// Exports `T: Navigator + PluginInfo` as the plugin of this crate.
#[macro_export]
macro_rules! export_navigator {
    ($t:ty) => {
        $crate::__export_vtable!($crate::shim::NavigatorExport<$t>);
    };
}

/// Exports `T: VocabularyMapper + PluginInfo` as the plugin of this crate.
#[macro_export]
macro_rules! export_vocabulary {
    ($t:ty) => {
        $crate::__export_vtable!($crate::shim::VocabularyExport<$t>);
    };
}

/// Emits the ABI-version and vtable symbols for an [`crate::shim::Export`] marker, suffixed
/// with this crate's name.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_vtable {
    ($e:ty) => {
        $crate::__export_vtable_as!($e, env!("CARGO_CRATE_NAME"));
    };
}

/// Emits the two symbols with an explicit suffix. Hidden: a library found under
/// `lib<suffix>.so` uses it, which only test fixtures need (one file, several personalities).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_vtable_as {
    ($e:ty, $suffix:expr) => {
        const _: () = {
            // The literal prefixes equal `abi::ABI_SYMBOL_PREFIX` and `abi::VTABLE_SYMBOL_PREFIX`
            // (concat! needs literals); the host tests load real libraries by those constants.
            #[unsafe(export_name = concat!("vlnbound_abi_version_", $suffix))]
            extern "C" fn __vlnbound_abi_version() -> u32 {
                $crate::abi::ABI_VERSION
            }

            #[unsafe(export_name = concat!("vlnbound_plugin_vtable_", $suffix))]
            extern "C" fn __vlnbound_plugin_vtable() -> *const $crate::abi::PluginVTable {
                static VTABLE: $crate::abi::PluginVTable = $crate::shim::vtable::<$e>();
                &VTABLE
            }
        };
    };
}
