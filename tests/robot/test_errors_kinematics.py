"""Each kinematics error type on bad input: malformed URDF, unknown frame, target outside the
workspace, joint limits, singular poses, NaN input, bad shapes; the CLI turns them into exit 2."""

import math
import subprocess
import sys

import numpy as np
import pytest

from robot.errors import (
    ConvergenceFailure,
    FrameNotFound,
    InvalidArgument,
    InvalidGeometry,
    InvalidShape,
    JointLimitExceeded,
    MalformedUrdf,
    NonFiniteInput,
    RobotError,
    ShaftCollision,
    SingularConfiguration,
    TargetOutOfWorkspace,
)
from robot.geometry import SITE_CENTRE_W_M, ParaSilsrobGeometry
from robot.kinematics.frames import frame_jacobian, frame_pose
from robot.kinematics.loop_closure import project_to_constraints
from robot.kinematics.model import DEFAULT_CLOSURES, DEFAULT_URDF, load_model
from robot.kinematics.platform import PlatformLegs, platform_fk
from robot.kinematics.rcm_ik import RcmIkConfig, RcmIkSolver
from robot.kinematics.workspace import Workspace

CENTRE = np.array(SITE_CENTRE_W_M)
LEFT, RIGHT = (
    CENTRE - np.array([0.015, 0, 0]),
    CENTRE + np.array([0.015, 0, 0]),
)  # a pair in the workspace


def test_every_error_is_a_robot_error():
    for cls in (
        ConvergenceFailure,
        FrameNotFound,
        InvalidArgument,
        InvalidGeometry,
        InvalidShape,
        JointLimitExceeded,
        MalformedUrdf,
        NonFiniteInput,
        ShaftCollision,
        SingularConfiguration,
        TargetOutOfWorkspace,
    ):
        assert issubclass(cls, RobotError)


def test_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")  # truncated XML
    with pytest.raises(MalformedUrdf) as info:
        load_model(bad)
    assert info.value.path == str(bad)
    with pytest.raises(MalformedUrdf, match="no such file"):
        load_model(tmp_path / "missing.urdf")
    with pytest.raises(MalformedUrdf, match="not well-formed XML"):  # the reason, not only
        load_model(bad)  # "does not contain a valid URDF model" (urdfdom's is on stderr)


@pytest.mark.parametrize(
    ("edit", "says"),
    [
        (('lower="0.45" upper="0.85"', 'lower="0.85" upper="0.45"'), "lower <= upper"),
        (('lower="0.45" upper="0.85"', 'lower="nan" upper="0.85"'), "lower <= upper"),
        (('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>'), "not all 0"),
        (('<mass value="5"/>', '<mass value="-5"/>'), "mass"),
        (('<mass value="5"/>', '<mass value="nan"/>'), "mass"),  # urdfdom dropped it to 0
        (("<robot ", "<robt "), "not well-formed"),
        (
            (
                '<mass value="5"/>',
                '<mass value="5"/></inertial><visual><geometry>'
                '<mesh filename="missing.stl"/></geometry></visual><inertial>',
            ),
            "missing.stl",
        ),
    ],
)
def test_a_urdf_with_values_that_make_no_sense_is_refused(tmp_path, edit, says):
    """Each loaded silently before (or failed with urdfdom's one sentence)."""
    _refused(tmp_path, edit, says)


def test_a_limit_without_lower_is_the_spec_s_default_not_an_error(tmp_path):
    """lower and upper are optional in a URDF limit (0 by default): still loaded."""
    text = DEFAULT_URDF.read_text().replace('lower="-1.0471975512" ', "", 1)
    ok = tmp_path / "ok.urdf"
    ok.write_text(text)
    assert load_model(ok).model.njoints > 2


def _refused(tmp_path, edit, says):
    old, new = edit
    text = DEFAULT_URDF.read_text()
    assert old in text
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace(old, new, 1))
    with pytest.raises(MalformedUrdf, match=says) as info:
        load_model(bad)
    assert info.value.path == str(bad)


def test_malformed_loop_closure_file(tmp_path):
    bad = tmp_path / "closures.toml"
    bad.write_text('[[closure]]\nname = "s1"\ntype = "hinge"\nframe_a = "a"\nframe_b = "b"\n')
    with pytest.raises(MalformedUrdf, match="valid types"):
        load_model(DEFAULT_URDF, bad)
    one = 'name = "s1"\ntype = "point"\nframe_a = "a"\nframe_b = "b"\n'
    for text, says in (
        ("closure = [1, 2]\n", "not a \\[\\[closure\\]\\] table"),
        ('[[closure]]\nname = "s1"\ntype = "point"\nframe_a = 7\nframe_b = "b"\n', "strings"),
        ('[[closure]]\nname = "s1"\ntype = "point"\nframe_a = "a"\nframe_b = "a"\n', "itself"),
        (f"[[closure]]\n{one}[[closure]]\n{one}", "twice"),
    ):
        bad.write_text(text)
        with pytest.raises(MalformedUrdf, match=says):
            load_model(DEFAULT_URDF, bad)


