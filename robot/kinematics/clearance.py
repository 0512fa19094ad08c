"""Shaft clearance along the full physical length of the endoscope and both instrument shafts.

The shafts are the URDF's collision cylinders, taken as capsules (a cylinder of the same radius
with rounded ends: the conservative hull of a cylinder), on every link of the endoscope chain
(`camera_insertion` and below) and of each instrument chain (`yaw_<side>` and below), above and
below the port alike. `shaft_clearance(robot, q)` gives the smallest surface-to-surface gap
per pair of shafts at q, from Pinocchio FK of q alone; `require_clearance` raises
`ShaftCollision` naming the pair and the gap (what the IK and the teleop clamp call).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from robot.errors import MalformedUrdf, ShaftCollision
from robot.geometry import SIDES
from robot.kinematics.model import RobotModel, check_configuration

__all__ = [
    "PAIRS",
    "SHAFTS",
    "SHAFT_CLEARANCE_MIN_M",
    "Capsule",
    "ClearanceReport",
    "capsule_segments_w",
    "require_clearance",
    "segment_distance",
    "segment_distances",
    "shaft_capsules",
    "shaft_clearance",
]

SHAFTS: tuple[str, ...] = ("camera", *SIDES)
"""The bodies whose shafts are checked against each other."""
PAIRS: tuple[str, ...] = ("camera_left", "camera_right", "left_right")
"""Pair names, in `ClearanceReport` field order."""
SHAFT_CLEARANCE_MIN_M = 0.0005
"""The smallest surface gap two shafts may keep [m]: the RCM IK rejects a solution below it,
and `silsim rcm-check` bounds the workspace's minimum by it."""
_PAIR_SHAFTS = (("camera", "left"), ("camera", "right"), ("left", "right"))
_CHAIN_ROOT = {"camera": "camera_insertion", "left": "yaw_left", "right": "yaw_right"}


class Capsule(NamedTuple):
    """One collision cylinder of a shaft as a capsule: axis end points in its link frame [m]."""

    shaft: str  # "camera", "left" or "right"
    link: str
    frame_id: int  # Pinocchio BODY frame of the link
    p0_local_m: np.ndarray  # (3,)
    p1_local_m: np.ndarray  # (3,)
    radius_m: float


class ClearanceReport(NamedTuple):
    """Smallest surface-to-surface gap per pair of shafts at one configuration [m]; < 0 is an
    overlap (the shafts pass through each other)."""

    camera_left_m: float
    camera_right_m: float
    left_right_m: float

    @property
    def min_m(self) -> float:
        """The smallest gap of the three pairs [m]."""
        return min(self)

    @property
    def min_pair(self) -> str:
        """Name of the pair with the smallest gap ("camera_left", "camera_right", "left_right")."""
        return PAIRS[int(np.argmin(self))]

    def as_dict(self) -> dict[str, float]:
        """{pair name: gap [m]}."""
        return dict(zip(PAIRS, self, strict=True))


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(r, p, y)


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    values = [float(x) for x in text.split()]
    if len(values) != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return np.array(values)


