"""The plugin side of the conversation (PROTOCOL.md): hello, describe, create, calls, log,
shutdown. :func:`serve` is what a plugin script calls; :func:`run` is the loop itself, over
any pair of binary streams (the tests drive it in-process)."""

from __future__ import annotations

import os
import sys
import threading
import traceback

from . import __version__
from .blobs import numpy_or_none
from .errors import BadRequest, ModuleError, ProtocolError
from .framing import encode_header, read_frame, write_frame
from .helpers import is_decision, plan_output
from .kinds import KIND_METHODS, Module
from .observe import SlotCache

#: The protocol version this SDK speaks.
PROTOCOL_VERSION = 1
#: How this SDK names itself in its hello.
SDK_NAME = "vlnbound-python"
#: Log levels the host knows.
LOG_LEVELS = ("error", "warn", "info", "debug", "trace")

_lock = threading.Lock()
_out = None  # the protocol stream while serving


def log(level: str, message: str) -> None:
    """Sends a ``log`` message to the host (which logs it with the plugin's name). Outside
    :func:`serve` (a unit test calling the module directly) ``error``, ``warn`` and ``info``
    lines go to stderr and the others are dropped."""
    if level not in LOG_LEVELS:
        raise ValueError(f"log level `{level}`: expected one of {', '.join(LOG_LEVELS)}")
    with _lock:
        if _out is None:
            if level in ("error", "warn", "info"):
                print(f"[{level}] {message}", file=sys.stderr, flush=True)
        else:
            write_frame(_out, {"type": "log", "level": level, "message": str(message)})


def _send(header) -> None:
    with _lock:
        write_frame(_out, header)


def _error(status: str, message: str) -> dict:
    return {"type": "error", "status": status, "message": message}


def _ok(value):
    """An ``ok`` header, encoded here (bytes) so that a value that is not JSON (NaN in a box,
    an object) fails this call with a module error, not the stream."""
    try:
        return encode_header({"type": "ok", "value": value})
    except (TypeError, ValueError) as e:
        return {"type": "error", "status": "module",
                "error": {"kind": "Failed", "message": f"the response cannot be encoded as JSON: {e}"}}


