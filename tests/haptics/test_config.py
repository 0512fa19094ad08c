"""HapticConfig validation and TOML presets."""

import math
from pathlib import Path

import pytest

from haptics import (
    ConfigError,
    HapticConfig,
    Omega7Config,
    PresetFormatError,
    PresetNotFound,
    PulseTrain,
    SmootherConfig,
    available_presets,
    load_preset,
)


def test_defaults_are_valid_and_match_default_preset():
    assert load_preset("default") == HapticConfig()


def test_paper_preset_reproduces_the_paper():
    cfg = load_preset("paper")
    assert cfg.smoother.kind == "mean" and cfg.smoother.window == 5
    assert cfg.device.servo_rate_hz == 4.0
    assert cfg.update_rate_hz == 6.0
    assert (cfg.green_max_n, cfg.red_min_n) == (3.0, 4.5)
    assert (cfg.clip_min_n, cfg.force_max_pred_n) == (0.0, 5.0)
    assert cfg.device_force_max_n == 12.0
    assert math.isinf(cfg.sigma_gate_n)


def test_presets_are_packaged():
    assert {"paper", "default"} <= set(available_presets())


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"force_max_pred_n": 0.0}, "force_max_pred_n"),
        ({"device_force_max_n": 13.0}, "device_force_max_n"),  # above the device's 12 N
        ({"gain": -1.0}, "gain"),
        ({"gain": math.nan}, "gain"),
        ({"gain": "1"}, "gain"),
        ({"gain": True}, "gain"),
        ({"deadband": 1.0}, "deadband"),
        ({"tau_s": -0.1}, "tau_s"),
        ({"u_max": 1.5}, "u_max"),
        ({"u_max": math.inf}, "u_max"),
        ({"sigma_half_n": 0.0}, "sigma_half_n"),
        ({"sigma_gate_n": -1.0}, "sigma_gate_n"),
        ({"clip_min_n": 5.0}, "clip_min_n"),
        ({"red_min_n": 3.0}, "red_min_n"),
        ({"force_min_valid_n": 3.0}, "force_min_valid_n"),
        ({"update_rate_hz": 0.0}, "update_rate_hz"),
        ({"warning": "buzz"}, "warning"),
        ({"smoother": "mean"}, "smoother"),
        ({"device": "omega7"}, "device"),
    ],
)
def test_config_error_names_field_value_and_range(kwargs, field):
    with pytest.raises(ConfigError) as info:
        HapticConfig(**kwargs)
    err = info.value
    assert err.field == field
    assert err.value is next(iter(kwargs.values()))
    assert field in str(err) and "valid" in str(err)


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (PulseTrain, {"frequency_hz": 0.0}, "warning.frequency_hz"),
        (PulseTrain, {"duty": 1.5}, "warning.duty"),
        (PulseTrain, {"amplitude": 0.0}, "warning.amplitude"),
        (PulseTrain, {"frequency_hz": "4"}, "warning.frequency_hz"),  # a TOML string
        (PulseTrain, {"duty": math.nan}, "warning.duty"),
        (Omega7Config, {"force_max_n": 10**400}, "device.force_max_n"),  # beyond float
        (SmootherConfig, {"kind": "median"}, "smoother.kind"),
        (SmootherConfig, {"window": 0}, "smoother.window"),
        (SmootherConfig, {"window": 2.5}, "smoother.window"),
        (SmootherConfig, {"kalman_model": "ca"}, "smoother.kalman_model"),
        (SmootherConfig, {"kalman_q": 0.0}, "smoother.kalman_q"),
        (SmootherConfig, {"sigma_floor_n": -1.0}, "smoother.sigma_floor_n"),
        (Omega7Config, {"servo_rate_hz": -4.0}, "device.servo_rate_hz"),
        (Omega7Config, {"force_max_n": math.nan}, "device.force_max_n"),
        (Omega7Config, {"workspace_radius_m": 0.0}, "device.workspace_radius_m"),
        (Omega7Config, {"slew_rate_n_per_s": 0.0}, "device.slew_rate_n_per_s"),
    ],
)
def test_nested_config_errors(cls, kwargs, field):
    with pytest.raises(ConfigError) as info:
        cls(**kwargs)
    assert info.value.field == field


def test_smoother_kind_error_lists_choices():
    with pytest.raises(ConfigError, match=r"mean.*kalman.*none"):
        SmootherConfig(kind="median")


def test_warning_faster_than_servo_can_render_is_rejected():
    with pytest.raises(ConfigError) as info:
        HapticConfig(warning=PulseTrain(frequency_hz=4.0), device=Omega7Config(servo_rate_hz=4.0))
    assert info.value.field == "warning.frequency_hz"


def test_replace_revalidates():
    cfg = HapticConfig().replace(sigma_gate_n=0.3)
    assert cfg.sigma_gate_n == 0.3
    with pytest.raises(ConfigError):
        cfg.replace(gain=0.0)


def test_preset_not_found_lists_available():
    with pytest.raises(PresetNotFound) as info:
        load_preset("papr")
    assert info.value.name == "papr"
    assert "paper" in info.value.available and "paper" in str(info.value)


def test_missing_toml_path(tmp_path: Path):
    with pytest.raises(PresetNotFound):
        load_preset(tmp_path / "absent.toml")


def test_load_from_path(tmp_path: Path):
    p = tmp_path / "mine.toml"
    p.write_text('gain = 2.0\n[smoother]\nkind = "kalman"\n[device]\nservo_rate_hz = 500.0\n')
    cfg = load_preset(p)
    assert cfg.gain == 2.0 and cfg.smoother.kind == "kalman" and cfg.device.servo_rate_hz == 500


@pytest.mark.parametrize(
    ("text", "unknown"),
    [
        ("gane = 2.0\n", ["gane"]),
        ("[smoother]\nwindw = 5\n", ["windw"]),
        ("[device]\nforce_max = 5\nrate = 1\n", ["force_max", "rate"]),
    ],
)
def test_unknown_keys_are_listed_with_valid_ones(tmp_path: Path, text, unknown):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(PresetFormatError) as info:
        load_preset(p)
    assert info.value.unknown == unknown
    assert info.value.valid and all(u in str(info.value) for u in unknown)


def test_invalid_toml_and_non_table_section(tmp_path: Path):
    p = tmp_path / "broken.toml"
    p.write_text("gain = = 2\n")
    with pytest.raises(PresetFormatError, match="not valid TOML"):
        load_preset(p)
    p.write_text("smoother = 5\n")
    with pytest.raises(PresetFormatError, match="table"):
        load_preset(p)


def test_bad_value_in_preset_is_a_config_error(tmp_path: Path):
    p = tmp_path / "bad.toml"
    p.write_text("[warning]\nduty = 2.0\n")
    with pytest.raises(ConfigError) as info:
        load_preset(p)
    assert info.value.field == "warning.duty"
