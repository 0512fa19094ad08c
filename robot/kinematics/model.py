"""The PARA-SILSROB Pinocchio model: the URDF tree plus its loop closures as constraint models."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from robot.errors import FrameNotFound, InvalidShape, MalformedUrdf, NonFiniteInput
from robot.geometry import SIDES
from robot.kinematics.closures import LoopClosure, constraint_model, read_loop_closures
from robot.kinematics.urdf_check import check_urdf
from robot.urdf_build import CLOSURES_NAME, URDF_DIR, URDF_NAME

__all__ = [
    "ACTIVE_JOINTS",
    "DEFAULT_CLOSURES",
    "DEFAULT_URDF",
    "MODULE_JOINTS",
    "RobotModel",
    "check_array",
    "check_configuration",
    "load_model",
]

DEFAULT_URDF = URDF_DIR / URDF_NAME
DEFAULT_CLOSURES = URDF_DIR / CLOSURES_NAME

MODULE_JOINTS: tuple[str, ...] = ("yaw", "pitch", "insertion", "wrist", "roll")
"""Each instrument module's joints from the RCM to the jaws, `<name>_<side>`."""

ACTIVE_JOINTS: tuple[str, ...] = (
    *(f"rail_{n}" for n in range(1, 7)),
    "camera_insertion",
    *(f"{j}_{s}" for s in SIDES for j in MODULE_JOINTS),
    *(f"jaw_{s}_{k}" for s in SIDES for k in (1, 2)),
)


@dataclass(eq=False)
class RobotModel:
    """Pinocchio model + data of the open tree, and the loop closures as constraint models.

    Not thread-safe: `data` and the constraint datas are scratch space shared by callers.
    """

    model: pin.Model
    data: pin.Data
    closures: tuple[LoopClosure, ...]
    constraints: tuple[pin.RigidConstraintModel, ...]
    constraint_datas: tuple[pin.RigidConstraintData, ...]
    closure_frame_ids: tuple[tuple[int, int], ...]
    urdf_path: Path
    _frame_names: tuple[str, ...] = field(default=(), repr=False)

    def frame_id(self, name: str) -> int:
        """Index of frame `name` (the link's BODY frame where a joint shares the name, as the
        jaws do); raises FrameNotFound listing the frames."""
        if self.model.existFrame(name, pin.FrameType.BODY):
            return int(self.model.getFrameId(name, pin.FrameType.BODY))
        if not self.model.existFrame(name):
            raise FrameNotFound(name, available=self.frame_names)
        return int(self.model.getFrameId(name))

    def joint_id(self, name: str) -> int:
        """Index of joint `name`; raises FrameNotFound (joints are frames too)."""
        if not self.model.existJointName(name):
            raise FrameNotFound(name, available=list(self.model.names)[1:])
        return int(self.model.getJointId(name))

    def q_index(self, name: str) -> int:
        """Index of a one-dof joint in q."""
        return int(self.model.joints[self.joint_id(name)].idx_q)

    @property
    def frame_names(self) -> tuple[str, ...]:
        return self._frame_names

    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration (platform at the world origin, joints at 0)."""
        return pin.neutral(self.model)


def check_array(value: object, argument: str, shape: tuple[int, ...]) -> np.ndarray:
    """`value` as a finite float array of `shape`; raises InvalidShape / NonFiniteInput."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise InvalidShape(argument, arr.shape, shape)
    if not np.isfinite(arr).all():
        raise NonFiniteInput(argument, arr)
    return arr


def check_configuration(robot: RobotModel, q: np.ndarray, argument: str = "q") -> np.ndarray:
    """q as a float array of shape (nq,), finite; raises InvalidShape / NonFiniteInput."""
    return check_array(q, argument, (robot.model.nq,))


def load_model(
    urdf_path: Path | str = DEFAULT_URDF, closures_path: Path | str = DEFAULT_CLOSURES
) -> RobotModel:
    """Load the URDF into Pinocchio and the loop closures as `pin.RigidConstraintModel`s.

    Raises MalformedUrdf if the URDF cannot be parsed or holds values that make no sense
    (robot.kinematics.urdf_check), FrameNotFound if a closure names a frame the URDF lacks.
    """
    urdf_path = Path(urdf_path)
    if not urdf_path.is_file():
        raise MalformedUrdf(str(urdf_path), "no such file")
    check_urdf(urdf_path)  # what urdfdom would report on stderr only, or load silently
    try:
        model = pin.buildModelFromUrdf(str(urdf_path))
    except (RuntimeError, ValueError) as exc:
        raise MalformedUrdf(str(urdf_path), f"Pinocchio cannot parse it: {exc}") from exc
    names = tuple(f.name for f in model.frames)
    if model.njoints < 2:
        raise MalformedUrdf(str(urdf_path), "the model has no joints")
    closures = tuple(read_loop_closures(Path(closures_path)))
    ids, cms = [], []
    for c in closures:
        for frame in (c.frame_a, c.frame_b):
            if not model.existFrame(frame, pin.FrameType.BODY):
                raise FrameNotFound(
                    frame, available=names, where=f"{closures_path}: closure {c.name!r}"
                )
        fa, fb = (
            model.getFrameId(c.frame_a, pin.FrameType.BODY),
            model.getFrameId(c.frame_b, pin.FrameType.BODY),
        )
        ids.append((int(fa), int(fb)))
        cms.append(constraint_model(model, model.frames[fa], model.frames[fb], c.name))
    data = model.createData()
    return RobotModel(
        model=model,
        data=data,
        closures=closures,
        constraints=tuple(cms),
        constraint_datas=tuple(cm.createData() for cm in cms),
        closure_frame_ids=tuple(ids),
        urdf_path=urdf_path,
        _frame_names=names,
    )
