#!/usr/bin/env bash
# Serves the cached GGUF with the cached llama-server on loopback (see scripts/setup.sh).
#
# Usage: scripts/llm-server.sh start|stop|status
#
# `start` picks a free port, starts the server in the background, waits until /health answers
# and prints `export VLNBOUND_LLM_BASE_URL=http://127.0.0.1:PORT/v1` on stdout (so
# `eval "$(scripts/llm-server.sh start)"` works). State (pid, port, log) lives in
# $VLNBOUND_CACHE/llm-server/. `start` on a running server just prints its address.
# Knobs: VLNBOUND_LLM_THREADS (default 1: two threads spin against each other on a busy 2-core machine, 5-10x slower),
# VLNBOUND_LLM_SLOTS (default 4: parallel slots, continuously batched; match the experiment's
# `max_concurrent_llm`), VLNBOUND_LLM_CTX (default 1024 tokens per slot; the planner's prompts
# are under 300), VLNBOUND_LLM_START_TIMEOUT_S (default 120).
# The server exposes /metrics (Prometheus): `llamacpp:requests_processing` is what a busy-time
# probe samples.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
. "$here/setup/common.sh"

state="$VLNBOUND_CACHE/llm-server"
pid_file="$state/pid"
port_file="$state/port"
log_file="$state/server.log"
bin="${VLNBOUND_LLAMA_SERVER:-$LLAMA_SERVER_BIN}"
gguf="${VLNBOUND_LLM_GGUF:-$GEMMA_GGUF}"

running_pid() {
    [[ -f "$pid_file" ]] || return 1
    local pid
    pid="$(cat "$pid_file")"
    [[ -n "$pid" ]] && kill -0 "$pid" 2>/dev/null && printf '%s' "$pid"
}

healthy() {
    local port="$1" url="http://127.0.0.1:$1/health"
    if command -v curl >/dev/null 2>&1; then
        curl -fsS --max-time 2 "$url" >/dev/null 2>&1
    else
        "$PYTHON" -c 'import sys, urllib.request; urllib.request.urlopen(sys.argv[1], timeout=2)' "$url" >/dev/null 2>&1
    fi
}

print_env() { echo "export VLNBOUND_LLM_BASE_URL=http://127.0.0.1:$1/v1"; }

free_port() {
    "$PYTHON" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'
}

cmd_start() {
    local pid port
    if pid="$(running_pid)" && port="$(cat "$port_file" 2>/dev/null)" && healthy "$port"; then
        log "llm-server: already running (pid $pid, port $port)"
        print_env "$port"
        return 0
    fi
    [[ -x "$bin" ]] || die "no llama-server at $bin (run scripts/setup.sh llama)"
    [[ -s "$gguf" ]] || die "no GGUF at $gguf (run scripts/setup.sh gguf)"
    mkdir -p "$state"
    port="$(free_port)"
    local slots="${VLNBOUND_LLM_SLOTS:-4}"
    log "llm-server: starting ($slots slots) $bin on 127.0.0.1:$port (log: $log_file)"
    # setsid: the server outlives this script and is not hit by the caller's Ctrl-C.
    setsid "$bin" -m "$gguf" --host 127.0.0.1 --port "$port" \
        --threads "${VLNBOUND_LLM_THREADS:-1}" --ctx-size "$(( ${VLNBOUND_LLM_CTX:-1024} * slots ))" \
        --parallel "$slots" --cont-batching --metrics --no-webui >"$log_file" 2>&1 </dev/null &
    pid=$!
    echo "$pid" >"$pid_file"
    echo "$port" >"$port_file"
    local deadline=$((SECONDS + ${VLNBOUND_LLM_START_TIMEOUT_S:-120}))
    until healthy "$port"; do
        if ! kill -0 "$pid" 2>/dev/null; then
            tail -n 20 "$log_file" >&2 || true
            rm -f "$pid_file" "$port_file"
            die "llm-server exited during start-up (log: $log_file)"
        fi
        if (( SECONDS > deadline )); then
            kill "$pid" 2>/dev/null || true
            rm -f "$pid_file" "$port_file"
            die "llm-server not healthy after ${VLNBOUND_LLM_START_TIMEOUT_S:-120} s (log: $log_file)"
        fi
        sleep 0.5
    done
    log "llm-server: healthy (pid $pid, port $port)"
    print_env "$port"
}

cmd_stop() {
    local pid
    if pid="$(running_pid)"; then
        kill "$pid"
        for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$pid" 2>/dev/null && kill -9 "$pid"
        log "llm-server: stopped (pid $pid)"
    else
        log "llm-server: not running"
    fi
    rm -f "$pid_file" "$port_file"
}

cmd_status() {
    local pid port
    if pid="$(running_pid)" && port="$(cat "$port_file" 2>/dev/null)" && healthy "$port"; then
        log "llm-server: running (pid $pid, port $port)"
        print_env "$port"
    else
        log "llm-server: not running"
        return 1
    fi
}

case "${1:-}" in
    start) cmd_start ;;
    stop) cmd_stop ;;
    status) cmd_status ;;
    *) die "usage: $0 start|stop|status" ;;
esac
