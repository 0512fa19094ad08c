"""The documented workspace: its samples keep the pair rule and the bounds' sizes, its explicit
edge set covers every corner from every extreme view, and the camera model sees what it should.
"""

import math

import numpy as np
import pytest

from robot.kinematics.view import in_view, view_rotations
from robot.kinematics.workspace import Workspace

WS = Workspace()


def test_random_samples_keep_the_box_the_cone_and_the_pair_rule():
    req = WS.sample(np.random.default_rng(4), 2000)
    assert len(req) == 2000
    centre, half = np.asarray(WS.site_centre_w_m), np.asarray(WS.box_size_m) / 2
    for tips in (req.tip_left_w, req.tip_right_w):
        assert (np.abs(tips - centre) <= half + 1e-12).all()
    tilt = np.arccos(-req.view_dir_w[:, 2] / np.linalg.norm(req.view_dir_w, axis=1))
    assert tilt.max() <= WS.view_cone_half_angle_rad + 1e-12
    assert (np.abs(req.view_roll_rad) <= WS.view_roll_max_rad).all()
    assert req.camera_depth_m.min() >= WS.camera_depth_min_m
    assert req.camera_depth_m.max() <= WS.camera_depth_max_m
    sep, dz = WS.pair_gaps(req.tip_left_w, req.tip_right_w, req.view_dir_w, req.view_roll_rad)
    assert sep.min() >= WS.tip_separation_min_m and dz.max() <= WS.tip_depth_difference_max_m


def test_each_tip_sweeps_at_least_60_by_60_by_40_mm():
    # The bound of the issue: the workspace is >= 60 x 60 x 40 mm for both tips, the view
    # within >= 15 deg of its axis.
    req = WS.sample(np.random.default_rng(5), 4000)
    for tips in (req.tip_left_w, req.tip_right_w):
        extent = tips.max(axis=0) - tips.min(axis=0)
        assert (extent >= np.array([0.060, 0.060, 0.040]) - 0.002).all(), extent
    assert WS.view_cone_half_angle_rad >= math.radians(15.0)


def test_the_edge_set_has_every_corner_extreme_view_roll_and_depth():
    b = WS.boundary()
    centre, half = np.asarray(WS.site_centre_w_m), np.asarray(WS.box_size_m) / 2
    corners = {tuple(np.sign(p - centre).astype(int)) for p in b.tip_left_w}
    corners |= {tuple(np.sign(p - centre).astype(int)) for p in b.tip_right_w}
    assert {c for c in corners if 0 not in c} == {
        (x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)
    }
    assert np.isclose(np.abs(b.tip_left_w - centre), half).sum(axis=1).min() >= 2  # on edges
    tilt = np.arccos(-b.view_dir_w[:, 2])
    np.testing.assert_allclose(tilt, WS.view_cone_half_angle_rad)
    assert set(np.round(b.view_roll_rad, 12)) == {
        round(-WS.view_roll_max_rad, 12),
        round(WS.view_roll_max_rad, 12),
    }
    assert set(b.camera_depth_m) == {WS.camera_depth_min_m, WS.camera_depth_max_m}
    sep, dz = WS.pair_gaps(b.tip_left_w, b.tip_right_w, b.view_dir_w, b.view_roll_rad)
    assert sep.min() >= WS.tip_separation_min_m and dz.max() <= WS.tip_depth_difference_max_m


def test_the_handed_variant_keeps_each_tip_in_its_half():
    ws = Workspace.collision_free()
    req = ws.sample(np.random.default_rng(6), 300)
    assert (req.tip_left_w[:, 0] <= ws.site_centre_w_m[0]).all()
    assert (req.tip_right_w[:, 0] >= ws.site_centre_w_m[0]).all()


def test_view_rotation_is_the_platform_orientation(solver):
    rng = np.random.default_rng(8)
    views = WS.sample(rng, 20)
    R = view_rotations(views.view_dir_w, views.view_roll_rad)
    for k in range(20):
        T = solver.platform_pose(views.view_dir_w[k], views.view_roll_rad[k])
        np.testing.assert_allclose(R[k], T[:3, :3], atol=1e-15)


@pytest.mark.parametrize(
    ("point", "radius", "seen"),
    [
        ((0.0, 0.0, -0.05), 0.0, True),
        ((0.0, 0.0, 0.05), 0.0, False),  # behind the lens
        ((0.049, 0.0, -0.05), 0.0, True),  # 44.4 deg: inside the 45 deg half angle
        ((0.051, 0.0, -0.05), 0.0, False),
        ((0.0, 0.049, -0.05), 0.001, False),  # the ball pokes out of the top edge
        ((0.04, 0.04, -0.05), 0.0, True),  # a square image: corners are in view
    ],
)
def test_in_view_is_the_square_frustum(point, radius, seen):
    assert bool(in_view(np.array([point]), radius, fovy_deg=90.0)[0]) is seen