def test_missing_loop_closure_frame_lists_the_frames(tmp_path):
    text = DEFAULT_CLOSURES.read_text().replace('"anchor_3"', '"anchor_33"')
    path = tmp_path / "closures.toml"
    path.write_text(text)
    with pytest.raises(FrameNotFound) as info:
        load_model(DEFAULT_URDF, path)
    assert info.value.name == "anchor_33"
    assert str(path) in str(info.value) and "closure" in str(info.value)  # which file asks
    assert "anchor_3" in info.value.available and "tip_left" in info.value.available


def test_urdf_without_the_platform_structure(tmp_path):
    text = DEFAULT_URDF.read_text().replace('type="floating"', 'type="fixed"')
    path = tmp_path / "fixed_platform.urdf"
    path.write_text(text)
    with pytest.raises(MalformedUrdf, match="platform_free"):
        PlatformLegs.from_model(load_model(path))


def test_unknown_frame(robot):
    with pytest.raises(FrameNotFound, match="tip_lft") as info:
        frame_pose(robot, robot.neutral(), "tip_lft")
    assert "tip_left" in info.value.available
    with pytest.raises(FrameNotFound):
        frame_jacobian(robot, robot.neutral(), "nope")


def test_unknown_jacobian_reference_lists_the_valid_ones(robot):
    with pytest.raises(InvalidArgument, match="local_world_aligned") as info:
        frame_jacobian(robot, robot.neutral(), "tip_left", reference="global")
    assert info.value.argument == "reference" and info.value.value == "global"


def test_projection_that_cannot_converge_says_by_how_much(robot):
    # The neutral configuration is far from assembled: two Gauss-Newton steps are not enough.
    with pytest.raises(ConvergenceFailure) as info:
        project_to_constraints(robot, robot.neutral(), max_iterations=2)
    err = info.value
    assert err.iterations == 2 and err.tolerance == 1e-12 and err.residual > err.tolerance


def test_nan_and_shape_input(robot, solver):
    q = robot.neutral()
    q[5] = math.nan
    with pytest.raises(NonFiniteInput):
        frame_pose(robot, q, "tip_left")
    with pytest.raises(InvalidShape):
        frame_pose(robot, np.zeros(3), "tip_left")
    with pytest.raises(NonFiniteInput) as info:
        solver.solve([math.nan, 0, -0.1], RIGHT, [0, 0, -1])
    assert info.value.argument == "tip_left_w"
    with pytest.raises(NonFiniteInput):
        solver.solve(LEFT, RIGHT, [0, 0, -1], camera_depth_m=math.inf)
    for left, right, bad in (
        ([0.0, 0.0], CENTRE, "tip_left_w"),  # ragged pair
        (CENTRE, [0.0, 0.0, -0.1, 1.0], "tip_right_w"),
        ([0.0, 0.0], [0.0, 0.0], "tip_left_w"),
    ):
        with pytest.raises(InvalidShape) as info:
            solver.solve(left, right, [0, 0, -1])
        assert info.value.argument == bad and info.value.expected == (3,)
    with pytest.raises(NonFiniteInput):
        solver.legs.ik(np.full((4, 4), math.nan))
    with pytest.raises(NonFiniteInput):
        platform_fk(solver.legs, [0.7, 0.7, math.nan, 0.7, 0.7, 0.7])
    with pytest.raises(NonFiniteInput):
        project_to_constraints(robot, q)


def test_nan_and_shape_input_of_the_other_public_functions(robot, solver):
    """Each returned NaN or raised a dependency's error (pinocchio, TypeError, IndexError)."""
    from robot.kinematics.frames import shaft_lines
    from robot.kinematics.loop_closure import closure_residual

    good = solver.solve(LEFT, RIGHT, [0, 0, -1]).q
    q = good.copy()
    q[5] = math.nan
    with pytest.raises(NonFiniteInput):
        closure_residual(robot, q)
    with pytest.raises(InvalidShape):
        closure_residual(robot, good[:3])
    with pytest.raises(NonFiniteInput, match="view_roll_rad"):
        solver.platform_pose([0, 0, -1], math.nan)
    with pytest.raises(NonFiniteInput, match="incision_w"):
        shaft_lines(robot, good, [math.nan, 0, 0])
    with pytest.raises(InvalidShape, match="incision_w"):
        shaft_lines(robot, good, [0, 0])
    for name in ("roll_rad", "jaw_rad"):
        with pytest.raises(InvalidShape, match=name):
            solver.solve(LEFT, RIGHT, [0, 0, -1], **{name: 0.3})
    with pytest.raises(InvalidShape):
        platform_fk(solver.legs, good[solver.legs.q_idx_rail], q_guess=good[:10])
    assert closure_residual(robot, good).max_m < 1e-9  # the valid call unchanged


