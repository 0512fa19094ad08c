"""PARA-SILSROB robot: Pinocchio kinematics, MuJoCo scene and simulation, endoscope rendering."""

import os as _os

# Headless by default: MuJoCo reads MUJOCO_GL when it is first imported, so set it before that.
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

import importlib as _importlib

from robot.errors import ConfigError, RobotError, ShaftCollision

# Kinematics exports, imported lazily (Pinocchio loads only when one is used): name -> module.
_KINEMATICS = {
    "ACTIVE_JOINTS": "robot.kinematics.model",
    "RobotModel": "robot.kinematics.model",
    "load_model": "robot.kinematics.model",
    "ParaSilsrobGeometry": "robot.geometry",
    "project_to_constraints": "robot.kinematics.loop_closure",
    "closure_residual": "robot.kinematics.loop_closure",
    "PlatformLegs": "robot.kinematics.platform",
    "platform_fk": "robot.kinematics.platform",
    "frame_pose": "robot.kinematics.frames",
    "frame_jacobian": "robot.kinematics.frames",
    "shaft_lines": "robot.kinematics.frames",
    "RcmIkSolver": "robot.kinematics.rcm_ik",
    "RcmIkConfig": "robot.kinematics.rcm_ik",
    "RcmSolution": "robot.kinematics.rcm_ik",
    "Workspace": "robot.kinematics.workspace",
    "ClearanceReport": "robot.kinematics.clearance",
    "shaft_clearance": "robot.kinematics.clearance",
    "require_clearance": "robot.kinematics.clearance",
}

# Simulation exports (MuJoCo scene, tissue, rendering), imported lazily too.
_SIMULATION = {
    "BenchConfig": "robot.sim.bench_scene",
    "BenchScene": "robot.sim.bench_scene",
    "VIEWS": "robot.sim.bench_scene",
    "TissueConfig": "robot.sim.tissue",
    "mucosa_texture": "robot.sim.texture",
    "EndoscopeRenderer": "robot.sim.render",
    "Frame": "robot.sim.render",
    "FramePacer": "robot.sim.render",
    "DomainRandomizer": "robot.sim.randomize",
    "RandomizationConfig": "robot.sim.randomize",
    "DATASET_RANDOMIZATION": "robot.sim.randomize",
    "TissueLook": "robot.sim.look",
    "load_look": "robot.sim.look",
    "OpticsConfig": "robot.sim.optics",
    "project_point": "robot.sim.optics",
    "SceneConfig": "robot.sim.scene",
    "build_scene": "robot.sim.scene",
    "SimConfig": "robot.sim.simulation",
    "Simulation": "robot.sim.simulation",
    "AsyncEndoscopeRenderer": "robot.sim.async_render",
}


def __getattr__(name: str) -> object:
    module = _KINEMATICS.get(name) or _SIMULATION.get(name)
    if module is not None:
        return getattr(_importlib.import_module(module), name)
    raise AttributeError(f"module 'robot' has no attribute {name!r}")


__all__ = ["ConfigError", "RobotError", "ShaftCollision", *_KINEMATICS, *_SIMULATION]
