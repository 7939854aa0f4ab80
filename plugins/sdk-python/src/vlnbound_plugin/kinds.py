"""The four kinds of module: subclass one, declare the manifest in class attributes, implement
its methods, and hand the class to :func:`vlnbound_plugin.serve`.

Class attributes (the manifest):

- ``name``: the plugin's name (lowercase letters, digits, ``-``, ``_``, ``.``);
- ``version`` (default ``"0.1.0"``) and ``description`` (one sentence);
- ``params``: a list of :class:`~vlnbound_plugin.params.Param`;
- ``control``: optional ``(param, "retention" | "iou")``, the numeric parameter the analyses
  read as the arm's control value;
- ``inputs`` (perception only): ``"ideal"`` (default), ``"frames"`` or ``"both"``.

``__init__(self, params)`` receives the parameter table checked against ``params`` with the
defaults filled in (also kept as ``self.config``). Every request and response is the JSON
encoding of the Rust type (a dict, see PROTOCOL.md); the helpers in
:mod:`vlnbound_plugin.helpers` build responses.
"""

from __future__ import annotations

from .errors import bad_param
from .params import check_name, check_specs, validate_params

#: The module kinds and their methods, as the protocol names them.
KIND_METHODS = {
    "perception": ("reset", "observe"),
    "planner": ("reset", "plan"),
    "navigator": ("reset", "step"),
    "vocabulary": ("map",),
}

_QUANTITIES = ("retention", "iou")
_INPUTS = ("ideal", "frames", "both")


class Module:
    """What the four kinds share: the manifest attributes and parameter handling."""

    #: The kind (set by each base class).
    kind = None
    name = None
    version = "0.1.0"
    description = ""
    params = ()
    control = None

    def __init__(self, params: dict):
        """Keeps the checked parameter table as ``self.config``; subclasses that override this
        may call ``super().__init__(params)`` or not."""
        self.config = params

    @classmethod
    def manifest(cls) -> dict:
        """The manifest as the host reads it; raises ``ValueError`` naming what is wrong (the
        host's own checks: name, version, parameters, control, inputs)."""
        check_name(cls.name)
        if not isinstance(cls.version, str) or not cls.version.strip():
            raise ValueError(f"plugin `{cls.name}`: manifest: empty version")
        specs = list(cls.params)
        check_specs(cls.name, specs)
        m = {
            "name": cls.name,
            "version": cls.version,
            "description": str(cls.description or ""),
            "params": [p.to_json() for p in specs],
        }
        if cls.control is not None:
            try:
                param, quantity = cls.control
            except (TypeError, ValueError):
                raise ValueError(f"plugin `{cls.name}`: manifest: control must be (param, quantity)") from None
            numeric = any(p.name == param and p.type in ("float", "integer") for p in specs)
            if not numeric:
                raise ValueError(f"plugin `{cls.name}`: manifest: control `{param}` is not a numeric parameter of the manifest")
            if quantity not in _QUANTITIES:
                raise ValueError(f"plugin `{cls.name}`: manifest: control quantity `{quantity}`: expected retention or iou")
            m["control"] = {"param": param, "quantity": quantity}
        inputs = getattr(cls, "inputs", "ideal")
        if inputs not in _INPUTS:
            raise ValueError(f"plugin `{cls.name}`: manifest: inputs `{inputs}`: expected ideal, frames or both")
        if inputs != "ideal":
            m["inputs"] = inputs
        return m

    @classmethod
    def describe(cls) -> dict:
        """The value of the ``ok`` answering ``describe``: ``{"kind", "manifest"}``."""
        if cls.kind not in KIND_METHODS:
            raise ValueError(f"{cls.__name__}: subclass Perception, Planner, Navigator or Vocabulary")
        return {"kind": cls.kind, "manifest": cls.manifest()}

    @classmethod
    def create(cls, table):
        """An instance from an unchecked parameter table (``None``: all defaults); raises
        :class:`~vlnbound_plugin.errors.BadParameters` naming the key. How the SDK answers
        ``create``, and how a test builds a module without the protocol."""
        return cls(validate_params(cls.name, list(cls.params), table))

    def bad_param(self, key: str, why: str):
        """A ``BadParameters`` error naming this plugin and ``key``: ``raise
        self.bad_param("k", "must be at least 1")``."""
        return bad_param(self.name, key, why)

    def log(self, level: str, message: str) -> None:
        """Sends a log line to the host (see :func:`vlnbound_plugin.log`)."""
        from .server import log

        log(level, message)


class Perception(Module):
    """A perception module: ``observe(input) -> Observation``.

    ``input`` is the complete ``PerceptionInput`` as a dict (``scan``, ``viewpoint``, ``t``,
    ``position_in_world``, ``heading_rad``, ``ideal``: scene objects, ``frames``), whatever
    slot-cache request the host sent; a frame's ``depth_m`` (``[height, width]`` float32) and
    ``rgb`` (``[height, width, 3]`` uint8 or ``None``) are read-only numpy arrays, or
    :class:`~vlnbound_plugin.blobs.Blob` without numpy. Treat the input as read-only: the SDK
    keeps it for later visits.
    """

    kind = "perception"
    inputs = "ideal"

    def reset(self, ctx: dict) -> None:
        """Starts an episode (``EpisodeContext``: instr_id, scan, instruction,
        start_viewpoint, heading_rad, seed). The default does nothing."""

    def observe(self, input: dict) -> dict:
        """Observes the scene at one viewpoint: return :func:`~vlnbound_plugin.helpers.observation`."""
        raise NotImplementedError(f"{type(self).__name__} must implement observe(input)")


class Planner(Module):
    """The slow planner: ``plan(input) -> PlanOutput`` (or a bare decision, which the SDK
    wraps with zero usage). ``input`` is the ``PlannerInput`` dict (``t``, ``viewpoint``,
    ``heading_rad``, ``graph`` with ``nodes``, ``detections``, ``candidates``, ``visited``,
    ``reason``)."""

    kind = "planner"

    def reset(self, ctx: dict) -> None:
        """Starts an episode; ``ctx["instruction"]`` is the instruction. Default: nothing."""

    def plan(self, input: dict):
        """Decides the next subgoal: :func:`~vlnbound_plugin.helpers.go` or ``stop()``,
        optionally wrapped in :func:`~vlnbound_plugin.helpers.plan_output`."""
        raise NotImplementedError(f"{type(self).__name__} must implement plan(input)")


class Navigator(Module):
    """The fast navigator: ``step(input) -> NavigatorOutput``. ``input`` is the
    ``NavigatorInput`` dict (``t``, ``viewpoint``, ``position_in_world``, ``heading_rad``,
    ``detections``, ``subgoal`` or ``None``, ``navigable``, ``route``)."""

    kind = "navigator"

    def reset(self, ctx: dict) -> None:
        """Starts an episode. Default: nothing."""

    def step(self, input: dict):
        """Executes (or refuses) the subgoal: :func:`~vlnbound_plugin.helpers.move`,
        ``arrived()``, ``need_plan(reason)`` or ``stop()``."""
        raise NotImplementedError(f"{type(self).__name__} must implement step(input)")


class Vocabulary(Module):
    """A vocabulary mapper: ``map(vocabulary, label) -> str | None`` (``None`` drops the
    label). Instruction words arrive with vocabulary ``"instruction"``."""

    kind = "vocabulary"

    def map(self, vocabulary: str, label: str):
        """Maps ``label`` of ``vocabulary`` onto the navigation vocabulary."""
        raise NotImplementedError(f"{type(self).__name__} must implement map(vocabulary, label)")