class _Session:
    """The state of one conversation: the one instance, the slot cache."""

    def __init__(self, cls):
        self.cls = cls
        self.kind = cls.kind
        self.hello = False
        self.instance = None
        self.cache = SlotCache(numpy_or_none()) if cls.kind == "perception" else None

    def handle(self, header: dict, payload):
        """The answer to one host message, or ``None`` after ``shutdown`` (answered here)."""
        t = header["type"]
        if t == "hello":
            return self.on_hello(header)
        if t == "shutdown":
            _send({"type": "ok", "value": None})
            return None
        if not self.hello:
            return _error("bad_request", f"`{t}` before hello")
        if t == "describe":
            return {"type": "ok", "value": self.cls.describe()}
        if t == "create":
            return self.on_create(header)
        if t == "call":
            return self.on_call(header, payload)
        return _error("bad_request", f"unknown message type `{t}`")

    def on_hello(self, header: dict) -> dict:
        theirs = header.get("protocol")
        if theirs != PROTOCOL_VERSION:
            # Answer with our own number: the host refuses us, naming both.
            print(f"vlnbound_plugin: the host speaks protocol {theirs}, this SDK ({__version__}) "
                  f"speaks {PROTOCOL_VERSION}; install the SDK of that vlnbound", file=sys.stderr, flush=True)
        elif "json" not in (header.get("encodings") or []):
            print(f"vlnbound_plugin: the host offers encodings {header.get('encodings')}, this SDK "
                  "speaks only json", file=sys.stderr, flush=True)
        self.hello = True
        return {"type": "hello", "protocol": PROTOCOL_VERSION, "encoding": "json",
                "sdk": SDK_NAME, "version": __version__}

    def on_create(self, header: dict) -> dict:
        if self.instance is not None:
            return _error("bad_request", "create came twice")
        try:
            self.instance = self.cls.create(header.get("params"))
        except ModuleError as e:
            return {"type": "error", "status": "module", "error": e.to_json()}
        except Exception:
            return _error("panic", traceback.format_exc())
        return {"type": "ok", "value": None}

    def on_call(self, header: dict, payload) -> dict:
        method = header.get("method")
        if method not in KIND_METHODS[self.kind]:
            return _error("bad_method", f"a {self.kind} has no method `{method}`")
        if self.instance is None:
            return _error("bad_request", f"`{method}` before create")
        if "request" not in header:
            return _error("bad_request", f"`{method}` without a request (this SDK speaks json)")
        request = header["request"]
        try:
            if method == "observe":
                request = self.cache.rebuild(request, payload)
            elif method == "map" and not (isinstance(request, dict) and isinstance(request.get("vocabulary"), str)
                                          and isinstance(request.get("label"), str)):
                raise BadRequest("map: expected {\"vocabulary\": string, \"label\": string}")
            elif method == "reset" and not isinstance(request, dict):
                raise BadRequest("reset: expected an EpisodeContext object")
        except BadRequest as e:
            return _error("bad_request", str(e))
        try:
            value = self.dispatch(method, request)
        except ModuleError as e:
            return {"type": "error", "status": "module", "error": e.to_json()}
        except Exception:
            return _error("panic", traceback.format_exc())
        return _ok(value)

    def dispatch(self, method: str, request):
        m = self.instance
        if method == "reset":
            m.reset(request)
            return None
        if method == "map":
            out = m.map(request["vocabulary"], request["label"])
            if out is not None and not isinstance(out, str):
                raise TypeError(f"map must return a string or None, not {type(out).__name__}")
            return out
        if method == "plan":
            out = m.plan(request)
            return plan_output(out) if is_decision(out) else out
        return getattr(m, method)(request)


def run(cls, reader, writer) -> int:
    """Serves ``cls`` over binary streams until ``shutdown`` or the end of ``reader``; returns
    the exit status (0, or 1 after a protocol error, reported on stderr)."""
    global _out
    if not (isinstance(cls, type) and issubclass(cls, Module)):
        raise TypeError(f"serve() needs a Perception, Planner, Navigator or Vocabulary subclass, not {cls!r}")
    cls.describe()  # a bad manifest fails here, before the hello, with its reason on stderr
    session = _Session(cls)
    _out = writer
    try:
        while True:
            frame = read_frame(reader)
            if frame is None:
                return 0  # end of input is shutdown
            answer = session.handle(*frame)
            if answer is None:
                return 0
            _send(answer)
    except ProtocolError as e:
        print(f"vlnbound_plugin: protocol error: {e}", file=sys.stderr, flush=True)
        return 1
    except BrokenPipeError:
        return 0  # the host went away
    finally:
        _out = None


def serve(cls) -> None:
    """Runs the plugin ``cls`` on this process's stdin and stdout and exits.

    The protocol gets duplicates of file descriptors 0 and 1; fd 1 and ``sys.stdout`` then
    point at stderr, so a stray ``print`` (or a C library writing to stdout) cannot corrupt the
    stream, and fd 0 and ``sys.stdin`` at ``/dev/null``, so a stray ``input()`` cannot eat it.
    """
    sys.stdout.flush()
    proto = os.fdopen(os.dup(1), "wb", buffering=1 << 16)
    reader = os.fdopen(os.dup(0), "rb", buffering=1 << 16)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.close(null)
    sys.stdin = open(os.devnull, "r")
    try:
        code = run(cls, reader, proto)
    except ValueError as e:  # a bad manifest
        print(f"vlnbound_plugin: {e}", file=sys.stderr, flush=True)
        code = 1
    try:
        proto.flush()
    except BrokenPipeError:
        pass
    sys.exit(code)
