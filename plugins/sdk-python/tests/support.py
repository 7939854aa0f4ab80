"""Shared by the SDK's tests: the in-tree SDK first on sys.path (the tests check this tree, not
an installed copy), paths, and the environment for child processes."""

import os
import sys
from pathlib import Path

SDK = Path(__file__).resolve().parents[1]
SRC = SDK / "src"
REPO = SDK.parents[1]
SNAPSHOTS = REPO / "plugins" / "sdk" / "tests" / "snapshots" / "process"
FIXTURE = Path(__file__).resolve().parent / "fixture_plugin.py"

if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))


def child_env(**extra) -> dict:
    """The environment of a plugin child: this SDK importable, bytecode not written."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.update(extra)
    return env


try:
    import numpy
except ImportError:
    numpy = None