def shaft_capsules(robot: RobotModel) -> tuple[Capsule, ...]:
    """The capsules of every shaft, read from the URDF's `<collision>` cylinders (cached on
    `robot`). Raises MalformedUrdf if a shaft has no collision cylinder."""
    cached = getattr(robot, "_shaft_capsules", None)
    if cached is not None:
        return cached
    path = str(robot.urdf_path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise MalformedUrdf(path, f"cannot read the collision geometry: {exc}") from exc
    model = robot.model
    roots = {s: robot.joint_id(j) for s, j in _CHAIN_ROOT.items()}

    def shaft_of(joint_id: int) -> str | None:
        while joint_id > 0:
            for shaft, jid in roots.items():
                if joint_id == jid:
                    return shaft
            joint_id = model.parents[joint_id]
        return None

    out = []
    for link in root.iter("link"):
        name = link.get("name", "")
        cylinders = [c for c in link.iter("collision") if c.find("geometry/cylinder") is not None]
        if not cylinders or not model.existFrame(name, pin.FrameType.BODY):
            continue
        fid = int(model.getFrameId(name, pin.FrameType.BODY))
        shaft = shaft_of(model.frames[fid].parentJoint)
        if shaft is None:
            continue
        for col in cylinders:
            cyl = col.find("geometry/cylinder")
            origin = col.find("origin")
            try:
                xyz = _floats(None if origin is None else origin.get("xyz"), 3)
                rpy = _floats(None if origin is None else origin.get("rpy"), 3)
                radius, length = float(cyl.get("radius")), float(cyl.get("length"))
            except (TypeError, ValueError) as exc:
                raise MalformedUrdf(path, f"link {name!r}: bad collision cylinder: {exc}") from exc
            axis = _rpy_matrix(*rpy)[:, 2] * (length / 2.0)
            out.append(Capsule(shaft, name, fid, xyz - axis, xyz + axis, radius))
    for shaft in SHAFTS:
        if not any(c.shaft == shaft for c in out):
            raise MalformedUrdf(path, f"no collision cylinder on the {shaft} shaft")
    capsules = tuple(out)
    object.__setattr__(robot, "_shaft_capsules", capsules)
    return capsules


def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Shortest distances between segments p1-q1 and p2-q2, row by row ((N, 3) arrays) [m]
    (Ericson, Real-Time Collision Detection, 5.1.9), degenerate segments included."""
    p1, q1, p2, q2 = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (p1, q1, p2, q2))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(axis=1)
    e = (d2 * d2).sum(axis=1)
    b = (d1 * d2).sum(axis=1)
    c = (d1 * r).sum(axis=1)
    f = (d2 * r).sum(axis=1)
    eps = 1e-18
    a_ok, e_ok = a > eps, e > eps
    a_s, e_s = np.where(a_ok, a, 1.0), np.where(e_ok, e, 1.0)
    denom = a * e - b * b
    skew = denom > 1e-12 * a * e  # not parallel
    s = np.where(skew, np.clip((b * f - c * e) / np.where(skew, denom, 1.0), 0.0, 1.0), 0.0)
    t = (b * s + f) / e_s
    s = np.where(
        t < 0.0,
        np.clip(-c / a_s, 0.0, 1.0),
        np.where(t > 1.0, np.clip((b - c) / a_s, 0.0, 1.0), s),
    )
    t = np.clip(t, 0.0, 1.0)
    # One or both segments degenerate to a point.
    s = np.where(e_ok, s, np.clip(-c / a_s, 0.0, 1.0))
    t = np.where(e_ok, t, 0.0)
    s = np.where(a_ok, s, 0.0)
    t = np.where(a_ok, t, np.where(e_ok, np.clip(f / e_s, 0.0, 1.0), 0.0))
    diff = (p1 + s[:, None] * d1) - (p2 + t[:, None] * d2)
    return np.sqrt((diff * diff).sum(axis=1))


def segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Shortest distance between segments p1-q1 and p2-q2 [m] (the same algorithm as
    `segment_distances`, in plain floats: ~20x faster for one pair)."""
    return _segment_distance(
        *(
            x.tolist() if isinstance(x, np.ndarray) else list(map(float, x))
            for x in (p1, q1, p2, q2)
        )
    )


def _segment_distance(p1: list, q1: list, p2: list, q2: list) -> float:
    p1x, p1y, p1z = p1
    p2x, p2y, p2z = p2
    d1x, d1y, d1z = q1[0] - p1x, q1[1] - p1y, q1[2] - p1z
    d2x, d2y, d2z = q2[0] - p2x, q2[1] - p2y, q2[2] - p2z
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    if a <= eps and e <= eps:
        s = t = 0.0
    elif a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 1e-12 * a * e else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    dx = rx + s * d1x - t * d2x
    dy = ry + s * d1y - t * d2y
    dz = rz + s * d1z - t * d2z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def _pair_table(capsules: tuple[Capsule, ...]) -> tuple[tuple[int, int, int], ...]:
    """(pair index, capsule a, capsule b) for every capsule pair of different shafts."""
    out = []
    for k, (sa, sb) in enumerate(_PAIR_SHAFTS):
        for i, ca in enumerate(capsules):
            for j, cb in enumerate(capsules):
                if ca.shaft == sa and cb.shaft == sb:
                    out.append((k, i, j))
    return tuple(out)


def capsule_segments_w(robot: RobotModel, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """World end points of every capsule of `shaft_capsules(robot)` at q (Pinocchio FK) [m]."""
    capsules = shaft_capsules(robot)
    q = check_configuration(robot, q)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    oMf = robot.data.oMf
    return [
        (oMf[c.frame_id].act(c.p0_local_m), oMf[c.frame_id].act(c.p1_local_m)) for c in capsules
    ]


def _segments_lists(robot: RobotModel, q: np.ndarray) -> list[tuple[list, list]]:
    return [(a.tolist(), b.tolist()) for a, b in capsule_segments_w(robot, q)]


def shaft_clearance(robot: RobotModel, q: np.ndarray) -> ClearanceReport:
    """Smallest surface-to-surface gap per pair of shafts at q, along their full length (the
    URDF's collision cylinders as capsules, from Pinocchio FK of q) [m]; < 0: overlap.

    Raises InvalidShape / NonFiniteInput for a bad q.
    """
    capsules = shaft_capsules(robot)
    table = getattr(robot, "_shaft_pair_table", None)
    if table is None:
        table = _pair_table(capsules)
        object.__setattr__(robot, "_shaft_pair_table", table)
    ends = _segments_lists(robot, q)
    out = [math.inf] * len(PAIRS)
    for k, i, j in table:
        gap = _segment_distance(*ends[i], *ends[j]) - capsules[i].radius_m - capsules[j].radius_m
        if gap < out[k]:
            out[k] = gap
    return ClearanceReport(*out)


def require_clearance(report: ClearanceReport, min_clearance_m: float = 0.0) -> None:
    """Raise ShaftCollision for the pair with the smallest gap if it is below
    `min_clearance_m` [m]."""
    if report.min_m < min_clearance_m:
        raise ShaftCollision(report.min_pair, report.min_m, min_clearance_m, PAIRS)
