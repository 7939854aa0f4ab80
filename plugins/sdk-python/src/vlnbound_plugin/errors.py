"""Errors a module raises, and the protocol errors of the SDK itself.

A module reports a failure by raising :class:`ModuleError` (or one of its three kinds) from any
method; the SDK answers the host with a ``module`` error of that kind. Any other exception
becomes a ``panic`` answer carrying the traceback, and the process goes on serving.
"""

from __future__ import annotations

#: The kinds of a module error, as ``core::ModuleErrorKind`` spells them.
ERROR_KINDS = ("BadParameters", "Incompatible", "Failed")


class ModuleError(Exception):
    """A failure the module reports on purpose: ``kind`` is one of :data:`ERROR_KINDS`."""

    def __init__(self, kind: str, message: str):
        if kind not in ERROR_KINDS:
            raise ValueError(f"module error kind `{kind}`: expected one of {', '.join(ERROR_KINDS)}")
        super().__init__(message)
        self.kind = kind
        self.message = str(message)

    def to_json(self) -> dict:
        """The error as the host reads it: ``{"kind": ..., "message": ...}``."""
        return {"kind": self.kind, "message": self.message}


class BadParameters(ModuleError):
    """The parameters are invalid (unknown key, wrong type, out-of-range value)."""

    def __init__(self, message: str):
        super().__init__("BadParameters", message)


class Incompatible(ModuleError):
    """The module cannot work with this input (e.g. it needs frames and got none)."""

    def __init__(self, message: str):
        super().__init__("Incompatible", message)


class Failed(ModuleError):
    """Any other failure the module reports."""

    def __init__(self, message: str):
        super().__init__("Failed", message)


def bad_param(plugin: str, key: str, why: str) -> BadParameters:
    """A ``BadParameters`` error naming the plugin and the key, as the Rust SDK words it:
    ``plugin `x`: parameter `k`: must be at least 1``."""
    return BadParameters(f"plugin `{plugin}`: parameter `{key}`: {why}")


class ProtocolError(Exception):
    """The byte stream broke the protocol (a frame beyond the limits, a header that is not a
    JSON object with a string ``type``, a stream that ends inside a frame). Fatal: the SDK
    reports it on stderr and exits."""


class BadRequest(Exception):
    """A well-framed message the SDK cannot serve (undecodable request, out of order). Answered
    with a ``bad_request`` error; the process goes on."""
