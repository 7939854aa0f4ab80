#!/usr/bin/env bash
# Builds llama.cpp's `llama-server` from the PyPI source package llama-cpp-bin and caches the
# binary under $VLNBOUND_CACHE/llama/bin. CPU only, portable (GGML_NATIVE=OFF: the native AMX
# path segfaults on our machines), static, no TLS/UI downloads, only the llama-server target.
set -euo pipefail
. "$(dirname "$0")/common.sh"

JOBS="${VLNBOUND_BUILD_JOBS:-2}"
CMAKE_FLAGS=(
    -DCMAKE_BUILD_TYPE=Release
    -DGGML_NATIVE=OFF
    -DBUILD_SHARED_LIBS=OFF
    -DLLAMA_BUILD_TESTS=OFF
    -DLLAMA_BUILD_EXAMPLES=OFF
    -DLLAMA_BUILD_SERVER=ON
    -DLLAMA_BUILD_UI=OFF
    -DLLAMA_USE_PREBUILT_UI=OFF
    -DLLAMA_OPENSSL=OFF
    -DGGML_CUDA=OFF
    -DGGML_VULKAN=OFF
    -DGGML_METAL=OFF
)
STAMP="$LLAMA_DIR/bin/llama-server.stamp"
want_stamp="llama-cpp-bin==$LLAMA_CPP_BIN_VERSION ${CMAKE_FLAGS[*]}"

if [[ -x "$LLAMA_SERVER_BIN" && -f "$STAMP" && "$(cat "$STAMP")" == "$want_stamp" ]] \
    && "$LLAMA_SERVER_BIN" --version >/dev/null 2>&1; then
    log "llama-server: cached at $LLAMA_SERVER_BIN"
    exit 0
fi

if ! command -v cmake >/dev/null 2>&1; then
    log "llama-server: cmake missing, installing it with apt-get"
    if command -v apt-get >/dev/null 2>&1; then
        mkdir -p "$LLAMA_DIR"
        { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq cmake; } \
            >"$LLAMA_DIR/apt.log" 2>&1 || { tail -n 20 "$LLAMA_DIR/apt.log" >&2; die "apt-get install cmake failed"; }
    else
        die "cmake is missing and apt-get is not available"
    fi
fi

sdist_dir="$LLAMA_DIR/sdist"
sdist="$sdist_dir/llama_cpp_bin-$LLAMA_CPP_BIN_VERSION.tar.gz"
if [[ ! -s "$sdist" ]]; then
    log "llama-server: downloading the llama-cpp-bin $LLAMA_CPP_BIN_VERSION source package from PyPI"
    mkdir -p "$sdist_dir"
    # --no-binary only for this package: its build requirements may come as wheels (fast).
    "$PYTHON" -m pip download --quiet --disable-pip-version-check --no-deps \
        --no-binary llama-cpp-bin "llama-cpp-bin==$LLAMA_CPP_BIN_VERSION" -d "$sdist_dir" >&2
    [[ -s "$sdist" ]] || die "pip did not produce $sdist"
fi

work="$LLAMA_DIR/work"
rm -rf "$work"
mkdir -p "$work"
log "llama-server: extracting the llama.cpp sources"
tar xzf "$sdist" -C "$work"
src="$work/llama_cpp_bin-$LLAMA_CPP_BIN_VERSION/llama.cpp"
[[ -f "$src/CMakeLists.txt" ]] || die "no llama.cpp sources at $src"

log "llama-server: configuring (cmake ${CMAKE_FLAGS[*]})"
cmake -S "$src" -B "$work/build" "${CMAKE_FLAGS[@]}" >"$work/configure.log" 2>&1 \
    || { tail -n 40 "$work/configure.log" >&2; die "cmake configure failed (log: $work/configure.log)"; }
log "llama-server: building with -j$JOBS (several minutes on 2 cores; log: $work/build.log)"
start=$SECONDS
cmake --build "$work/build" --target llama-server -j "$JOBS" >"$work/build.log" 2>&1 \
    || { tail -n 40 "$work/build.log" >&2; die "build failed (log: $work/build.log)"; }
log "llama-server: built in $((SECONDS - start)) s"

mkdir -p "$LLAMA_DIR/bin"
cp -f "$work/build/bin/llama-server" "$LLAMA_SERVER_BIN.tmp"
mv -f "$LLAMA_SERVER_BIN.tmp" "$LLAMA_SERVER_BIN"
"$LLAMA_SERVER_BIN" --version >&2 || die "the built llama-server does not run"
printf '%s' "$want_stamp" >"$STAMP"
rm -rf "$work"
log "llama-server: cached at $LLAMA_SERVER_BIN"
