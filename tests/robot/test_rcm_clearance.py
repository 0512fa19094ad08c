"""Shaft clearance: the closed-form segment distance, and the collision-free workspace."""

import numpy as np
import pytest

from robot.kinematics.clearance import segment_distance, shaft_clearance
from robot.kinematics.rcm_ik import RcmIkSolver
from robot.kinematics.workspace import Workspace


def brute_force(p1, q1, p2, q2, n=2001):
    t = np.linspace(0.0, 1.0, n)
    a = p1 + np.outer(t, q1 - p1)
    b = p2 + np.outer(t, q2 - p2)
    return min(np.linalg.norm(a - b[k], axis=1).min() for k in range(n))


def test_segment_distance_matches_brute_force():
    rng = np.random.default_rng(5)
    for _ in range(20):
        p1, q1, p2, q2 = rng.normal(size=(4, 3))
        assert segment_distance(p1, q1, p2, q2) == pytest.approx(
            brute_force(p1, q1, p2, q2), abs=2e-3
        )
    p, q = np.zeros(3), np.array([1.0, 0, 0])
    assert segment_distance(p, q, np.array([0.5, 1, 0]), np.array([0.5, 2, 0])) == 1.0
    assert segment_distance(p, p, np.array([0, 2.0, 0]), np.array([0, 2.0, 0])) == 2.0
    up = np.array([0.0, 0.0, 3.0])
    assert segment_distance(p, q, p + up, q + up) == 3.0  # parallel


def test_collision_free_workspace_keeps_every_shaft_apart(robot):
    ws = Workspace.collision_free()
    req = ws.sample(np.random.default_rng(11), 150)
    assert (req.tip_left_w[:, 0] <= ws.site_centre_w_m[0]).all()
    assert (req.tip_right_w[:, 0] >= ws.site_centre_w_m[0]).all()
    solver = RcmIkSolver(robot)
    for k in range(len(req.camera_depth_m)):
        sol = solver.solve(
            req.tip_left_w[k],
            req.tip_right_w[k],
            req.view_dir_w[k],
            req.camera_depth_m[k],
            req.view_roll_rad[k],
        )
        assert shaft_clearance(robot, sol.q).min_m >= 0.0


def test_crossed_instruments_are_reported_as_overlap(robot):
    # left tip far right, right tip far left: the shafts cross each other and the camera
    sol = RcmIkSolver(robot).solve([0.03, 0.0, -0.1], [-0.03, 0.0, -0.1], [0, 0, -1], 0.03)
    c = shaft_clearance(robot, sol.q)
    assert c.left_right_m < 0 and c.camera_left_m < 0 and c.camera_right_m < 0
