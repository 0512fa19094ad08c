"""An independent audit of the documented workspace with yourdfpy FK (not the project's
Pinocchio code): for requests drawn from the workspace and from its edges, the IK's joint
values put both tips on their targets, keep every pair of shaft capsules (the URDF's collision
cylinders, above the port included) >= 0.5 mm apart, and keep both tips in the camera's view.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.geometry import GEOMETRY
from robot.kinematics.clearance import SHAFT_CLEARANCE_MIN_M, shaft_clearance
from robot.kinematics.workspace import Workspace


@pytest.fixture(scope="module")
def urdf(robot):
    yourdfpy = pytest.importorskip("yourdfpy")
    return yourdfpy.URDF.load(str(robot.urdf_path))


def _capsules(urdf) -> dict[str, list[tuple[str, np.ndarray, float, float]]]:
    """shaft -> [(link, origin 4x4, radius, length)] from the URDF's collision cylinders."""
    out: dict[str, list] = {"camera": [], "left": [], "right": []}
    for name, link in urdf.link_map.items():
        for col in link.collisions:
            cyl = col.geometry.cylinder
            if cyl is None:
                continue
            shaft = "camera" if name.startswith("camera") else name.rsplit("_", 1)[-1]
            origin = np.eye(4) if col.origin is None else np.asarray(col.origin)
            out[shaft].append((name, origin, float(cyl.radius), float(cyl.length)))
    return out


def _gap(a0, a1, b0, b1, n=2001) -> float:
    """Smallest distance between two segments by dense sampling of the first, each sample's
    closest point on the second in closed form (error <= half the sample spacing)."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    p = a0 + s * (a1 - a0)
    d = b1 - b0
    t = np.clip(((p - b0) @ d) / (d @ d), 0.0, 1.0)[:, None]
    return float(np.linalg.norm(p - (b0 + t * d), axis=1).min())


def _requests(ws: Workspace):
    rand = ws.sample(np.random.default_rng(21), 25)
    edge = ws.boundary()
    pick = np.random.default_rng(22).choice(len(edge), 35, replace=False)
    return [(rand, k) for k in range(len(rand))] + [(edge, int(k)) for k in pick]


def test_workspace_is_reached_collision_free_and_in_view_by_yourdfpy_fk(robot, solver, urdf):
    ws = Workspace()
    caps = _capsules(urdf)
    assert all(caps.values()), caps
    t = math.tan(math.radians(GEOMETRY.camera_fovy_deg) / 2)
    r_tip = GEOMETRY.instrument_shaft_radius_m
    worst = math.inf
    for req, k in _requests(ws):
        tips = (req.tip_left_w[k], req.tip_right_w[k])
        sol = solver.solve(*tips, req.view_dir_w[k], req.camera_depth_m[k], req.view_roll_rad[k])
        urdf.update_cfg(sol.joint_targets)  # the IK's active joint values alone

        def pose(link: str, T_wp: np.ndarray = sol.T_world_platform) -> np.ndarray:
            return T_wp @ urdf.get_transform(link, "world")  # platform subtree

        for tip, name in zip(tips, ("tip_left", "tip_right"), strict=True):
            assert np.linalg.norm(pose(name)[:3, 3] - tip) <= 1e-6, name
        segs = {}
        for shaft, items in caps.items():
            segs[shaft] = []
            for link, origin, radius, length in items:
                T = pose(link) @ origin
                half = 0.5 * length * T[:3, 2]
                segs[shaft].append((T[:3, 3] - half, T[:3, 3] + half, radius))
        gaps = {}
        for a, b in (("camera", "left"), ("camera", "right"), ("left", "right")):
            gaps[f"{a}_{b}"] = min(
                _gap(p0, p1, q0, q1) - ra - rb for p0, p1, ra in segs[a] for q0, q1, rb in segs[b]
            )
        ours = shaft_clearance(robot, sol.q).as_dict()
        for pair, gap in gaps.items():
            assert gap == pytest.approx(ours[pair], abs=1.5e-4), pair
        worst = min(worst, *gaps.values())
        cam = pose("camera")
        for tip in tips:  # the tip ball inside the square frustum
            x, y, z = (tip - cam[:3, 3]) @ cam[:3, :3]
            for c in (x, y):
                assert (t * -z - abs(c)) / math.sqrt(1 + t * t) >= r_tip
    assert worst >= SHAFT_CLEARANCE_MIN_M
