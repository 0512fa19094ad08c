"""Forward kinematics and Jacobians of named frames (tool tips, RCMs, camera) on the open tree,
and the shaft-line distances the RCM checks use."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from robot.errors import InvalidArgument
from robot.kinematics.model import RobotModel, check_array, check_configuration

__all__ = [
    "KEY_FRAMES",
    "ShaftLines",
    "frame_jacobian",
    "frame_pose",
    "frame_poses",
    "point_line_distance",
    "shaft_lines",
]

KEY_FRAMES = ("tip_left", "tip_right", "rcm_left", "rcm_right", "camera")
_REFERENCES = {
    "world": pin.ReferenceFrame.WORLD,
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
}


class ShaftLines(NamedTuple):
    """Shaft axes and RCM points in the world, from FK [m]."""

    shaft_point_w: dict[str, np.ndarray]  # a point on each shaft axis through the port
    shaft_dir_w: dict[str, np.ndarray]  # unit shaft direction, into the patient
    rcm_w: dict[str, np.ndarray]  # mechanical RCMs (left, right) and the incision (camera)
    tip_w: dict[str, np.ndarray]  # tool tips (left, right) and the camera frame origin


def frame_pose(robot: RobotModel, q: np.ndarray, name: str) -> np.ndarray:
    """T_world_<name> (4x4) at q (open-tree FK; closures are not enforced)."""
    fid = robot.frame_id(name)
    q = check_configuration(robot, q)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[fid].homogeneous.copy()


def frame_poses(
    robot: RobotModel, q: np.ndarray, names: tuple[str, ...] = KEY_FRAMES
) -> dict[str, np.ndarray]:
    """T_world_<name> for several frames from one FK pass."""
    ids = [robot.frame_id(n) for n in names]
    q = check_configuration(robot, q)
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return {n: robot.data.oMf[i].homogeneous.copy() for n, i in zip(names, ids, strict=True)}


def frame_jacobian(
    robot: RobotModel, q: np.ndarray, name: str, reference: str = "local_world_aligned"
) -> np.ndarray:
    """6 x nv Jacobian of frame `name` at q, rows [linear; angular].

    reference: "local_world_aligned" (velocity of the frame origin and angular velocity, both
    in world axes), "local" (both in the frame's axes) or "world" (spatial velocity at the
    world origin). Columns follow Pinocchio's tangent space (free-flyer: local twist).
    """
    if reference not in _REFERENCES:
        raise InvalidArgument("reference", reference, f"valid: {sorted(_REFERENCES)}")
    fid = robot.frame_id(name)
    q = check_configuration(robot, q)
    return pin.computeFrameJacobian(robot.model, robot.data, q, fid, _REFERENCES[reference])


def point_line_distance(point: np.ndarray, line_point: np.ndarray, line_dir: np.ndarray) -> float:
    """Shortest distance from `point` to the line through `line_point` along unit `line_dir`."""
    v = np.asarray(point) - np.asarray(line_point)
    return float(np.linalg.norm(v - np.dot(v, line_dir) * line_dir))


def shaft_lines(
    robot: RobotModel, q: np.ndarray, incision_w: np.ndarray | None = None
) -> ShaftLines:
    """Shaft lines from FK: the instrument shafts through the port are the -z axes of the
    `insert_link_*` frames (the proximal shaft, from the wrist back to the module), the
    endoscope the -z axis of `camera_shaft`; RCMs are `rcm_*` and the incision."""
    poses = frame_poses(
        robot,
        q,
        (
            "insert_link_left",
            "insert_link_right",
            "camera_shaft",
            "rcm_left",
            "rcm_right",
            "tip_left",
            "tip_right",
            "camera",
        ),
    )
    point, direction = {}, {}
    for key, frame in (
        ("left", "insert_link_left"),
        ("right", "insert_link_right"),
        ("camera", "camera_shaft"),
    ):
        point[key] = poses[frame][:3, 3]
        direction[key] = -poses[frame][:3, 2]
    rcm = {
        "left": poses["rcm_left"][:3, 3],
        "right": poses["rcm_right"][:3, 3],
        "camera": np.zeros(3)
        if incision_w is None
        else check_array(incision_w, "incision_w", (3,)),
    }
    tip = {
        "left": poses["tip_left"][:3, 3],
        "right": poses["tip_right"][:3, 3],
        "camera": poses["camera"][:3, 3],
    }
    return ShaftLines(point, direction, rcm, tip)
