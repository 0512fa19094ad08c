"""Shaft clearance: the segment distance, the capsules read from the URDF, the per-pair report
along the full shafts (above the port too), and ShaftCollision."""

import numpy as np
import pytest

from robot import ClearanceReport, ShaftCollision, require_clearance, shaft_clearance
from robot.errors import RobotError
from robot.geometry import SITE_CENTRE_W_M
from robot.kinematics.clearance import (
    PAIRS,
    capsule_segments_w,
    segment_distance,
    segment_distances,
    shaft_capsules,
)
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver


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
        assert got[k] == pytest.approx(segment_distance(p1[k], q1[k], p2[k], q2[k]), abs=1e-12)


def test_capsules_come_from_the_urdf_collision_cylinders(robot):
    caps = shaft_capsules(robot)
    assert {c.shaft for c in caps} == {"camera", "left", "right"}
    for c in caps:
        assert c.radius_m > 0 and np.linalg.norm(c.p1_local_m - c.p0_local_m) > 0.05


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
    # Left tip far right, right tip far left, level: the distal sections cross each other.
    ik = RcmIkSolver(robot, RcmIkConfig(min_shaft_clearance_m=None))
    z = SITE_CENTRE_W_M[2]
    sol = ik.solve([0.03, 0.0, z], [-0.03, 0.0, z], [0, 0, -1], 0.01)
    c = shaft_clearance(robot, sol.q)
    assert c.left_right_m < 0 and c.min_pair == "left_right"
    # A deeply inserted camera meets an instrument bent across the view axis.
    sol = ik.solve([0.02, 0.0, z + 0.03], [0.045, 0.0, z], [0, 0, -1], 0.08)
    assert shaft_clearance(robot, sol.q).camera_left_m < 0


def test_parts_above_the_port_count(robot):
    # Yaw leaning the left shaft outwards below the port swings it across the endoscope above
    # the port: the overlap is measured there (z > 0), where the old check never looked.
    ik = RcmIkSolver(robot, RcmIkConfig(min_shaft_clearance_m=None))
    sol = ik.solve([-0.03, 0.0, -0.12], [0.03, 0.0, -0.12], [0, 0, -1], 0.01)
    q = sol.q.copy()
    q[robot.q_index("yaw_left")] = 0.3  # outwards below the port
    assert shaft_clearance(robot, q).camera_left_m < 0
    caps = shaft_capsules(robot)
    ends = capsule_segments_w(robot, q)
    k = next(i for i, c in enumerate(caps) if c.link == "insert_link_left")
    cam = next(i for i, c in enumerate(caps) if c.shaft == "camera")
    # the crossing point: where the two axes come closest lies above the incision plane
    (a0, a1), (b0, b1) = ends[k], ends[cam]
    s = np.linspace(0, 1, 4001)
    pts = a0 + np.outer(s, a1 - a0)
    d = [segment_distance(p, p, b0, b1) for p in pts]
    assert pts[int(np.argmin(d))][2] > 0.0
