"""Builders of the values modules return, in the JSON shapes of the Rust types
(``core/src/modules.rs``, ``core/src/perception.rs``, ``core/src/geometry/obb.rs``): enums
without data are strings (``"Stop"``), enums with data one-key objects (``{"Go": {...}}``),
points ``[x, y, z]``, a box's rotation its three rows, ``None`` for ``Option::None``."""

from __future__ import annotations

import math

#: ``core::Skill``.
SKILLS = ("approach", "through", "move_to")
#: ``core::PlanReason``.
PLAN_REASONS = ("start", "subgoal_done", "target_lost", "infeasible")

_USAGE_FIELDS = ("llm_calls", "cache_hits", "prompt_tokens", "completion_tokens", "fallback")


def _point(p, what: str) -> list:
    try:
        x, y, z = (float(v) for v in p)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected [x, y, z], got {p!r}") from None
    return [x, y, z]


def _skill(skill: str) -> str:
    if skill not in SKILLS:
        raise ValueError(f"skill `{skill}`: expected one of {', '.join(SKILLS)}")
    return skill


def subgoal(skill: str, target_label=None, target_viewpoint=None, stop_after: bool = False) -> dict:
    """A ``Subgoal``: ``skill`` is ``"approach"`` or ``"through"`` (with ``target_label``, a
    navigation-vocabulary name) or ``"move_to"`` (with ``target_viewpoint``)."""
    return {
        "skill": _skill(skill),
        "target_label": target_label,
        "target_viewpoint": target_viewpoint,
        "stop_after": bool(stop_after),
    }


def go(skill: str, target_label=None, target_viewpoint=None, stop_after: bool = False) -> dict:
    """The planner decision ``Decision::Go(subgoal)``."""
    return {"Go": subgoal(skill, target_label, target_viewpoint, stop_after)}


def stop() -> str:
    """``Decision::Stop`` (planner) or ``NavigatorOutput::Stop`` (navigator): both are ``"Stop"``."""
    return "Stop"


def usage(llm_calls=0, cache_hits=0, prompt_tokens=0, completion_tokens=0, fallback=False) -> dict:
    """A ``PlanUsage``: what one planner call cost."""
    return {
        "llm_calls": int(llm_calls),
        "cache_hits": int(cache_hits),
        "prompt_tokens": int(prompt_tokens),
        "completion_tokens": int(completion_tokens),
        "fallback": bool(fallback),
    }


_make_usage = usage  # plan_output's argument shadows the name


def plan_output(decision, usage=None) -> dict:
    """A ``PlanOutput``: the decision plus its cost (a dict with some of the ``PlanUsage``
    fields; the rest are 0 / false)."""
    if not is_decision(decision):
        raise ValueError(f"decision: expected go(...) or stop(), got {decision!r}")
    u = _make_usage()
    if usage:
        unknown = set(usage) - set(_USAGE_FIELDS)
        if unknown:
            raise ValueError(f"usage: unknown fields {sorted(unknown)}")
        u = _make_usage(**{**u, **usage})
    return {"decision": decision, "usage": u}


def is_decision(value) -> bool:
    """Whether ``value`` is a bare ``Decision`` (``"Stop"`` or ``{"Go": ...}``)."""
    return value == "Stop" or (isinstance(value, dict) and set(value) == {"Go"})


def move(to: str, skill: str, target_point=None, subgoal_done: bool = False) -> dict:
    """``NavigatorOutput::Move``: go to viewpoint ``to`` (the harness walks the shortest path);
    ``target_point`` is the box skill's continuous target, if any."""
    return {
        "Move": {
            "to": str(to),
            "skill": _skill(skill),
            "target_point": None if target_point is None else _point(target_point, "target_point"),
            "subgoal_done": bool(subgoal_done),
        }
    }


def arrived() -> str:
    """``NavigatorOutput::Arrived``: the subgoal is complete here without moving."""
    return "Arrived"


def need_plan(reason: str) -> dict:
    """``NavigatorOutput::NeedPlan(reason)``, ``reason`` one of :data:`PLAN_REASONS`."""
    if reason not in PLAN_REASONS:
        raise ValueError(f"plan reason `{reason}`: expected one of {', '.join(PLAN_REASONS)}")
    return {"NeedPlan": reason}


def yaw_rotation(yaw_rad: float) -> list:
    """The rows of a rotation about world z by ``yaw_rad`` (counter-clockwise from above)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


def box(center, size, rotation=None) -> dict:
    """An ``OrientedBox``: centre (world frame), full extents along the box axes, and
    ``world_from_box`` as three rows (identity by default; a 3 x 3 numpy array is fine)."""
    rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] if rotation is None else rotation
    rows = [[float(v) for v in row] for row in (rows.tolist() if hasattr(rows, "tolist") else rows)]
    if len(rows) != 3 or any(len(r) != 3 for r in rows):
        raise ValueError(f"rotation: expected 3 rows of 3, got {rows!r}")
    return {"center": _point(center, "center"), "size": _point(size, "size"), "rotation": rows}


def box_from_yaw(center, size, yaw_rad: float = 0.0) -> dict:
    """A box rotated about world z by ``yaw_rad`` (``OrientedBox::from_yaw``)."""
    return box(center, size, yaw_rotation(yaw_rad))


def detection(label: str, score: float, center, size, yaw_rad: float = 0.0, rotation=None,
              object_id=None, achieved_iou=None) -> dict:
    """A ``Detection``: ``label`` in the module's vocabulary, ``score`` in [0, 1], a box from
    its centre and size and either ``yaw_rad`` or ``rotation`` rows; ``object_id`` only when
    the module knows the ground-truth object (simulated perception, replay)."""
    b = box(center, size, rotation) if rotation is not None else box_from_yaw(center, size, yaw_rad)
    return {
        "object_id": None if object_id is None else str(object_id),
        "label": str(label),
        "score": float(score),
        "bbox": b,
        "achieved_iou": None if achieved_iou is None else float(achieved_iou),
    }


def ideal_detection(obj: dict, label=None, score: float = 1.0) -> dict:
    """The detection of an ideal scene object (``Detection::ideal``): its id, box and raw name
    (or ``label``), score 1 (or ``score``)."""
    return {
        "object_id": obj["id"],
        "label": obj["raw_name"] if label is None else label,
        "score": float(score),
        "bbox": obj["bbox"],
        "achieved_iou": None,
    }


def observation(vocabulary: str, detections) -> dict:
    """An ``Observation``: detections with labels in ``vocabulary`` (``"matterport-raw"`` for
    ideal objects' raw names, ``"scannet20"``, ``"nyu40"``, ``"nav"``, ...)."""
    return {"vocabulary": str(vocabulary), "detections": list(detections)}
