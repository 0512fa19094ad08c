"""Endoscope optics: the distortion model is OpenCV's and lands rendered markers on the
predicted pixels; vignetting, white balance and noise do what they say; the randomiser
draws them for data sets and puts the lens back."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from robot.errors import InvalidSimOption
from robot.sim.optics import EndoscopeOptics, OpticsConfig, opencv_intrinsics, project_point
from robot.sim.randomize import DATASET_RANDOMIZATION, OpticsRanges, RandomizationConfig
from robot.sim.render import EndoscopeRenderer

BARREL = OpticsConfig(distortion_k=(-0.2, 0.01, 0.0))
"""A strong barrel lens for a 70 deg field (the marker scene)."""
WIDE_BARREL = OpticsConfig(distortion_k=(-0.1, 0.0, 0.0))
"""One for the robot's 90 deg endoscope (k1 = -0.2 would fold back before its corners)."""

_MARKERS = [(0.0, 0.0), (0.3, 0.2), (-0.55, 0.4), (0.62, -0.6), (-0.66, -0.66), (0.0, 0.56)]
"""Marker directions (x/depth, y/depth) in the camera frame: centre to the frame's corners."""


def _marker_model(depth_m: float = 0.05) -> mujoco.MjModel:
    spheres = "\n".join(
        f'<geom name="m{k}" type="sphere" size="0.0012" pos="{x * depth_m} {y * depth_m} '
        f'{-depth_m}" rgba="1 1 1 1"/>'
        for k, (x, y) in enumerate(_MARKERS)
    )
    return mujoco.MjModel.from_xml_string(
        f"""<mujoco><visual><global offwidth="640" offheight="640"/></visual><worldbody>
        <camera name="cam" pos="0 0 0" fovy="70"/>{spheres}</worldbody></mujoco>"""
    )


def _centroids(seg: np.ndarray, n: int) -> np.ndarray:
    out = []
    for k in range(n):
        v, u = np.nonzero((seg[..., 0] == k) & (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)))
        assert len(u) > 3, k
        out.append((u.mean(), v.mean()))
    return np.array(out)


@pytest.mark.parametrize("optics", [None, BARREL], ids=["pinhole", "barrel"])
@pytest.mark.parametrize("size", [128, 384])
def test_markers_land_on_the_predicted_pixels(optics, size) -> None:
    m = _marker_model()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with EndoscopeRenderer(m, size, optics=optics) as r:
        seg = r.render_segmentation(d, "cam")
        T = r.T_world_camera(d, "cam")
    k = (0.0, 0.0, 0.0) if optics is None else optics.distortion_k
    predicted = project_point(T, 70.0, size, k, d.geom_xpos[: len(_MARKERS)])
    err = np.linalg.norm(_centroids(seg, len(_MARKERS)) - predicted, axis=1)
    assert err.max() < 0.5, err  # within half a pixel (markers are ~5-16 px wide)


def test_the_tool_tip_lands_where_project_point_says(robot, solver) -> None:
    from robot.sim.scene import build_scene

    scene = build_scene()
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = scene.qpos_home
    mujoco.mj_forward(m, d)
    tip = m.geom("tip_left_contact").id
    for body in ("jaw_left_1", "jaw_left_2", "shaft_left"):  # in front of the sphere's edge
        m.geom_group[m.geom_bodyid == m.body(body).id] = 3
    with EndoscopeRenderer(m, 384, optics=WIDE_BARREL) as r:
        seg = r.render_segmentation(d, "endoscope")
        T = r.T_world_camera(d, "endoscope")
    k = WIDE_BARREL.distortion_k
    u, v = project_point(T, float(m.cam_fovy[0]), 384, k, d.geom_xpos[tip])
    vv, uu = np.nonzero((seg[..., 0] == tip) & (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)))
    assert len(uu) > 30
    assert math.hypot(uu.mean() - u, vv.mean() - v) < 0.5  # the sphere is ~10 px wide


def test_project_point_is_opencv_radial_model() -> None:
    import cv2

    rng = np.random.default_rng(0)
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.array([0.2, -0.1, 0.3]))[0]
    T[:3, 3] = [0.01, -0.02, 0.03]
    pc = np.column_stack([rng.uniform(-0.6, 0.6, (20, 2)), -np.ones(20)]) * 0.05  # in front
    pw = pc @ T[:3, :3].T + T[:3, 3]
    ours = project_point(T, 70.0, 384, BARREL.distortion_k, pw)
    K, dist = opencv_intrinsics(70.0, 384, BARREL.distortion_k)
    cv_cam = pc * np.array([1.0, -1.0, -1.0])  # OpenCV camera: y down, z forward
    theirs, _ = cv2.projectPoints(cv_cam, np.zeros(3), np.zeros(3), K, dist)
    assert np.allclose(ours, theirs.reshape(-1, 2), atol=1e-9)
    behind = project_point(T, 70.0, 384, BARREL.distortion_k, T[:3, 3] + T[:3, 2] * 0.01)
    assert np.isnan(behind).all()


def test_barrel_keeps_the_corners_and_magnifies_the_centre() -> None:
    lens = EndoscopeOptics(BARREL, 384, 70.0)
    f = lens.intrinsics
    assert f.f_px > 1.1 * f.f_render_px  # the centre magnified
    # The output's corner pixel samples the render's corner, its edge middles stay inside.
    assert lens.source_x_px[0, 0] == pytest.approx(0.0, abs=0.6)
    assert lens.source_y_px[-1, -1] == pytest.approx(383.0, abs=0.6)
    assert 0.0 < lens.source_x_px[192, 0] < 40.0  # the edge middles cropped by < 10 %


