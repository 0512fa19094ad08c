"""The loop-closure list of the parallel platform (the TOML sidecar of the URDF) and its
Pinocchio constraint models."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import NamedTuple

import pinocchio as pin

from robot.errors import MalformedUrdf

__all__ = ["CLOSURE_TYPES", "LoopClosure", "constraint_model", "read_loop_closures"]

CLOSURE_TYPES = ("point",)


class LoopClosure(NamedTuple):
    """Two frames that must coincide (type "point": position only, a spherical joint)."""

    name: str
    kind: str
    frame_a: str
    frame_b: str


def read_loop_closures(path: Path) -> list[LoopClosure]:
    """Parse loop_closures.toml; raises MalformedUrdf on a bad file."""
    try:
        doc = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise MalformedUrdf(str(path), f"cannot read the loop-closure list: {exc}") from exc
    entries = doc.get("closure")
    if not isinstance(entries, list) or not entries:
        raise MalformedUrdf(str(path), "needs one or more [[closure]] tables")
    out = []
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise MalformedUrdf(str(path), f"closure {k} is {entry!r}, not a [[closure]] table")
        missing = [key for key in ("name", "type", "frame_a", "frame_b") if key not in entry]
        if missing:
            raise MalformedUrdf(str(path), f"closure {k} lacks {missing}")
        odd = [
            key for key in ("name", "type", "frame_a", "frame_b") if not isinstance(entry[key], str)
        ]
        if odd:
            raise MalformedUrdf(str(path), f"closure {k}: {odd} must be strings (frame names)")
        if entry["frame_a"] == entry["frame_b"]:
            raise MalformedUrdf(
                str(path), f"closure {entry['name']!r} joins {entry['frame_a']!r} to itself"
            )
        if entry["type"] not in CLOSURE_TYPES:
            raise MalformedUrdf(
                str(path),
                f"closure {entry['name']!r} has type "
                f"{entry['type']!r}; valid types: {list(CLOSURE_TYPES)}",
            )
        out.append(LoopClosure(entry["name"], entry["type"], entry["frame_a"], entry["frame_b"]))
    names = [c.name for c in out]
    pairs = [frozenset((c.frame_a, c.frame_b)) for c in out]
    if len(set(names)) != len(names) or len(set(pairs)) != len(pairs):
        raise MalformedUrdf(str(path), "a closure is listed twice (by name or by its two frames)")
    return out


def constraint_model(
    model: pin.Model, frame_a: pin.Frame, frame_b: pin.Frame, name: str
) -> pin.RigidConstraintModel:
    """A 3D point constraint joining two frames (placements relative to their parent joints)."""
    cm = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D,
        model,
        frame_a.parentJoint,
        frame_a.placement,
        frame_b.parentJoint,
        frame_b.placement,
        pin.ReferenceFrame.LOCAL,
    )
    cm.name = name
    return cm
