//! `vlnbound-plugin-worker [plugin-worker] LIBRARY`: serves one plugin library over the process
//! protocol (see `vlnbound_plugin_host::process::worker`). `vlnbound plugin-worker` is the same;
//! this program lets the host's tests and other embedders isolate libraries without the CLI.

fn main() {
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    let args: &[std::ffi::OsString] = match args.first() {
        Some(a) if a == vlnbound_plugin_host::process::WORKER_ARG => &args[1..],
        _ => &args,
    };
    let [library] = args else {
        eprintln!("usage: vlnbound-plugin-worker [plugin-worker] LIBRARY");
        std::process::exit(2);
    };
    std::process::exit(vlnbound_plugin_host::process::worker::serve(std::path::Path::new(library)));
}
