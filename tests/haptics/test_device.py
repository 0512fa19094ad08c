"""The device interface and the virtual Omega 7: envelope, ZOH, slew limit, misuse."""

import math

import numpy as np
import pytest

from haptics import (
    DeviceAlreadyConnected,
    DeviceCommandError,
    DeviceNotConnected,
    ForceSample,
    HapticCommand,
    HapticDevice,
    HapticMapper,
    Mode,
    Omega7Config,
    PulseTrain,
    SimTimeError,
    VirtualOmega7,
    load_preset,
)
from haptics.omega7 import ACTIVE_GRIPPER, ACTIVE_TRANSLATIONS, PASSIVE_ROTATIONS

FAST = Omega7Config(slew_rate_n_per_s=math.inf, gripper_slew_rate_n_per_s=math.inf)


def test_published_envelope():
    cfg = Omega7Config()
    assert (cfg.force_max_n, cfg.gripper_force_max_n, cfg.workspace_radius_m) == (12, 8, 0.075)
    assert cfg.gripper_angle_max_rad == pytest.approx(math.radians(30))
    assert cfg.servo_rate_hz == 1000.0
    assert (ACTIVE_TRANSLATIONS, PASSIVE_ROTATIONS, ACTIVE_GRIPPER) == (3, 3, 1)
    assert load_preset("paper").device.servo_rate_hz == 4.0


def test_is_a_haptic_device_and_constructor_opens_nothing():
    dev = VirtualOmega7()
    assert isinstance(dev, HapticDevice) and not dev.is_connected


@pytest.mark.parametrize(
    "call",
    [
        lambda d: d.read_state(),
        lambda d: d.read_pose(),
        lambda d: d.read_gripper_angle_rad(),
        lambda d: d.read_buttons(),
        lambda d: d.send_force([0, 0, 1]),
        lambda d: d.vibrate(None),
        lambda d: d.step(0.01),
        lambda d: d.advance_to(1.0),
    ],
)
def test_use_while_disconnected_raises(call):
    dev = VirtualOmega7()
    with pytest.raises(DeviceNotConnected) as info:
        call(dev)
    assert info.value.device == "VirtualOmega7" and "connect()" in str(info.value)
    with dev:
        call(dev)
    with pytest.raises(DeviceNotConnected):
        call(dev)  # after the with block it is closed again


def test_double_connect_and_idempotent_disconnect():
    dev = VirtualOmega7()
    dev.connect()
    with pytest.raises(DeviceAlreadyConnected):
        dev.connect()
    dev.disconnect()
    dev.disconnect()
    assert not dev.is_connected


def test_bad_commands_raise():
    with VirtualOmega7() as dev:
        for bad in ([1, 2], [0, math.nan, 0], "up"):
            with pytest.raises(DeviceCommandError):
                dev.send_force(bad)
        with pytest.raises(DeviceCommandError) as info:
            dev.send_force([0, 0, 1], math.inf)
        assert info.value.name == "gripper_force_n"
        with pytest.raises(DeviceCommandError):
            dev.vibrate("buzz")
        with pytest.raises(DeviceCommandError):  # ints beyond the float range
            dev.send_force([10**400, 0, 0])
        with pytest.raises(DeviceCommandError):
            dev.send_force([0, 0, 0], 10**400)
        with pytest.raises(DeviceCommandError):
            dev.set_handle([0, 0, math.nan])
        with pytest.raises(DeviceCommandError):
            dev.set_handle([0, 0, 0], rotation=np.diag([1.0, 1.0, -1.0]))
        with pytest.raises(DeviceCommandError):
            dev.set_handle([0, 0, 0], buttons=(True, False))
        # a command is unitless in [-1, 1]: 50 would ask 50 x the device (it was clipped)
        for amplitude in (50.0, -50.0, math.nan, "abc"):
            with pytest.raises(DeviceCommandError, match="amplitude"):
                dev.render(HapticCommand(amplitude, Mode.NUMERIC, None, 0.0))
        for not_a_command in (None, 0.5):
            with pytest.raises(DeviceCommandError, match="command"):
                dev.render(not_a_command)
        dev.render(HapticCommand(-1.0, Mode.NUMERIC, None, 0.0))  # the range's edge is valid


def test_sim_time_cannot_go_back():
    with VirtualOmega7() as dev:
        dev.advance_to(1.0)
        with pytest.raises(SimTimeError) as info:
            dev.advance_to(0.5)
        assert (info.value.t_s, info.value.now_s) == (0.5, 1.0)
        with pytest.raises(SimTimeError):
            dev.step(math.nan)
        with pytest.raises(SimTimeError):
            dev.step(10**400)
        with pytest.raises(DeviceCommandError, match="at most 60 s"):  # every tick would run
            dev.advance_to(1e7)
        assert dev.t_s == 1.0


def test_force_saturates_to_the_envelope_keeping_direction():
    with VirtualOmega7(FAST) as dev:
        dev.send_force([30.0, 40.0, 0.0], gripper_force_n=-20.0)
        dev.step(0.01)
        f = dev.rendered_force_n
        assert np.linalg.norm(f) == pytest.approx(12.0)
        assert f == pytest.approx([7.2, 9.6, 0.0])
        assert dev.log().gripper_force_n[-1] == -8.0


