"""Mapping: dead zone, velocity limits, camera-frame motion, clutch, modes, gripper, camera."""

import math

import numpy as np
import pytest

from robot.kinematics.model import load_model
from robot.kinematics.rcm_ik import RcmIkSolver
from teleop.errors import ConfigError, UnknownChoice
from teleop.mapping import MappingConfig, MasterMapper, apply_dead_zone
from teleop.masters import MasterState
from teleop.targets import SlaveTargets

START = SlaveTargets(
    (-0.022, 0.004, -0.11), (0.003, -0.003, -0.119), (0.0, 0.0, -1.0), 0.0, 0.01, (0, 0), (0, 0)
)


@pytest.fixture(scope="module")
def frame_of():
    ik = RcmIkSolver(load_model())
    return lambda v, r: ik.platform_pose(v, r)[:3, :3]


def state(x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0, buttons=(0, 0, 0, 0)):
    return MasterState(0.0, x, y, z, roll, pitch, yaw, buttons)


def test_dead_zone_rescales_to_full_speed():
    d = apply_dead_zone(np.array([0.05, -0.08, 0.54, -1.0]), 0.08)
    assert d.tolist() == pytest.approx([0.0, 0.0, 0.5, -1.0])


def test_tip_speed_is_limited_and_motion_is_in_the_camera_frame(frame_of):
    cfg = MappingConfig()
    m = MasterMapper(cfg, START, frame_of)
    out = m.step({"right": state(x=1.0, y=1.0, z=-1.0)}, 0.01).targets
    v = (np.array(out.tip_right_w) - START.tip_right_w) / 0.01
    assert np.linalg.norm(v) == pytest.approx(cfg.tip_speed_max_m_per_s)
    assert v[0] > 0 and v[1] > 0 and v[2] < 0  # camera looks down: x right, y up, z up
    # tilt the camera 90 deg about its x axis: device z (toward the lens) is now world -y
    tilted = START._replace(view_dir_w=(0.0, 1.0, -1e-3))
    m2 = MasterMapper(cfg, tilted, frame_of)
    out2 = m2.step({"right": state(z=1.0)}, 0.01).targets
    dv = np.array(out2.tip_right_w) - START.tip_right_w
    assert dv[1] < -0.9 * np.linalg.norm(dv)


def test_clutch_mode_and_gripper_buttons(frame_of):
    m = MasterMapper(MappingConfig(), START, frame_of)
    clutched = m.step({"right": state(z=-1.0, buttons=(1, 0, 0, 0))}, 0.01)
    assert clutched.targets.tip_right_w == START.tip_right_w
    g = m.step({"right": state(buttons=(0, 1, 0, 0))}, 0.01)
    assert g.events == ["gripper:right:open"]
    assert g.targets.jaw_rad[1] == pytest.approx(0.01)  # ramps at 1 rad/s
    assert m.step({"right": state(buttons=(0, 1, 0, 0))}, 0.01).events == []  # held: no edge
    step = m.step({"left": state(buttons=(0, 0, 1, 0))}, 0.01)
    assert step.modes["left"] == "camera" and step.events == ["mode:left:left->camera"]


def test_camera_mode_turns_the_view_and_leaves_the_tips(frame_of):
    cfg = MappingConfig()
    m = MasterMapper(cfg, START, frame_of)
    m.step({"left": state(buttons=(0, 0, 1, 0))}, 0.01)
    t = START
    for _ in range(100):
        out = m.step({"left": state(roll=1.0, z=-1.0)}, 0.01)
        m.accept(out.targets)
        t = out.targets
    angle = math.acos(-t.view_dir_w[2])
    assert angle == pytest.approx(cfg.angular_rate_max_rad_per_s * 1.0, rel=1e-6)
    assert t.view_dir_w[1] > 0  # +roll about the camera x axis turns the view toward image-up
    assert t.camera_depth_m == pytest.approx(0.01 + cfg.camera_depth_speed_max_m_per_s)
    assert t.tip_left_w == START.tip_left_w and t.tip_right_w == START.tip_right_w


def test_config_errors_name_the_field_and_the_choices():
    with pytest.raises(ConfigError, match="dead_zone"):
        MappingConfig(dead_zone=0.7)
    with pytest.raises(UnknownChoice, match="clutch"):
        MappingConfig(clutch_button="pedal")
    with pytest.raises(UnknownChoice, match="left, right, camera"):
        MappingConfig(modes={"left": ("scalpel",)})
