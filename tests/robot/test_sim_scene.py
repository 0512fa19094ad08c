"""The MuJoCo scene generated from the URDF: Pinocchio FK agreement, loops, actuators."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from robot.errors import InvalidSimOption
from robot.kinematics.model import ACTIVE_JOINTS
from robot.sim.scene import SITE_FRAMES, SceneConfig, build_scene, qpos_from_pinocchio


@pytest.fixture(scope="module")
def scene():
    return build_scene()


def _rot_angle(R: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(R)))


def test_pinocchio_fk_equals_mujoco_sites(scene, robot) -> None:
    m = scene.model
    d = mujoco.MjData(m)
    pin.seed(0)
    pm = robot.model
    lo = np.where(np.isfinite(pm.lowerPositionLimit), pm.lowerPositionLimit, -1.0)
    hi = np.where(np.isfinite(pm.upperPositionLimit), pm.upperPositionLimit, 1.0)
    worst_p = worst_r = 0.0
    for _ in range(20):
        q = pin.randomConfiguration(pm, lo, hi)
        d.qpos[:] = qpos_from_pinocchio(m, pm, q)
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(pm, robot.data, q)
        for name in (
            SITE_FRAMES + tuple(a for a, _ in scene.closures) + tuple(b for _, b in scene.closures)
        ):
            M = robot.data.oMf[robot.frame_id(name)]
            s = m.site(name).id
            worst_p = max(worst_p, float(np.linalg.norm(d.site_xpos[s] - M.translation)))
            worst_r = max(worst_r, _rot_angle(d.site_xmat[s].reshape(3, 3).T @ M.rotation))
    assert worst_p <= 1e-6 and worst_r <= 1e-6, (worst_p, worst_r)


def test_home_is_assembled_and_actuated(scene) -> None:
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = scene.qpos_home
    mujoco.mj_kinematics(m, d)
    for a, b in scene.closures:
        assert np.linalg.norm(d.site(a).xpos - d.site(b).xpos) < 1e-9
    assert m.neq == 6 and all(m.eq_type[i] == mujoco.mjtEq.mjEQ_CONNECT for i in range(6))
    assert {m.actuator(i).name for i in range(m.nu)} == set(ACTIVE_JOINTS)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    np.testing.assert_allclose(d.site("tip_right").xpos, scene.config.home.tip_right_w, atol=1e-9)
    cam = m.camera("endoscope")
    assert m.body(cam.bodyid[0]).name == "camera"
    assert m.light("endoscope_light").bodyid[0] == cam.bodyid[0]


def test_shafts_touch_each_other_and_the_tissue_the_rest_only_the_tissue(scene) -> None:
    m = scene.model
    shafts = {int(g) for ids in scene.shaft_geoms.values() for g in ids}
    assert len(shafts) == 5  # the endoscope, each instrument's proximal and distal section
    for g in shafts:
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert m.geom_contype[g] & 2 and m.geom_conaffinity[g] & 3 == 3
    others = [
        g
        for g in range(m.ngeom)
        if g not in shafts and (m.geom_conaffinity[g] or m.geom_contype[g])
    ]
    assert others and all(m.geom_contype[g] == 0 for g in others)  # jaws, tip spheres
    assert m.flex_contype[scene.tissue.flex_id] & 1


@pytest.mark.parametrize(
    "field, value",
    [
        ("tip_radius_m", 0.01),
        ("fovy_deg", 200.0),
        ("urdf_path", "nope.urdf"),
        ("msaa_samples", 3),
        ("tissue_centre_w_m", (0.0, 0.0, 0.05)),
        ("tissue_centre_w_m", (float("nan"), 0.0, -0.1)),  # ran on with NaN tissue
        ("kp_linear_n_per_m", float("inf")),  # NaN actuator forces: a press read 0 N
        ("equality_solref", (0.005, float("nan"))),  # MuJoCo swapped in its default
        ("equality_solref", (0.005, 0.0)),
    ],
)
def test_invalid_scene_option(field: str, value: object) -> None:
    with pytest.raises(InvalidSimOption) as err:
        SceneConfig(**{field: value})
    assert err.value.option == field
