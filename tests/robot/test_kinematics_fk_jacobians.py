"""Open-tree FK against yourdfpy, and finite-difference checks of every frame Jacobian."""

import numpy as np
import pinocchio as pin
import pytest

from robot.kinematics.frames import KEY_FRAMES, frame_jacobian, frame_pose, frame_poses

TREE_FRAMES = (
    *KEY_FRAMES,
    "platform",
    "shaft_left",
    "insert_link_right",
    "wrist_link_left",
    "jaw_right_2",
    "camera_shaft",
    "leg_end_1",
    "leg_end_4",
    "anchor_3",
    "ucross_5",
)


def random_q(robot, rng, identity_base=False):
    """A random configuration within the joint limits (closures not enforced)."""
    m = robot.model
    q = pin.neutral(m)
    for j in range(2, m.njoints):
        i = m.joints[j].idx_q
        q[i] = rng.uniform(m.lowerPositionLimit[i], m.upperPositionLimit[i])
    if not identity_base:
        q[:3] = rng.uniform(-0.05, 0.05, 3) + np.array([0.0, 0.0, 0.2])
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_pinocchio_fk_equals_yourdfpy_fk(robot):
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(robot.urdf_path))
    rng = np.random.default_rng(1)
    m = robot.model
    for _ in range(5):
        q = random_q(robot, rng)
        cfg = {m.names[j]: float(q[m.joints[j].idx_q]) for j in range(2, m.njoints)}
        urdf.update_cfg(cfg)
        # yourdfpy keeps a floating joint at its origin (identity here), so its poses are
        # relative to the platform for the platform's subtree; compose with the pin pose.
        T_world_platform = frame_pose(robot, q, "platform")
        poses = frame_poses(robot, q, TREE_FRAMES)
        for name in TREE_FRAMES:
            T_yd = urdf.get_transform(name, "world")
            if name in ("leg_end_1", "leg_end_4", "ucross_5"):
                expected = T_yd  # legs hang off the world, not the platform
            else:
                expected = T_world_platform @ T_yd
            np.testing.assert_allclose(poses[name], expected, atol=1e-12, err_msg=name)


def _fd_twist(robot, q, name, k, eps=1e-6):
    """Central difference of frame `name` along tangent direction k: (v_origin, omega) world."""
    dq = np.zeros(robot.model.nv)
    dq[k] = eps
    Tp = frame_pose(robot, pin.integrate(robot.model, q, dq), name)
    Tm = frame_pose(robot, pin.integrate(robot.model, q, -dq), name)
    v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
    dR = Tp[:3, :3] @ Tm[:3, :3].T
    w = pin.log3(dR) / (2 * eps)
    return np.concatenate([v, w])


@pytest.mark.parametrize("name", KEY_FRAMES)
def test_frame_jacobian_matches_finite_differences(robot, name):
    rng = np.random.default_rng(hash(name) % 2**32)
    q = random_q(robot, rng)
    J = frame_jacobian(robot, q, name, "local_world_aligned")
    assert J.shape == (6, robot.model.nv)
    fd = np.column_stack([_fd_twist(robot, q, name, k) for k in range(robot.model.nv)])
    np.testing.assert_allclose(J, fd, atol=1e-7)
    assert np.abs(J).max() > 0.1  # the frame moves: the check is not vacuous
    # The other references are rotations/shifts of the same twist.
    T = frame_pose(robot, q, name)
    J_local = frame_jacobian(robot, q, name, "local")
    np.testing.assert_allclose(T[:3, :3] @ J_local[:3], J[:3], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3] @ J_local[3:], J[3:], atol=1e-12)
    J_world = frame_jacobian(robot, q, name, "world")
    np.testing.assert_allclose(
        J_world[:3] - np.cross(T[:3, 3], J_world[3:], axis=0), J[:3], atol=1e-12
    )
