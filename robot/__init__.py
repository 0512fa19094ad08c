"""PARA-SILSROB robot: Pinocchio kinematics, MuJoCo scene and simulation, endoscope rendering."""

import os as _os

# Headless by default: MuJoCo reads MUJOCO_GL when it is first imported, so set it before that.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from robot.errors import RobotError

__all__ = ["RobotError"]
