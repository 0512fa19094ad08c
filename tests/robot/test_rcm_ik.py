"""RCM-constrained IK: invariants under random motion (checked by Pinocchio FK), camera
reorientation keeps the tips put, the solution is consistent, and the CLI bounds hold."""

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.kinematics.frames import frame_pose, point_line_distance, shaft_lines
from robot.kinematics.loop_closure import closure_residual
from robot.kinematics.model import ACTIVE_JOINTS
from robot.kinematics.workspace import Workspace

WS = Workspace()


def box_point(u):
    return np.asarray(WS.site_centre_w_m) + np.asarray(u) * np.asarray(WS.box_size_m) / 2


def cone_dir(theta_frac, phi):
    t = theta_frac * WS.view_cone_half_angle_rad
    return np.array([np.sin(t) * np.cos(phi), np.sin(t) * np.sin(phi), -np.cos(t)])


def check_invariants(robot, sol, tips, view, depth):
    lines = shaft_lines(robot, sol.q)
    for side in ("left", "right"):
        assert (
            point_line_distance(
                lines.rcm_w[side], lines.shaft_point_w[side], lines.shaft_dir_w[side]
            )
            <= 1e-9
        )
        # the mechanical RCM sits in the port (8 mm from the incision)
        assert abs(np.linalg.norm(lines.rcm_w[side]) - 0.008) <= 1e-12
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


unit = st.floats(-1.0, 1.0)


@settings(max_examples=40, deadline=None)
@given(
    st.tuples(unit, unit, unit),
    st.tuples(unit, unit, unit),
    st.floats(0.0, 1.0),
    st.floats(0.0, 2 * np.pi),
    st.floats(0.02, 0.04),
    st.floats(-0.25, 0.25),
    st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
)
def test_rcm_invariants_hold_everywhere_in_the_workspace(
    robot, solver, ul, ur, th, ph, depth, vroll, roll
):
    tips = (box_point(ul), box_point(ur))
    view = cone_dir(th, ph)
    sol = solver.solve(tips[0], tips[1], view, depth, vroll, roll_rad=roll)
    check_invariants(robot, sol, tips, view, depth)
    assert sol.joint_targets["roll_left"] == pytest.approx(roll[0])


def test_random_motion_keeps_invariants_and_reorienting_the_camera_keeps_tips(robot, solver):
    rng = np.random.default_rng(7)
    tips = (box_point([0.2, -0.1, 0.3]), box_point([-0.4, 0.5, -0.2]))
    previous = None
    for step in range(60):  # a random walk of the camera view with the tips held
        view = cone_dir(rng.uniform(0, 1), rng.uniform(0, 2 * np.pi))
        sol = solver.solve(tips[0], tips[1], view, 0.03, rng.uniform(-0.2, 0.2))
        check_invariants(robot, sol, tips, view, 0.03)
        if previous is not None:
            # the instruments were re-solved (compensation), the tips did not move
            assert not np.allclose(previous.q, sol.q)
        previous = sol
        if step % 10 == 9:  # and move the tips too
            tips = (box_point(rng.uniform(-1, 1, 3)), box_point(rng.uniform(-1, 1, 3)))


def test_solution_names_every_active_joint_and_matches_q(robot, solver):
    sol = solver.solve(
        box_point([0, 0, 0]), box_point([0.5, 0.5, 0]), [0, 0, -1], 0.03, jaw_rad=(0.2, 0.1)
    )
    assert list(sol.joint_targets) == list(ACTIVE_JOINTS)
    for name, value in sol.joint_targets.items():
        assert sol.q[robot.q_index(name)] == value
    assert sol.joint_targets["jaw_left_1"] == sol.joint_targets["jaw_left_2"] == 0.2
    assert sol.diagnostics.platform_condition_number < 10
    assert sol.diagnostics.port_margin_m == pytest.approx(0.0035)


def test_rcm_check_cli_json_meets_the_bounds():
    out = subprocess.run(
        [sys.executable, "-m", "teleop.cli", "rcm-check", "--samples", "50", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    report = json.loads(out.stdout)  # one JSON object, nothing else on stdout
    for key in (
        "samples",
        "ik_success_rate",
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
        "bounds",
    ):
        assert key in report, key
    assert report["samples"] == 50
    # Accuracy bounds must hold; the speed figure is a benchmark (machine load varies).
    accuracy = {k: b for k, b in report["bounds"].items() if k != "ik_solve_us_median"}
    assert all(b["ok"] for b in accuracy.values()), accuracy
    assert report["ik_solve_us"]["median"] > 0
    assert out.returncode == (0 if report["ok"] else 1)
