"""Fixtures shared by the robot tests: the shipped model and an RCM IK solver on it."""

import pytest

from robot.kinematics.model import RobotModel, load_model
from robot.kinematics.rcm_ik import RcmIkSolver


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    """The shipped PARA-SILSROB model (one per test module: its data is scratch space)."""
    return load_model()


@pytest.fixture(scope="module")
def solver(robot: RobotModel) -> RcmIkSolver:
    return RcmIkSolver(robot)