def test_vignetting_white_balance_and_noise() -> None:
    flat = np.full((128, 128, 3), 200, np.uint8)
    vig = EndoscopeOptics(OpticsConfig(vignetting=0.4), 128, 70.0).apply(flat)
    assert vig[64, 64, 0] >= 199 and vig[0, 0, 0] == pytest.approx(200 * 0.6, abs=3)
    wb = EndoscopeOptics(OpticsConfig(white_balance_rgb=(1.1, 1.0, 0.8)), 128, 70.0).apply(flat)
    assert np.abs(wb[5, 5].astype(int) - (220, 200, 160)).max() <= 1  # gains in 1/128 steps
    noisy = OpticsConfig(noise_read_dn=2.0, noise_shot_dn=6.0, seed=3)
    lens = EndoscopeOptics(noisy, 128, 70.0)
    a, b, c = lens.apply(flat, 7), lens.apply(flat, 7), lens.apply(flat, 8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)  # seeded per frame
    z = a.astype(float) - 200
    expected = math.sqrt(2.0**2 + 6.0**2 * 200 / 255)
    assert z.std() == pytest.approx(expected, rel=0.06) and abs(z.mean()) < 0.1
    other = EndoscopeOptics(OpticsConfig(noise_read_dn=2.0, seed=4), 128, 70.0).apply(flat, 7)
    assert not np.array_equal(other, a)
    off = EndoscopeOptics(OpticsConfig(), 128, 70.0).apply(flat)
    assert np.array_equal(off, flat) and off is not flat


def test_optics_errors() -> None:
    with pytest.raises(InvalidSimOption, match="k1"):
        OpticsConfig(distortion_k=(0.1, 0.0, 0.0))
    with pytest.raises(InvalidSimOption, match="vignetting"):
        OpticsConfig(vignetting=1.0)
    with pytest.raises(InvalidSimOption, match="white_balance"):
        OpticsConfig(white_balance_rgb=(3.0, 1.0, 1.0))
    with pytest.raises(InvalidSimOption, match="noise_read_dn"):
        OpticsConfig(noise_read_dn=-1.0)
    with pytest.raises(InvalidSimOption, match="monotone"):  # folds back before the corner
        EndoscopeOptics(OpticsConfig(distortion_k=(-0.6, 0.0, 0.0)), 128, 70.0)
    with pytest.raises(InvalidSimOption, match="T_world_cam"):
        project_point(np.eye(3), 70.0, 128, (0.0, 0.0, 0.0), np.zeros(3))
    with pytest.raises(InvalidSimOption, match="optics"):
        EndoscopeRenderer(_marker_model(), 64, optics="barrel")  # type: ignore[arg-type]
    with pytest.raises(InvalidSimOption, match="corner_compression_range"):
        OpticsRanges(corner_compression_range=(0.1, 0.5))  # would fold back (c >= 1/3)
    with pytest.raises(InvalidSimOption, match="renderer"):
        from robot.sim.randomize import DomainRandomizer

        DomainRandomizer(_marker_model(), cameras=["cam"], lights=[], config=DATASET_RANDOMIZATION)


@pytest.mark.parametrize("fovy", [50.0, 70.0, 90.0, 120.0])
def test_every_drawn_lens_is_valid_at_its_field(fovy) -> None:
    ranges = OpticsRanges()
    rng = np.random.default_rng(0)
    for _ in range(20):
        lens = EndoscopeOptics(ranges.draw(rng, fovy), 64, fovy)  # monotone barrel, else raises
        zoom = lens.intrinsics.f_px / lens.intrinsics.f_render_px
        assert 1.05 - 1e-9 <= zoom <= 1.0 / 0.75 + 1e-9


def test_randomiser_draws_the_lens_and_restores_it() -> None:
    from robot.sim.bench_scene import BenchConfig, BenchScene

    with BenchScene(BenchConfig(size_px=64)) as scene:
        nominal = scene.render("oblique").image
        assert RandomizationConfig().optics is None  # off unless asked for
        rnd = scene.randomizer(DATASET_RANDOMIZATION)
        sample = rnd.apply(5, stiffness=False)
        o = sample.optics
        assert o is not None and scene._renderer.optics == o
        r_c2 = 2 * math.tan(math.radians(70.0) / 2) ** 2  # the bench views' 70 deg field
        assert 0.05 <= -o.distortion_k[0] * r_c2 <= 0.25 and 0.1 <= o.vignetting <= 0.5
        assert o.white_balance_rgb[1] == 1.0 and o.noise_read_dn > 0
        assert rnd.apply(5, stiffness=False).optics == o  # seeded
        # The other draws are those of the config without optics (drawn last).
        plain = scene.randomizer().apply(5, stiffness=False)
        assert plain.light_intensity == sample.light_intensity and plain.optics is None
        rnd.apply(5, stiffness=False)
        assert np.abs(scene.render("oblique").image.astype(float) - nominal).mean() > 2.0
        rnd.restore()
        assert scene._renderer.optics is None
        assert np.array_equal(scene.render("oblique").image, nominal)
