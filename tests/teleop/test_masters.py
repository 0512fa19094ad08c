"""Masters: segments, the scripted SpaceMouse (rate, hold, buttons, seeded noise), the real
SpaceMouse backend against a fake pyspacemouse HID stream, and their errors."""

import sys
import types

import numpy as np
import pytest

from teleop.errors import ConfigError, MasterNotConnected, MasterUnavailable
from teleop.masters import HandNoise, MasterState, ScriptedSpaceMouse, Segment, SpaceMouse
from teleop.masters.segments import evaluate_segments


def _script():
    return (
        Segment("hold", 0.5),
        Segment("ramp", 1.0, start=(0, 0, 0, 0, 0, 0), end=(0, 0, -0.8, 0, 0, 0)),
        Segment("sine", 1.0, amplitude=(0, 0, 0, 0.5, 0, 0), frequency_hz=1.0),
        Segment("press", 0.1, buttons=("gripper",)),
    )


def test_segments_evaluate_each_kind_and_rest_after_the_end():
    t = np.array([0.25, 1.0, 1.5, 1.75, 2.55, 3.0])
    axes, buttons, index = evaluate_segments(_script(), t, ("clutch", "gripper", "mode"))
    assert axes[0].tolist() == [0.0] * 6
    assert axes[1, 2] == pytest.approx(-0.4)  # half way down the ramp
    assert axes[3, 3] == pytest.approx(0.5)  # sine peak at a quarter period
    assert buttons[4].tolist() == [0, 1, 0] and index[4] == 3
    assert index[5] == 4 and not axes[5].any() and not buttons[5].any()


def test_scripted_spacemouse_samples_at_its_rate_and_holds_between():
    sm = ScriptedSpaceMouse("right", _script(), rate_hz=60.0)
    with sm:
        a, b = sm.read(0.5 + 1 / 120), sm.read(0.5 + 1 / 60 - 1e-6)
        assert a == b and a.t_s == pytest.approx(0.5)
        s = sm.read(1.0)
        assert isinstance(s, MasterState) and s.z == pytest.approx(-0.4)
        assert sm.read(2.55).buttons == (0, 1, 0, 0)
        assert sm.read(10.0) == MasterState.rest(10.0, 4)


def test_tremor_and_noise_are_seeded_and_bounded():
    noise = HandNoise(tremor_amplitude=0.1, noise_std=0.05)
    seg = (Segment("hold", 2.0, start=(0, 0, -0.98, 0, 0, 0)),)

    def samples(seed):
        with ScriptedSpaceMouse("left", seg, noise=noise, seed=seed) as sm:
            return np.array([sm.read(k / 100)[1:7] for k in range(200)])

    a, b, c = samples(1), samples(1), samples(2)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.abs(a).max() <= 1.0  # clipped to the device range
    assert 0.02 < np.std(a[:, 0]) < 0.2


@pytest.mark.parametrize(
    "kwargs",
    [
        {"kind": "spin", "duration_s": 1.0},
        {"kind": "hold", "duration_s": 0.0},
        {"kind": "hold", "duration_s": 1.0, "start": (0, 0, 1.5, 0, 0, 0)},
        {"kind": "sine", "duration_s": 1.0, "frequency_hz": 0.0},
        {"kind": "press", "duration_s": 0.1},
    ],
)
def test_bad_segments_raise_invalid_option(kwargs):
    with pytest.raises(ConfigError):
        Segment(**kwargs)


def test_scripted_rate_and_buttons_are_checked_and_reads_need_connect():
    with pytest.raises(ConfigError, match="60, 125"):
        ScriptedSpaceMouse("left", _script(), rate_hz=30.0)
    with pytest.raises(ConfigError, match="clutch"):
        ScriptedSpaceMouse("left", (Segment("press", 0.1, buttons=("fire",)),))
    sm = ScriptedSpaceMouse("left", _script())
    with pytest.raises(MasterNotConnected, match="connect"):
        sm.read(0.0)


class _FakeHid:
    """A pyspacemouse stand-in: `open()` returns a device replaying raw HID reports, decoded
    the way pyspacemouse decodes them (int16 little-endian / 350, HID_Z_UP signs)."""

    def __init__(self, reports):
        self.reports = list(reports)
        self.calls = {}
        self.closed = False
        mod = types.ModuleType("pyspacemouse")
        mod.AxisConvention = types.SimpleNamespace(HID_Z_UP="hid_z_up", LEGACY="legacy")
        mod.open = self.open
        self.module = mod

    def open(self, **kwargs):
        self.calls = kwargs
        fake = self
        state = types.SimpleNamespace(
            t=0.0, x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0, buttons=[0, 0]
        )

        class Device:
            def read(self):
                if fake.reports:
                    t, raw, buttons = fake.reports.pop(0)
                    x, y, z, rx, ry, rz = (v / 350.0 for v in raw)
                    # HID_Z_UP: y, z, pitch and yaw flip sign relative to raw HID
                    state.t, state.x, state.y, state.z = t, x, -y, -z
                    state.roll, state.pitch, state.yaw = rx, -ry, -rz
                    state.buttons = list(buttons)
                return state

            def close(self):
                fake.closed = True

        return Device()


def test_real_spacemouse_reads_a_fake_hid_stream(monkeypatch):
    hid = _FakeHid([(1.0, (350, 0, -175, 0, 0, 35), (1, 0)), (1.01, (0, 0, 0, 0, 0, 0), (0, 0))])
    monkeypatch.setitem(sys.modules, "pyspacemouse", hid.module)
    with SpaceMouse("left", device="SpaceMouse Compact") as sm:
        a = sm.read(0.0)
        assert a == MasterState(1.0, 1.0, -0.0, 0.5, 0.0, -0.0, -0.1, (1, 0))
        b, c = sm.read(0.01), sm.read(0.02)
        assert b.x == 0.0 and b.buttons == (0, 0) and c == b  # no new report: latest state
    assert hid.closed
    assert hid.calls["axis_convention"] == "hid_z_up" and hid.calls["nonblocking"] is True


def test_real_spacemouse_without_the_package_or_a_device(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyspacemouse", None)  # import fails
    with pytest.raises(MasterUnavailable, match="not installed"):
        SpaceMouse("left").connect()
    hid = _FakeHid([])

    def no_device(**kwargs):
        raise RuntimeError("No connected or supported devices found.")

    hid.module.open = no_device
    monkeypatch.setitem(sys.modules, "pyspacemouse", hid.module)
    with pytest.raises(MasterUnavailable, match="No connected"):
        SpaceMouse("left").connect()
