"""What a URDF must hold before Pinocchio reads it: well-formed XML, and values that make sense.

Pinocchio (through urdfdom) reports any parse failure as one sentence, "does not contain a
valid URDF model", with the reason on stderr only, and it loads some nonsense without a word:
a limit whose lower bound is above its upper, a zero joint axis, a negative mass (a NaN mass
it drops to 0, which MuJoCo then compiles). `check_urdf` reads the file first and raises
MalformedUrdf naming the file and the element that is wrong.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from robot.errors import MalformedUrdf

__all__ = ["check_urdf"]


def _numbers(text: str | None) -> list[float] | None:
    """The floats of an attribute ("0 0 1"), None when it is not a list of numbers."""
    try:
        return [float(t) for t in (text or "").split()]
    except ValueError:
        return None


def check_urdf(path: Path) -> None:
    """MalformedUrdf(path, reason) for XML that is not well formed, a root that is not
    <robot>, a joint limit that is not finite or whose lower bound exceeds its upper, a
    joint axis that is not three finite numbers, not all zero, a mesh file that is not there,
    or a mass that is not a finite number > 0."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise MalformedUrdf(str(path), f"not well-formed XML ({exc})") from exc
    if root.tag != "robot":
        raise MalformedUrdf(str(path), f"the root element is <{root.tag}>, not <robot>")
    for joint in root.iter("joint"):
        name = joint.get("name", "?")
        limit = joint.find("limit")
        if limit is not None and joint.get("type") in ("revolute", "prismatic"):
            # lower and upper are optional (the URDF spec's default: 0)
            lo, hi = (_numbers(limit.get(k, "0")) for k in ("lower", "upper"))
            if not (lo and hi and len(lo) == len(hi) == 1):
                raise MalformedUrdf(
                    str(path), f"joint {name!r}: limit {limit.attrib} (valid: numbers)"
                )
            if not (math.isfinite(lo[0]) and math.isfinite(hi[0]) and lo[0] <= hi[0]):
                raise MalformedUrdf(
                    str(path),
                    f"joint {name!r}: limit [{lo[0]}, {hi[0]}] (valid: finite, lower <= upper)",
                )
        axis = joint.find("axis")
        if axis is not None:
            xyz = _numbers(axis.get("xyz"))
            if not (xyz and len(xyz) == 3 and all(map(math.isfinite, xyz)) and any(xyz)):
                raise MalformedUrdf(
                    str(path),
                    f"joint {name!r}: axis {axis.get('xyz')!r} "
                    "(valid: 3 finite numbers, not all 0)",
                )
    for mesh in root.iter("mesh"):  # MuJoCo would fail on it later, with its own error
        name = mesh.get("filename", "")
        local = name.removeprefix("file://")
        if "://" not in local and not (path.parent / local).is_file():
            raise MalformedUrdf(str(path), f"mesh {name!r} not found beside the URDF")
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            value = _numbers(mass.get("value"))
            if not (value and len(value) == 1 and math.isfinite(value[0]) and value[0] > 0):
                raise MalformedUrdf(
                    str(path),
                    f"link {link.get('name', '?')!r}: mass {mass.get('value')!r} "
                    "(valid: a finite number > 0 [kg])",
                )