def test_target_outside_the_workspace(solver):
    ws = Workspace()
    with pytest.raises(TargetOutOfWorkspace) as info:
        ws.check_target(CENTRE + np.array([0.0, ws.box_size_m[1] / 2 + 0.02, 0.0]), "tip_left")
    assert info.value.excess == pytest.approx(0.02)
    Workspace().check_target(CENTRE)  # inside: no error
    with pytest.raises(TargetOutOfWorkspace, match="into the patient"):
        solver.solve(LEFT, RIGHT, [0.0, 0.0, 1.0])
    with pytest.raises(TargetOutOfWorkspace, match="non-zero"):
        solver.solve(LEFT, RIGHT, [0.0, 0.0, 0.0])
    ws.check_pair(LEFT, RIGHT, [0, 0, -1])  # a pair in the working posture: no error
    with pytest.raises(TargetOutOfWorkspace, match="left of the right tip") as info:
        ws.check_pair(RIGHT, LEFT, [0, 0, -1])
    assert info.value.excess == pytest.approx(0.05)
    with pytest.raises(TargetOutOfWorkspace, match="depths along the optical axis") as info:
        dz = np.array([0, 0, 0.015])
        ws.check_pair(LEFT + dz, RIGHT - dz, [0, 0, -1])
    assert info.value.excess == pytest.approx(0.01)
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.2]  # platform 500 mm sideways: the far legs cannot reach
    with pytest.raises(TargetOutOfWorkspace, match="cannot reach") as info:
        solver.legs.ik(T)
    assert info.value.excess > 0


@pytest.mark.parametrize(
    ("tip", "joint"),
    [
        ([0.0, 0.0, -0.32], "insertion_left"),  # too deep: 320 mm > 200 mm + the wrist
        ([-0.011, 0.0, -0.05], "insertion_left"),  # too shallow: the wrist above the RCM
        ([0.0, 0.0, 0.05], "pitch_left"),  # above the port: shaft would point up
        ([-0.011, 0.15, -0.12], "pitch_left"),  # 51 deg sideways
        ([-0.1, 0.0, -0.12], "wrist_left"),  # 89 mm out: a 70 deg bend
        ([0.2, 0.0, -0.12], "wrist_left"),  # out of the wrist's reach (> 90 deg)
    ],
)
def test_instrument_joint_limits_name_the_joint_and_the_excess(solver, tip, joint):
    with pytest.raises(JointLimitExceeded) as info:
        solver.solve(tip, RIGHT, [0, 0, -1])
    err = info.value
    assert err.joint == joint
    assert err.excess > 0 and err.excess == pytest.approx(abs(err.value - err.limit))


@pytest.mark.parametrize(
    "R",
    [
        np.diag([1.001, 1.0, 1.0]),  # scaled
        np.diag([1.0, 1.0, -1.0]),  # mirrored: orthonormal, det -1
        np.eye(3) + np.eye(3, k=1) * 0.01,  # sheared
    ],
)
def test_platform_pose_that_is_not_rigid_is_refused(solver, R):
    T = np.eye(4)
    T[:3, :3], T[2, 3] = R, 0.25
    with pytest.raises(InvalidArgument, match="rigid") as info:
        solver.legs.ik(T)
    assert info.value.argument == "T_world_platform"
    T = np.eye(4)
    T[3, 0], T[2, 3] = 0.5, 0.25  # not homogeneous
    with pytest.raises(InvalidArgument, match="last row"):
        solver.legs.ik(T)


@pytest.mark.parametrize("s", [0.3614123902892886, 0.3614123902892885, 0.36141239028928857])
def test_a_pose_at_the_edge_of_a_legs_reach_is_an_error_of_the_ik(solver, s):
    """Poses a rounding error apart at the edge of leg 5's reach (its leg square to its rail):
    each is refused as out of reach or out of the rail's limits, never a ZeroDivisionError or
    numpy's LinAlgError (the eigenvalues of an infinite Jacobian, before)."""
    u = np.array([0.3, 0.7, 0.0]) / np.linalg.norm([0.3, 0.7, 0.0])
    T = np.eye(4)
    T[:3, 3] = np.array([0.0, 0.0, 0.2]) + s * u
    with pytest.raises((TargetOutOfWorkspace, JointLimitExceeded)):
        solver.legs.ik(T)
    try:
        sol = solver.legs.ik(T, check=False)
    except TargetOutOfWorkspace:
        return
    assert sol.condition_number >= 1.0  # inf when the leg is square to its rail


