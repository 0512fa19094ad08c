"""Loop closures of the parallel platform at a configuration: the closure residual and the
projection of any configuration onto the constraint manifold (the closure list itself and its
constraint models: `robot.kinematics.closures`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from robot.errors import ConvergenceFailure
from robot.kinematics.closures import LoopClosure, read_loop_closures
from robot.kinematics.model import RobotModel, check_configuration

__all__ = [
    "ClosureResidual",
    "LoopClosure",
    "ProjectionResult",
    "closure_residual",
    "project_to_constraints",
    "read_loop_closures",
]


class ClosureResidual(NamedTuple):
    """Closure errors at a configuration: per closure, world position of b minus a [m]."""

    per_closure_m: np.ndarray  # (n, 3)
    max_m: float  # largest closure distance [m]


class ProjectionResult(NamedTuple):
    """A configuration projected onto the constraint manifold."""

    q: np.ndarray
    residual_m: float  # largest closure distance after projection [m]
    iterations: int


def closure_residual(robot: RobotModel, q: np.ndarray) -> ClosureResidual:
    """Closure errors at q, read from the Pinocchio constraint data (`cm.calc`, then `oMc`)."""
    q = check_configuration(robot, q)  # a NaN q gave a NaN residual, a short one pin's error
    pin.forwardKinematics(robot.model, robot.data, q)
    rows = np.empty((len(robot.constraints), 3))
    for k, (cm, cd) in enumerate(zip(robot.constraints, robot.constraint_datas, strict=True)):
        cm.calc(robot.model, robot.data, cd)
        rows[k] = cd.oMc2.translation - cd.oMc1.translation
    return ClosureResidual(rows, float(np.sqrt((rows**2).sum(axis=1)).max()))


def _residual_and_jacobian(robot: RobotModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked world residual (b - a) and its Jacobian (3n x nv) from frame Jacobians."""
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    n = len(robot.closure_frame_ids)
    r = np.empty(3 * n)
    jac = np.empty((3 * n, model.nv))
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k, (fa, fb) in enumerate(robot.closure_frame_ids):
        r[3 * k : 3 * k + 3] = data.oMf[fb].translation - data.oMf[fa].translation
        jac[3 * k : 3 * k + 3] = (
            pin.getFrameJacobian(model, data, fb, lwa)[:3]
            - pin.getFrameJacobian(model, data, fa, lwa)[:3]
        )
    return r, jac


def project_to_constraints(
    robot: RobotModel,
    q: np.ndarray,
    *,
    tolerance_m: float = 1e-12,
    max_iterations: int = 50,
    damping: float = 1e-10,
    fixed_joints: tuple[str, ...] = (),
) -> ProjectionResult:
    """Project q onto the loop-closure manifold by damped Gauss-Newton (minimum-norm steps).

    `fixed_joints` (names) keep their values (e.g. the rails, for forward kinematics).
    Raises ConvergenceFailure if the residual stays above `tolerance_m` [m] (then q is
    not on the manifold: the platform cannot be assembled there).
    """
    q = check_configuration(robot, q, "q").copy()
    free = np.ones(robot.model.nv, dtype=bool)
    for name in fixed_joints:
        j = robot.model.joints[robot.joint_id(name)]
        free[j.idx_v : j.idx_v + j.nv] = False
    residual = math.inf
    for it in range(max_iterations + 1):
        r, jac = _residual_and_jacobian(robot, q)
        residual = float(np.sqrt((r.reshape(-1, 3) ** 2).sum(axis=1)).max())
        if residual <= tolerance_m:
            return ProjectionResult(q, residual, it)
        if it == max_iterations:
            break
        jf = jac[:, free]
        step = jf.T @ np.linalg.solve(jf @ jf.T + damping * np.eye(len(r)), -r)
        dq = np.zeros(robot.model.nv)
        dq[free] = step
        q = pin.integrate(robot.model, q, dq)
    raise ConvergenceFailure("loop-closure projection", residual, tolerance_m, max_iterations)
