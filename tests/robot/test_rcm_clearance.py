"""Shaft clearance: the segment distance, the capsules read from the URDF, the per-pair report
along the full shafts (above the port too), and ShaftCollision."""

import numpy as np
import pytest

from robot import ClearanceReport, ShaftCollision, require_clearance, shaft_clearance
from robot.errors import RobotError
from robot.kinematics.clearance import (
    PAIRS,
    segment_distance,
    segment_distances,
    shaft_capsules,
)
from robot.kinematics.rcm_ik import RcmIkSolver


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
    assert segment_distance(p, q, np.array([3.0, 1, 0]), np.array([3.0, 1, 0])) == pytest.approx(
        np.sqrt(5.0)
    )
    up = np.array([0.0, 0.0, 3.0])
    assert segment_distance(p, q, p + up, q + up) == 3.0  # parallel
    assert segment_distance(p, q, p + up + 2 * q, q + up + 2 * q) == pytest.approx(np.sqrt(10.0))


def test_batched_distances_equal_one_by_one():
    rng = np.random.default_rng(6)
    p1, q1, p2, q2 = rng.normal(size=(4, 50, 3))
    q1[:5] = p1[:5]  # degenerate segments in the batch
    q2[3:8] = p2[3:8]
    got = segment_distances(p1, q1, p2, q2)
    for k in range(50):
        assert got[k] == pytest.approx(brute_force(p1[k], q1[k], p2[k], q2[k], n=401), abs=6e-3)
        assert got[k] == segment_distance(p1[k], q1[k], p2[k], q2[k])


def test_capsules_come_from_the_urdf_collision_cylinders(robot):
    caps = shaft_capsules(robot)
    assert {c.shaft for c in caps} == {"camera", "left", "right"}
    for c in caps:
        assert c.radius_m > 0 and np.linalg.norm(c.p1_local_m - c.p0_local_m) > 0.1


def test_report_names_the_pairs_and_the_smallest(robot):
    rep = ClearanceReport(0.003, -0.001, 0.002)
    assert rep.min_m == -0.001 and rep.min_pair == "camera_right"
    assert rep.as_dict() == dict(zip(PAIRS, (0.003, -0.001, 0.002), strict=True))
    with pytest.raises(ShaftCollision) as info:
        require_clearance(rep, 0.0005)
    err = info.value
    assert isinstance(err, RobotError)
    assert err.pair == "camera_right" and err.distance_m == -0.001 and err.required_m == 0.0005
    assert "camera_right" in str(err) and "-1.000 mm" in str(err) and "left_right" in str(err)
    require_clearance(ClearanceReport(0.003, 0.001, 0.002), 0.0005)  # no error


def test_crossed_instruments_are_reported_as_overlap(robot):
    # left tip far right, right tip far left: the shafts cross each other and the camera
    sol = RcmIkSolver(robot).solve([0.03, 0.0, -0.1], [-0.03, 0.0, -0.1], [0, 0, -1], 0.03)
    c = shaft_clearance(robot, sol.q)
    assert c.left_right_m < 0 and c.camera_left_m < 0 and c.camera_right_m < 0
