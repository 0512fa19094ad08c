"""PARA-SILSROB robot: Pinocchio kinematics, MuJoCo scene and simulation, endoscope rendering."""

import os as _os

# Headless by default: MuJoCo reads MUJOCO_GL when it is first imported, so set it before that.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

import importlib as _importlib

from robot.errors import RobotError

# Kinematics exports, imported lazily (Pinocchio loads only when one is used): name -> module.
_KINEMATICS = {
    "ACTIVE_JOINTS": "robot.model",
    "RobotModel": "robot.model",
    "load_model": "robot.model",
    "ParaSilsrobGeometry": "robot.geometry",
    "project_to_constraints": "robot.loop_closure",
    "closure_residual": "robot.loop_closure",
    "PlatformLegs": "robot.platform_ik",
    "platform_fk": "robot.platform_ik",
    "frame_pose": "robot.frames",
    "frame_jacobian": "robot.frames",
    "shaft_lines": "robot.frames",
    "RcmIkSolver": "robot.rcm_ik",
    "RcmIkConfig": "robot.rcm_ik",
    "RcmSolution": "robot.rcm_ik",
    "Workspace": "robot.workspace",
}

# Simulation exports (MuJoCo scene, tissue, rendering), imported lazily too.
_SIMULATION = {
    "BenchConfig": "robot.bench_scene",
    "BenchScene": "robot.bench_scene",
    "VIEWS": "robot.bench_scene",
    "TissueConfig": "robot.tissue",
    "mucosa_texture": "robot.texture",
    "EndoscopeRenderer": "robot.render",
    "Frame": "robot.render",
    "FramePacer": "robot.render",
    "DomainRandomizer": "robot.randomize",
    "RandomizationConfig": "robot.randomize",
    "SceneConfig": "robot.scene",
    "build_scene": "robot.scene",
    "SimConfig": "robot.sim",
    "Simulation": "robot.sim",
    "AsyncEndoscopeRenderer": "robot.sim_async_render",
}


def __getattr__(name: str) -> object:
    module = _KINEMATICS.get(name) or _SIMULATION.get(name)
    if module is not None:
        return getattr(_importlib.import_module(module), name)
    raise AttributeError(f"module 'robot' has no attribute {name!r}")


__all__ = ["RobotError", *_KINEMATICS, *_SIMULATION]
