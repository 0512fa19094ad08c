"""Clamping: workspace box, tissue floor, joint limits and shaft collisions record events."""

import numpy as np
import pytest

from robot.kinematics.clearance import shaft_clearance
from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.kinematics.workspace import Workspace
from teleop.clamp import ClampConfig, SafeSolver
from teleop.errors import ConfigError
from teleop.targets import SlaveTargets

START = SlaveTargets(
    (-0.022, 0.004, -0.11), (0.003, -0.003, -0.119), (0.0, 0.0, -1.0), 0.0, 0.01, (0, 0), (0, 0)
)


@pytest.fixture()
def solver():
    robot = load_model()
    s = SafeSolver(robot, RcmIkSolver(robot), config=ClampConfig())
    s.solve(START)
    return s


def test_a_held_request_is_not_clamped(solver):
    res = solver.solve(START)
    assert res.events == [] and res.targets == START


def test_workspace_and_floor_clamps(solver):
    res = solver.solve(START._replace(tip_left_w=(-0.2, 0.004, -0.11)))
    assert "workspace:left" in res.events and res.targets.tip_left_w[0] >= -0.04 - 1e-12
    deep = solver.solve(START._replace(tip_right_w=(0.003, -0.003, -0.145)))
    assert "floor:right" in deep.events
    assert deep.targets.tip_right_w[2] == pytest.approx(-0.124 + 0.0025 - 0.012)


def test_shaft_collision_is_clamped_so_the_overlap_never_grows(solver):
    # the right tip driven onto the left one: the instrument shafts would meet
    before = solver.last.clearance_min_m
    res, events = None, []
    for x in np.linspace(0.003, -0.03, 12):
        res = solver.solve(START._replace(tip_right_w=(float(x), 0.004, -0.11)))
        events += res.events
    assert any(e.startswith("collision:left_right") for e in events)
    gap = shaft_clearance(solver.robot, res.solution.q).min_m
    assert gap >= min(before, 0.0) - 1e-9 and res.targets.tip_right_w[0] > -0.03


def test_view_cone_and_camera_depth(solver):
    res = solver.solve(START._replace(view_dir_w=(0.0, 0.7, -0.7), camera_depth_m=0.08))
    assert "view_cone" in res.events and "camera_depth" in res.events
    assert res.targets.camera_depth_m == pytest.approx(solver.workspace.camera_depth_max_m)


def test_an_unreachable_start_is_an_error():
    robot = load_model()
    wide = Workspace(box_size_m=(0.8, 0.8, 0.06))  # no box clip: the IK itself must fail
    s = SafeSolver(robot, RcmIkSolver(robot), wide)
    with pytest.raises(ConfigError, match=r"start pose.*joint_limit"):
        s.solve(START._replace(tip_right_w=(0.3, 0.0, -0.119)))
