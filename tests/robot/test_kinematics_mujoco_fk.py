"""MuJoCo (compiling the same URDF) and Pinocchio agree on every body pose, for a solved,
closed configuration: the names and conventions the simulation relies on."""

import mujoco
import numpy as np

from robot.kinematics.frames import frame_poses
from robot.kinematics.rcm_ik import RcmIkSolver


def to_mujoco_qpos(robot, mj_model, q):
    """Pinocchio q -> MuJoCo qpos, joint by joint (free joint quaternion xyzw -> wxyz)."""
    qpos = np.zeros(mj_model.nq)
    m = robot.model
    for j in range(1, m.njoints):
        adr = mj_model.joint(m.names[j]).qposadr[0]
        iq = m.joints[j].idx_q
        if m.joints[j].nq == 7:
            x, y, z, qx, qy, qz, qw = q[iq : iq + 7]
            qpos[adr : adr + 7] = (x, y, z, qw, qx, qy, qz)
        else:
            qpos[adr] = q[iq]
    return qpos


def test_mujoco_body_poses_equal_pinocchio_frames(robot):
    mj_model = mujoco.MjModel.from_xml_path(str(robot.urdf_path))
    mj_data = mujoco.MjData(mj_model)
    sol = RcmIkSolver(robot).solve(
        [-0.02, -0.01, -0.115],
        [0.015, 0.02, -0.13],
        [0.1, -0.05, -1.0],
        0.01,
        0.1,
        roll_rad=(0.3, -0.4),
        jaw_rad=(0.2, 0.3),
    )
    mj_data.qpos[:] = to_mujoco_qpos(robot, mj_model, sol.q)
    mujoco.mj_kinematics(mj_model, mj_data)
    names = [mj_model.body(i).name for i in range(1, mj_model.nbody)]
    poses = frame_poses(robot, sol.q, tuple(names))
    for i, name in enumerate(names, start=1):
        np.testing.assert_allclose(mj_data.xpos[i], poses[name][:3, 3], atol=1e-9, err_msg=name)
        np.testing.assert_allclose(
            mj_data.xmat[i].reshape(3, 3), poses[name][:3, :3], atol=1e-9, err_msg=name
        )
    # The closed loops close in MuJoCo too: each leg end meets its anchor.
    for n in range(1, 7):
        gap = mj_data.body(f"leg_end_{n}").xpos - mj_data.body(f"anchor_{n}").xpos
        assert np.linalg.norm(gap) < 1e-9