def test_workspace_and_gripper_are_clamped():
    with VirtualOmega7() as dev:
        dev.set_handle([0.1, 0.0, 0.0], gripper_angle_rad=1.0, buttons=(True,))
        s = dev.read_state()
        assert np.linalg.norm(s.T_base_handle[:3, 3]) == pytest.approx(0.075)
        assert s.gripper_angle_rad == pytest.approx(math.radians(30))
        assert dev.read_buttons() == (True,)
        R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        dev.set_handle([0.01, 0.02, 0.03], rotation=R)
        assert dev.read_pose()[:3, :3] == pytest.approx(R)  # passive wrist reported


def test_zero_order_hold_at_the_servo_rate():
    with VirtualOmega7(Omega7Config(servo_rate_hz=4.0, slew_rate_n_per_s=math.inf)) as dev:
        dev.send_force([0, 0, 3.0])
        dev.advance_to(1.0)  # no new command for a second: held at every tick
        log = dev.log()
        assert log.t_s == pytest.approx([0.25, 0.5, 0.75, 1.0])
        assert np.all(log.force_n[:, 2] == 3.0)
        dev.send_force([0, 0, 1.0])
        dev.advance_to(1.2)  # before the next tick: still the old command rendered
        assert dev.rendered_force_n[2] == 3.0
        dev.advance_to(1.25)
        assert dev.rendered_force_n[2] == 1.0


def test_slew_rate_limits_the_change_per_tick():
    cfg = Omega7Config(slew_rate_n_per_s=100.0)  # 0.1 N per 1 ms tick
    with VirtualOmega7(cfg) as dev:
        dev.send_force([0, 0, 10.0])
        dev.advance_to(0.2)
        f = dev.log().force_n[:, 2]
        assert np.max(np.abs(np.diff(np.r_[0.0, f]))) <= 0.1 + 1e-12
        assert f[49] == pytest.approx(5.0)  # 50 ticks * 0.1 N
        assert f[-1] == pytest.approx(10.0)


def test_gripper_slew_rate_and_saturation():
    cfg = Omega7Config(gripper_slew_rate_n_per_s=100.0)  # 0.1 N per 1 ms tick
    with VirtualOmega7(cfg) as dev:
        dev.send_force([0, 0, 0], gripper_force_n=20.0)  # above the 8 N gripper range
        dev.advance_to(0.2)
        g = dev.log().gripper_force_n
        assert np.max(np.abs(np.diff(np.r_[0.0, g]))) <= 0.1 + 1e-12
        assert g[39] == pytest.approx(4.0)  # 40 ticks * 0.1 N
        assert g[-1] == pytest.approx(8.0) and g.max() <= 8.0


def test_vibration_pattern_is_rendered_on_top_and_keeps_phase():
    p = PulseTrain(frequency_hz=4.0, duty=0.5, amplitude=0.25)
    with VirtualOmega7(FAST) as dev:
        dev.vibrate(p)
        dev.advance_to(0.1)
        dev.vibrate(p)  # same pattern again: phase kept
        dev.advance_to(1.0)
        log = dev.log()
        on = log.vibration > 0
        assert on.mean() == pytest.approx(0.5, abs=0.01)
        assert np.all(log.force_n[on, 2] == pytest.approx(3.0))  # 0.25 * 12 N
        assert np.all(log.force_n[~on, 2] == 0.0)
        assert log.vibration[0] > 0 and log.vibration[130] == 0.0  # t = 0.131 s: off
        dev.vibrate(None)
        dev.step(0.05)
        assert dev.log().vibration[-1] == 0.0


def test_device_force_max_sets_the_rendered_force():
    cfg = load_preset("default").replace(device_force_max_n=6.0, gain=1.0, deadband=0.0)
    cmd = HapticMapper(cfg).update(ForceSample(4.0, 0.0, 0.0))
    with VirtualOmega7(FAST) as dev:
        dev.render(cmd)
        dev.step(0.01)
        assert dev.rendered_force_n[2] == pytest.approx(4.8)  # 4 N of 0-5 N -> 4.8 of 6 N


def test_render_a_command_and_disconnect_zeroes():
    cfg = load_preset("default")
    mapper = HapticMapper(cfg)
    with VirtualOmega7(FAST) as dev:
        cmd = mapper.update(ForceSample(2.5, 0.0, 0.0))
        assert cmd.mode is Mode.NUMERIC
        dev.render(cmd, direction=(0.0, 0.0, -2.0))
        dev.step(0.01)
        f = dev.rendered_force_n
        assert f[2] == pytest.approx(-cmd.amplitude * 12.0)
        assert dev.log().gripper_force_n[-1] == pytest.approx(cmd.amplitude * 8.0)
        warn = mapper.update(ForceSample(4.7, 0.0, 1 / 6))
        dev.render(warn)
        dev.step(0.5)
        assert dev.log().vibration.max() == cfg.warning.amplitude
        with pytest.raises(DeviceCommandError):
            dev.render(cmd, direction=(0.0, 0.0, 0.0))
    assert not dev.is_connected and dev.log().t_s.size > 0
