"""RCM-constrained IK: invariants under random motion (checked by Pinocchio FK), camera
reorientation keeps the tips put, the solution is consistent, and the CLI bounds hold."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from robot.geometry import GEOMETRY
from robot.kinematics.clearance import SHAFT_CLEARANCE_MIN_M, shaft_clearance
from robot.kinematics.frames import frame_pose, point_line_distance, shaft_lines
from robot.kinematics.loop_closure import closure_residual
from robot.kinematics.model import ACTIVE_JOINTS
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver
from robot.kinematics.workspace import Workspace

WS = Workspace()


def box_point(u):
    return np.asarray(WS.site_centre_w_m) + np.asarray(u) * np.asarray(WS.box_size_m) / 2


def cone_dir(theta_frac, phi):
    t = theta_frac * WS.view_cone_half_angle_rad
    return np.array([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), -np.cos(t)])


def in_posture(tips, view, roll):
    sep, dz = WS.pair_gaps(tips[0], tips[1], view, roll)
    return sep[0] >= WS.tip_separation_min_m and dz[0] <= WS.tip_depth_difference_max_m


def check_invariants(robot, sol, tips, view, depth):
    lines = shaft_lines(robot, sol.q)
    for k, side in enumerate(("left", "right")):
        # the proximal shaft passes through the mechanical RCM the IK placed
        rcm = sol.diagnostics.rcm_w[k]
        assert point_line_distance(rcm, lines.shaft_point_w[side], lines.shaft_dir_w[side]) <= 1e-9
        np.testing.assert_allclose(lines.rcm_w[side], rcm, atol=1e-12)
        # the mechanical RCM sits in the port, rcm_offset_x_m from the incision
        assert abs(np.linalg.norm(rcm) - GEOMETRY.rcm_offset_x_m) <= 1e-12
        # ... in the plane through the incision perpendicular to the view axis
        assert abs(rcm @ view) / np.linalg.norm(view) <= 1e-12
    assert (
        point_line_distance(
            lines.rcm_w["camera"], lines.shaft_point_w["camera"], lines.shaft_dir_w["camera"]
        )
        <= 1e-7
    )
    for side, tip in zip(("left", "right"), tips, strict=True):  # the bound is a distance
        assert np.linalg.norm(lines.tip_w[side] - tip) <= 1e-6, side
    np.testing.assert_allclose(lines.shaft_dir_w["camera"], view / np.linalg.norm(view), atol=1e-12)
    # camera tip `depth` below the incision along the view axis
    np.testing.assert_allclose(
        lines.tip_w["camera"], depth * view / np.linalg.norm(view), atol=1e-12
    )
    assert closure_residual(robot, sol.q).max_m <= 1e-9
    T = frame_pose(robot, sol.q, "platform")
    np.testing.assert_allclose(T, sol.T_world_platform, atol=1e-12)
    assert sol.joint_targets["yaw_left"] == sol.joint_targets["yaw_right"] == 0.0
    assert shaft_clearance(robot, sol.q).min_m >= SHAFT_CLEARANCE_MIN_M
    assert sol.diagnostics.port_margin_m >= 0.0


unit = st.floats(-1.0, 1.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    st.tuples(unit, unit, unit),
    st.tuples(unit, unit, unit),
    st.floats(0.0, 1.0),
    st.floats(0.0, 2 * np.pi),
    st.floats(WS.camera_depth_min_m, WS.camera_depth_max_m),
    st.floats(-WS.view_roll_max_rad, WS.view_roll_max_rad),
    st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
)
def test_rcm_invariants_hold_everywhere_in_the_workspace(
    robot, solver, ul, ur, th, ph, depth, vroll, roll
):
    tips = (box_point(ul), box_point(ur))
    view = cone_dir(th, ph)
    if WS.pair_gaps(tips[0], tips[1], view, vroll)[0][0] < 0:
        tips = tips[::-1]  # the left tip is the one on the image's left
    assume(in_posture(tips, view, vroll))
    sol = solver.solve(tips[0], tips[1], view, depth, vroll, roll_rad=roll)
    check_invariants(robot, sol, tips, view, depth)
    assert sol.joint_targets["roll_left"] == pytest.approx(roll[0])


def test_random_motion_keeps_invariants_and_reorienting_the_camera_keeps_tips(robot, solver):
    rng = np.random.default_rng(7)
    tips = (box_point([-0.4, -0.1, 0.3]), box_point([0.4, 0.5, 0.2]))
    depth = WS.camera_depth_max_m
    previous = None
    for step in range(60):  # a random walk of the camera view with the tips held
        view = cone_dir(rng.uniform(0, 1), rng.uniform(0, 2 * np.pi))
        roll = rng.uniform(-0.2, 0.2)
        if not in_posture(tips, view, roll):
            continue
        sol = solver.solve(tips[0], tips[1], view, depth, roll)
        check_invariants(robot, sol, tips, view, depth)
        if previous is not None:
            # the instruments were re-solved (compensation), the tips did not move
            assert not np.allclose(previous.q, sol.q)
        previous = sol
        if step % 10 == 9:  # and move the tips too
            req = WS.sample(rng, 1)
            tips = (req.tip_left_w[0], req.tip_right_w[0])
    assert previous is not None


def test_roll_turns_the_jaws_and_moves_no_tip(robot, solver):
    tips = (box_point([-0.5, 0.0, 0.0]), box_point([0.5, 0.0, 0.0]))
    a = solver.solve(*tips, [0, 0, -1], 0.01, roll_rad=(0.0, 0.0))
    b = solver.solve(*tips, [0, 0, -1], 0.01, roll_rad=(1.0, -2.0))
    for side in ("tip_left", "tip_right"):
        Ta, Tb = frame_pose(robot, a.q, side), frame_pose(robot, b.q, side)
        np.testing.assert_allclose(Ta[:3, 3], Tb[:3, 3], atol=1e-12)
        np.testing.assert_allclose(Ta[:3, 2], Tb[:3, 2], atol=1e-12)  # same distal axis
        assert not np.allclose(Ta[:3, 0], Tb[:3, 0])  # the jaws turned about it


def test_solution_names_every_active_joint_and_matches_q(robot, solver):
    sol = solver.solve(
        box_point([-0.5, 0, 0]),
        box_point([0.5, 0.5, 0]),
        [0, 0, -1],
        0.01,
        jaw_rad=(0.2, 0.1),
    )
    assert list(sol.joint_targets) == list(ACTIVE_JOINTS)
    for name, value in sol.joint_targets.items():
        assert sol.q[robot.q_index(name)] == value
    assert sol.joint_targets["jaw_left_1"] == sol.joint_targets["jaw_left_2"] == 0.2
    assert sol.diagnostics.platform_condition_number < 10
    # Straight-down view: the RCMs are in the incision plane, the shafts cross it there.
    assert np.abs(sol.diagnostics.rcm_w[:, 2]).max() < 1e-15
    r = GEOMETRY.instrument_shaft_radius_m
    pitch = np.array([sol.joint_targets[f"pitch_{s}"] for s in ("left", "right")])
    expected = GEOMETRY.port_radius_m - GEOMETRY.rcm_offset_x_m - r / np.cos(pitch).min()
    assert sol.diagnostics.port_margin_m == pytest.approx(expected, abs=1e-12)
    assert sol.diagnostics.clearance is None  # the default solver does not check
    checking = RcmIkSolver(robot, RcmIkConfig(min_shaft_clearance_m=SHAFT_CLEARANCE_MIN_M))
    sol = checking.solve(box_point([-0.5, 0, 0]), box_point([0.5, 0.5, 0]), [0, 0, -1], 0.01)
    assert sol.diagnostics.clearance == pytest.approx(shaft_clearance(robot, sol.q), abs=1e-15)


def test_rcm_check_cli_json_meets_the_bounds():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "teleop.cli",
            "rcm-check",
            "--samples",
            "50",
            "--no-boundary",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    report = json.loads(out.stdout)  # one JSON object, nothing else on stdout
    for key in (
        "samples",
        "ik_success_rate",
        "reachable_rate",
        "tips_in_view_rate",
        "rcm_error_left_max_m",
        "rcm_error_left_p99_m",
        "rcm_error_right_max_m",
        "rcm_error_right_p99_m",
        "rcm_error_camera_max_m",
        "rcm_error_camera_p99_m",
        "port_margin_min_m",
        "loop_closure_residual_max_m",
        "fk_ik_roundtrip_max_m",
        "tip_error_max_m",
        "ik_solve_us",
        "shaft_clearance",
        "bounds",
    ):
        assert key in report, key
    for key in ("camera_left_min_m", "camera_right_min_m", "left_right_min_m", "overlap_rate"):
        assert key in report["shaft_clearance"], key
    assert report["samples"] == 50 and report["boundary_samples"] == 0
    # Accuracy bounds must hold; the speed figure is a benchmark (machine load varies).
    accuracy = {k: b for k, b in report["bounds"].items() if k != "ik_solve_us_median"}
    assert all(b["ok"] for b in accuracy.values()), accuracy
    assert report["ik_solve_us"]["median"] > 0
