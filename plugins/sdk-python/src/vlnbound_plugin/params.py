"""Parameters: what a manifest declares (:class:`Param`) and the strict check of a parameter
table against it (:func:`validate_params`), with the Rust SDK's wording for errors."""

from __future__ import annotations

import copy
import re

from .errors import BadParameters

#: The parameter types of a manifest.
PARAM_TYPES = ("bool", "integer", "float", "string", "list", "table")

_TYPE_WORDS = {
    "bool": "a boolean", "integer": "an integer", "float": "a number", "string": "a string",
    "list": "a list", "table": "a table",
}


class _Required:
    """The default of a parameter that has none: the experiment must set it."""

    def __repr__(self) -> str:
        return "REQUIRED"


#: Use as a :class:`Param` default for a parameter the experiment must set (the manifest
#: writes ``"default": null``, as for a Rust field without ``#[serde(default)]``).
REQUIRED = _Required()


class Param:
    """One documented parameter: ``Param(name, type, default, doc)``.

    ``type`` is one of :data:`PARAM_TYPES`; ``default`` a value of that type, ``None`` (the
    parameter is optional and its value is ``None`` unless set), or :data:`REQUIRED`; ``doc``
    one line, unit included.
    """

    __slots__ = ("name", "type", "default", "doc")

    def __init__(self, name: str, type: str, default=REQUIRED, doc: str = ""):
        self.name = name
        self.type = type
        self.default = default
        self.doc = doc

    def to_json(self) -> dict:
        """The manifest entry: ``{"name", "type", "default", "doc"}``."""
        default = None if self.default is REQUIRED else copy.deepcopy(self.default)
        return {"name": self.name, "type": self.type, "default": default, "doc": self.doc}

    def __repr__(self) -> str:
        return f"Param({self.name!r}, {self.type!r}, {self.default!r}, {self.doc!r})"


def admits(ptype: str, value) -> bool:
    """Whether ``value`` (decoded JSON) has parameter type ``ptype``; an integer is also a
    float, a boolean is neither (as serde_json sees them)."""
    if ptype == "bool":
        return isinstance(value, bool)
    if ptype == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if ptype == "float":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if ptype == "string":
        return isinstance(value, str)
    if ptype == "list":
        return isinstance(value, list)
    if ptype == "table":
        return isinstance(value, dict)
    return False


def _json_type(value) -> str:
    if value is None:
        return "null"
    for t in ("bool", "integer", "float", "string", "list", "table"):
        if admits(t, value):
            return _TYPE_WORDS[t]
    return type(value).__name__


_NAME = re.compile(r"^[a-z0-9._-]+$")


def check_specs(plugin: str, specs) -> None:
    """Checks a manifest's parameter list as the host does (names unique and non-empty, types
    known, defaults of their type); raises ``ValueError`` naming the plugin and parameter."""
    seen = set()
    for p in specs:
        if not isinstance(p, Param):
            raise ValueError(f"plugin `{plugin}`: manifest: `params` holds {p!r}, not a Param")
        if not p.name or p.name in seen:
            raise ValueError(f"plugin `{plugin}`: manifest: parameter name `{p.name}` is empty or repeated")
        seen.add(p.name)
        if p.type not in PARAM_TYPES:
            raise ValueError(
                f"plugin `{plugin}`: manifest: parameter `{p.name}` has type `{p.type}`, "
                f"expected one of {', '.join(PARAM_TYPES)}")
        if p.default is not REQUIRED and p.default is not None and not admits(p.type, p.default):
            raise ValueError(
                f"plugin `{plugin}`: manifest: default {p.default!r} of parameter `{p.name}` is not {_TYPE_WORDS[p.type]}")


def check_name(name) -> None:
    """Checks a plugin name as the host does: non-empty lowercase ASCII letters, digits,
    ``-``, ``_`` or ``.``."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"plugin name `{name}` must be non-empty lowercase ASCII letters, digits, `-`, `_` or `.`")


def _expected(names) -> str:
    names = [f"`{n}`" for n in names]
    if not names:
        return "this plugin takes no parameters"
    if len(names) == 1:
        return f"expected {names[0]}"
    return f"expected one of {', '.join(names)}"


def validate_params(plugin: str, specs, table) -> dict:
    """The parameter table checked against ``specs`` with the defaults filled in (deep copies,
    so an instance may change its lists). ``None`` is an empty table. Raises
    :class:`BadParameters` naming the plugin and the key: an unknown key, a value of the wrong
    type, a missing required parameter."""
    if table is None:
        table = {}
    if not isinstance(table, dict):
        raise BadParameters(f"plugin `{plugin}`: bad parameters: expected a table, got {_json_type(table)}")
    by_name = {p.name: p for p in specs}
    for key in table:
        if key not in by_name:
            raise BadParameters(
                f"plugin `{plugin}`: unknown parameter `{key}`, {_expected(by_name)}")
    out = {}
    for p in specs:
        if p.name in table:
            value = table[p.name]
            # An optional parameter (default None) may be set to null explicitly.
            if not (value is None and p.default is None) and not admits(p.type, value):
                raise BadParameters(
                    f"plugin `{plugin}`: parameter `{p.name}`: expected {_TYPE_WORDS[p.type]}, "
                    f"got {_json_type(value)} ({value!r})")
            if p.type == "float" and isinstance(value, int):
                value = float(value)
            out[p.name] = copy.deepcopy(value)
        elif p.default is REQUIRED:
            raise BadParameters(f"plugin `{plugin}`: missing parameter `{p.name}` ({p.doc})" if p.doc
                                else f"plugin `{plugin}`: missing parameter `{p.name}`")
        else:
            out[p.name] = copy.deepcopy(p.default)
    return out
