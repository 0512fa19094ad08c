"""Every haptics error is a HapticsError keeping its data; haptics imports no other package."""

import subprocess
import sys

import pytest

from haptics import errors
from haptics.errors import (
    ConfigError,
    DeviceAlreadyConnected,
    DeviceCommandError,
    DeviceNotConnected,
    HapticsError,
    InvalidForce,
    PresetFormatError,
    PresetNotFound,
    SimTimeError,
)

CASES = [
    (ConfigError("gain", -1.0, "a number in (0, 100]"), {"field": "gain", "value": -1.0}),
    (PresetNotFound("x", ["default", "paper"]), {"name": "x", "available": ["default", "paper"]}),
    (PresetFormatError("p.toml", "unknown key 'g'", ["g"], ["gain"]), {"unknown": ["g"]}),
    (DeviceNotConnected("send_force", "VirtualOmega7"), {"operation": "send_force"}),
    (DeviceAlreadyConnected("VirtualOmega7"), {"device": "VirtualOmega7"}),
    (DeviceCommandError("force_n", [1], "3 finite numbers [N]"), {"name": "force_n"}),
    (SimTimeError(0.5, 1.0), {"t_s": 0.5, "now_s": 1.0}),
    (InvalidForce("abc", "not a number"), {"value": "abc"}),
]


@pytest.mark.parametrize(("err", "attrs"), CASES, ids=lambda c: type(c).__name__)
def test_error_keeps_its_data(err, attrs):
    assert isinstance(err, HapticsError)
    for key, value in attrs.items():
        assert getattr(err, key) == value
    assert str(err)


def test_every_error_class_is_covered():
    classes = {
        c
        for c in vars(errors).values()
        if isinstance(c, type) and issubclass(c, HapticsError) and c is not HapticsError
    }
    assert classes == {type(e) for e, _ in CASES}


def test_haptics_imports_no_other_project_package_nor_torch():
    code = (
        "import sys, haptics, haptics.bench; "
        "bad = [m for m in ('perception', 'robot', 'teleop', 'torch', 'meshcat', 'mujoco') "
        "if m in sys.modules]; print(bad)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    ).stdout.strip()
    assert out == "[]"
