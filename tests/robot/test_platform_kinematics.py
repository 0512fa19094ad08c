"""Parallel platform: closed-form IK vs the Pinocchio closures, Newton FK round trips,
projection onto the constraint manifold, and the platform Jacobian by finite differences."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.kinematics.loop_closure import closure_residual, project_to_constraints
from robot.kinematics.platform import PlatformLegs, platform_fk, pose_to_xyzquat


@pytest.fixture(scope="module")
def legs(robot):
    return PlatformLegs.from_model(robot)


def pose(rotvec, offset_m):
    T = np.eye(4)
    T[:3, :3] = pin.exp3(np.asarray(rotvec, dtype=float))
    T[:3, 3] = np.array([0.0, 0.0, 0.2]) + offset_m
    return T


def anchors_w(legs, T):
    return legs.anchor_p @ T[:3, :3].T + T[:3, 3]


def test_nominal_pose_is_well_conditioned_and_mid_travel(legs):
    sol = legs.ik(pose([0, 0, 0], [0, 0, 0]))
    np.testing.assert_allclose(sol.rails_m, 0.7505092, atol=1e-6)
    assert sol.condition_number < 5.0
    assert np.abs(sol.ujoint_a_rad).max() < 0.5 and np.abs(sol.ujoint_b_rad).max() < 0.5


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-0.25, 0.25), min_size=3, max_size=3),
    st.lists(st.floats(-0.03, 0.03), min_size=3, max_size=3),
)
def test_closed_form_ik_closes_the_pinocchio_loops_and_round_trips(robot, legs, rv, dp):
    T = pose(rv, dp)
    sol = legs.ik(T)
    q = robot.neutral()
    legs.write_q(q, T, sol)
    assert closure_residual(robot, q).max_m <= 1e-12
    fk = platform_fk(legs, sol.rails_m)
    assert fk.residual_m <= 1e-12
    err = np.sqrt(
        ((anchors_w(legs, fk.T_world_platform) - anchors_w(legs, T)) ** 2).sum(axis=1)
    ).max()
    assert err <= 1e-9
    # The U angles Newton found are the closed-form ones.
    np.testing.assert_allclose(fk.q[legs.q_idx_ua], sol.ujoint_a_rad, atol=1e-9)
    np.testing.assert_allclose(fk.q[legs.q_idx_ub], sol.ujoint_b_rad, atol=1e-9)


def test_rail_jacobian_matches_finite_differences(legs):
    T = pose([0.1, -0.15, 0.05], [0.01, -0.02, 0.01])
    sol = legs.ik(T)
    eps = 1e-6
    fd = np.empty((6, 6))
    for k in range(6):
        twist = np.zeros(6)
        twist[k] = eps
        Tp, Tm = T.copy(), T.copy()
        # World-aligned twist at the platform origin: p += v dt, R = exp(w dt) R.
        Tp[:3, 3] += twist[:3]
        Tm[:3, 3] -= twist[:3]
        Tp[:3, :3] = pin.exp3(twist[3:]) @ T[:3, :3]
        Tm[:3, :3] = pin.exp3(-twist[3:]) @ T[:3, :3]
        fd[:, k] = (legs.ik(Tp).rails_m - legs.ik(Tm).rails_m) / (2 * eps)
    np.testing.assert_allclose(sol.rail_jacobian, fd, atol=1e-7)


def test_projection_brings_a_perturbed_configuration_onto_the_manifold(robot, legs):
    rng = np.random.default_rng(3)
    T = pose([0.05, 0.1, -0.1], [0.0, 0.01, 0.0])
    q = robot.neutral()
    legs.write_q(q, T, legs.ik(T))
    q_bad = pin.integrate(robot.model, q, rng.normal(scale=0.01, size=robot.model.nv))
    before = closure_residual(robot, q_bad).max_m
    assert before > 1e-3
    res = project_to_constraints(robot, q_bad)
    assert res.residual_m <= 1e-12
    assert closure_residual(robot, res.q).max_m <= 1e-12
    assert res.iterations > 0


def test_xyzquat_matches_pinocchio(legs):
    for rv in ([0, 0, 0], [3.1, 0, 0], [0, 3.0, 0.1], [0.2, -0.3, 2.9], [1, 1, 1]):
        T = pose(rv, [0.01, 0.02, 0.03])
        np.testing.assert_allclose(pin.XYZQUATToSE3(pose_to_xyzquat(T)).homogeneous, T, atol=1e-12)


def test_constraint_models_agree_with_the_frame_pairs(robot, legs):
    """The RigidConstraintModels join the right frames: c1Mc2 distances equal the world gaps,
    and each constraint Jacobian spans the same rows as the frame-Jacobian difference."""
    rng = np.random.default_rng(9)
    T = pose([0.1, 0.0, -0.05], [0.0, 0.0, 0.01])
    q = robot.neutral()
    legs.write_q(q, T, legs.ik(T))
    q = pin.integrate(robot.model, q, rng.normal(scale=0.02, size=robot.model.nv))
    res = closure_residual(robot, q)
    m, d = robot.model, robot.data
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k, (cm, cd) in enumerate(zip(robot.constraints, robot.constraint_datas, strict=True)):
        assert cm.residualSize() == 3
        cm.calc(m, d, cd)
        assert np.linalg.norm(cd.c1Mc2.translation) == pytest.approx(
            np.linalg.norm(res.per_closure_m[k]), abs=1e-15
        )
        fa, fb = robot.closure_frame_ids[k]
        mine = pin.getFrameJacobian(m, d, fb, lwa)[:3] - pin.getFrameJacobian(m, d, fa, lwa)[:3]
        theirs = pin.getConstraintJacobian(m, d, cm, cd)
        A, *_ = np.linalg.lstsq(mine.T, theirs.T, rcond=None)  # theirs = A^T mine
        np.testing.assert_allclose(A.T @ mine, theirs, atol=1e-9)
        assert abs(np.linalg.det(A)) > 1e-6