def test_camera_and_platform_limits(solver):
    with pytest.raises(JointLimitExceeded) as info:
        solver.solve(LEFT, RIGHT, [0, 0, -1], camera_depth_m=0.2)
    assert info.value.joint == "camera_insertion"
    assert info.value.excess == pytest.approx(0.2 + 0.05 - 0.15)
    T = np.eye(4)
    T[2, 3] = 0.35  # platform 150 mm up: sliders at 900 mm > 850 mm
    with pytest.raises(JointLimitExceeded) as info:
        solver.legs.ik(T)
    assert info.value.joint.startswith("rail_")
    assert info.value.excess == pytest.approx(0.9005092 - 0.85, abs=1e-6)
    T = np.eye(4)
    T[:3, 3] = [-0.31, 0.0, 0.25]  # 310 mm sideways: legs 1 and 2 tilt 61.5 deg
    with pytest.raises(JointLimitExceeded) as info:
        solver.legs.ik(T)
    assert info.value.joint == "ujoint_1_b"
    assert info.value.excess == pytest.approx(np.radians(1.5), abs=np.radians(0.1))
    with pytest.raises(JointLimitExceeded, match="rail_2"):
        platform_fk(solver.legs, [0.7, 0.9, 0.7, 0.7, 0.7, 0.7])


def test_near_singular_platform_is_detected(robot):
    strict = RcmIkSolver(robot, RcmIkConfig(condition_limit=4.0))  # nominal is 4.24
    with pytest.raises(SingularConfiguration) as info:
        strict.solve(LEFT, RIGHT, [0, 0, -1])
    assert info.value.condition_number > 4.0


def test_invalid_configs():
    with pytest.raises(InvalidGeometry):
        ParaSilsrobGeometry(leg_length_m=-1.0)
    with pytest.raises(InvalidGeometry):
        Workspace(box_size_m=(0.06, 0.0, 0.04))
    with pytest.raises(InvalidGeometry):
        RcmIkConfig(port_radius_m=math.nan)
    with pytest.raises(InvalidGeometry, match="camera_depth_default_m"):
        RcmIkConfig(camera_depth_default_m=math.inf)
    with pytest.raises(InvalidGeometry, match="view_roll_max_rad"):
        Workspace(view_roll_max_rad=-0.1)
    with pytest.raises(InvalidGeometry, match="site_centre_w_m"):
        Workspace(site_centre_w_m=(0.0, math.nan, -0.1))
    with pytest.raises(InvalidGeometry, match="tip_separation_min_m"):
        Workspace(tip_separation_min_m=-0.01)
    with pytest.raises(InvalidGeometry, match="min_shaft_clearance_m"):
        RcmIkConfig(min_shaft_clearance_m=math.nan)
    with pytest.raises(InvalidGeometry, match="rcm_offset_x_m"):
        ParaSilsrobGeometry(rcm_offset_x_m=0.007)  # the shafts would meet in the port
    with pytest.raises(InvalidGeometry, match="wrist_to_tip_m"):
        ParaSilsrobGeometry(wrist_to_tip_m=0.01)


def test_colliding_targets_are_rejected_naming_the_pair(robot, solver):
    checking = RcmIkSolver(robot, RcmIkConfig(min_shaft_clearance_m=0.0005))
    checking.solve(LEFT, RIGHT, [0, 0, -1])  # apart: no error
    solver.solve(RIGHT, LEFT, [0, 0, -1])  # the default solver does not check
    with pytest.raises(ShaftCollision) as info:  # tips swapped: the distal sections cross
        checking.solve(RIGHT, LEFT, [0, 0, -1])
    err = info.value
    assert err.pair in ("camera_left", "camera_right", "left_right")
    assert err.distance_m < err.required_m == 0.0005
    assert err.pair in str(err)


@pytest.mark.parametrize(("flag", "value"), [("--samples", "0"), ("--seed", "-1")])
def test_cli_user_error_exits_2_with_one_line(flag, value):
    args = ["--samples", "2", flag, value] if flag != "--samples" else [flag, value]
    out = subprocess.run(
        [sys.executable, "-m", "teleop.cli", "rcm-check", *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1 and flag in out.stderr
