"""Configuration of the haptic mapping, smoothers and virtual device; TOML presets.

Every field carries its unit in its name (or is unitless and says so); every value is checked
in __post_init__ and a bad one raises ConfigError naming the field, the value and the valid
range. `load_preset("paper")` (or a path to a .toml file) builds a HapticConfig from TOML:
top-level keys are HapticConfig's scalar fields, and the sections [warning], [smoother] and
[device] fill the nested configs. The laws these numbers parameterise are documented in
haptics/laws.py, haptics/bands.py and haptics/warning.py.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from haptics.bands import FORCE_RANGE_MAX_N, GREEN_MAX_N, RED_MIN_N
from haptics.errors import ConfigError, PresetFormatError, PresetNotFound
from haptics.validation import number as _number
from haptics.warning import PulseTrain

__all__ = [
    "KALMAN_MODELS",
    "SMOOTHER_KINDS",
    "HapticConfig",
    "Omega7Config",
    "SmootherConfig",
    "available_presets",
    "load_preset",
]

SMOOTHER_KINDS = ("mean", "kalman", "none")
KALMAN_MODELS = ("constant_velocity", "random_walk")


@dataclass(frozen=True)
class Omega7Config:
    """Envelope and servo of the (virtual) Force Dimension Omega 7.

    Defaults are the published envelope (CHAI3D specs): 12 N translation, 8 N gripper,
    0.075 m workspace radius, 30 deg gripper opening. servo_rate_hz: the servo loop [Hz]
    (1 kHz by default; the paper's driver consumed commands at 4 Hz). slew_rate_n_per_s:
    the fastest change of the rendered translational force vector [N/s] (the norm of its
    change per tick is at most slew_rate_n_per_s / servo_rate_hz; inf = no limit).
    gripper_slew_rate_n_per_s: the same for the gripper force [N/s].
    """

    servo_rate_hz: float = 1000.0
    force_max_n: float = 12.0
    gripper_force_max_n: float = 8.0
    workspace_radius_m: float = 0.075
    gripper_angle_max_rad: float = math.radians(30.0)
    slew_rate_n_per_s: float = 200.0
    gripper_slew_rate_n_per_s: float = 150.0

    def __post_init__(self) -> None:
        _number("device.servo_rate_hz", self.servo_rate_hz, 0.0, 20000.0, lo_open=True)
        _number("device.force_max_n", self.force_max_n, 0.0, 100.0, lo_open=True)
        _number("device.gripper_force_max_n", self.gripper_force_max_n, 0.0, 100.0, lo_open=True)
        _number("device.workspace_radius_m", self.workspace_radius_m, 0.0, 1.0, lo_open=True)
        _number(
            "device.gripper_angle_max_rad", self.gripper_angle_max_rad, 0.0, math.pi, lo_open=True
        )
        _number(
            "device.slew_rate_n_per_s",
            self.slew_rate_n_per_s,
            0.0,
            1e6,
            lo_open=True,
            allow_inf=True,
        )
        _number(
            "device.gripper_slew_rate_n_per_s",
            self.gripper_slew_rate_n_per_s,
            0.0,
            1e6,
            lo_open=True,
            allow_inf=True,
        )


@dataclass(frozen=True)
class SmootherConfig:
    """Which smoother runs on the estimates before the mapping, and its parameters.

    kind: "mean" (the paper: mean of the last `window` valid estimates), "kalman" (filterpy,
    each sample weighted by R = max(sigma, sigma_floor_n)^2, NaN = missing -> predict only)
    or "none". kalman_model: "constant_velocity" (state force, rate; white-acceleration
    noise of spectral density kalman_q [N^2/s^3]) or "random_walk" (state force; white rate
    noise of spectral density kalman_q [N^2/s]). The default q = 0.05 halves the mean-5 step
    lag at 6 Hz for ~1.3x its noise (python -m haptics.bench).
    kalman_init_rate_sigma_n_per_s: prior std of the force rate [N/s] before the first sample
    (constant_velocity only; the force starts at the sample).
    """

    kind: str = "mean"
    window: int = 5
    kalman_model: str = "constant_velocity"
    kalman_q: float = 0.05
    sigma_floor_n: float = 0.02
    kalman_init_rate_sigma_n_per_s: float = 5.0

    def __post_init__(self) -> None:
        if self.kind not in SMOOTHER_KINDS:
            raise ConfigError("smoother.kind", self.kind, f"one of {list(SMOOTHER_KINDS)}")
        if (
            isinstance(self.window, bool)
            or not isinstance(self.window, int)
            or not (1 <= self.window <= 100)
        ):
            raise ConfigError("smoother.window", self.window, "an integer in [1, 100]")
        if self.kalman_model not in KALMAN_MODELS:
            raise ConfigError(
                "smoother.kalman_model", self.kalman_model, f"one of {list(KALMAN_MODELS)}"
            )
        _number("smoother.kalman_q", self.kalman_q, 0.0, 1e6, lo_open=True)
        _number("smoother.sigma_floor_n", self.sigma_floor_n, 0.0, 10.0, lo_open=True)
        _number(
            "smoother.kalman_init_rate_sigma_n_per_s",
            self.kalman_init_rate_sigma_n_per_s,
            0.0,
            1e3,
            lo_open=True,
        )


@dataclass(frozen=True)
class HapticConfig:
    """The force -> haptic-command mapping, band gating and warning (laws in haptics.laws).

    force_max_pred_n: largest force the estimator predicts [N] (the 0-5 N trained range);
        estimates are clipped to [clip_min_n, force_max_pred_n] before scaling.
    device_force_max_n: device force the top of the predicted range maps onto [N], at most
        the device's force_max_n (which the device multiplies the unitless command by).
    gain: k [-], multiplies the normalised force. deadband: delta [-], subtracted from the
        gained magnitude (cues below it are zero). tau_s: first-order smoothing time constant
        [s] (0 = off). u_max: saturation of the unitless command [-], in (0, 1].
    sigma_half_n: sigma at which the effective gain halves [N] (inf = no scheduling).
    sigma_gate_n: sigma above which the numeric cue is withheld [N] (the 95th percentile of
        sigma on validation, passed in; inf = no sigma gate).
    force_min_valid_n: estimates below this [N] are out of range (UNKNOWN, warning).
    green_max_n, red_min_n: band edges [N]: Green < green_max_n <= Yellow < red_min_n <= Red;
        the project's definition (haptics.bands: 3.0 / 4.5 N) unless moved here.
    update_rate_hz: nominal estimate cadence [Hz] (60 FPS / 10 = 6 Hz), used for lag figures.
    """

    force_max_pred_n: float = FORCE_RANGE_MAX_N
    device_force_max_n: float = 12.0
    gain: float = 1.0
    deadband: float = 0.02
    tau_s: float = 0.05
    u_max: float = 1.0
    sigma_half_n: float = 0.5
    sigma_gate_n: float = math.inf
    clip_min_n: float = 0.0
    force_min_valid_n: float = -0.5
    green_max_n: float = GREEN_MAX_N
    red_min_n: float = RED_MIN_N
    update_rate_hz: float = 6.0
    warning: PulseTrain = field(default_factory=PulseTrain)
    smoother: SmootherConfig = field(default_factory=SmootherConfig)
    device: Omega7Config = field(default_factory=Omega7Config)

    def __post_init__(self) -> None:
        # the nested configs first: device.force_max_n bounds device_force_max_n below
        for name, cls in (
            ("warning", PulseTrain),
            ("smoother", SmootherConfig),
            ("device", Omega7Config),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(name, getattr(self, name), f"a {cls.__name__}")
        _number("force_max_pred_n", self.force_max_pred_n, 0.0, 1e3, lo_open=True)
        _number(
            "device_force_max_n",
            self.device_force_max_n,
            0.0,
            self.device.force_max_n,
            lo_open=True,
        )
        _number("gain", self.gain, 0.0, 100.0, lo_open=True)
        _number("deadband", self.deadband, 0.0, 1.0, hi_open=True)
        _number("tau_s", self.tau_s, 0.0, 10.0)
        _number("u_max", self.u_max, 0.0, 1.0, lo_open=True)
        _number("sigma_half_n", self.sigma_half_n, 0.0, 1e3, lo_open=True, allow_inf=True)
        _number("sigma_gate_n", self.sigma_gate_n, 0.0, 1e3, lo_open=True, allow_inf=True)
        _number(
            "clip_min_n",
            self.clip_min_n,
            -self.force_max_pred_n,
            self.force_max_pred_n,
            hi_open=True,
        )
        _number("green_max_n", self.green_max_n, -1e3, 1e3)
        _number("red_min_n", self.red_min_n, self.green_max_n, 1e3, lo_open=True)
        _number("force_min_valid_n", self.force_min_valid_n, -1e3, self.green_max_n, hi_open=True)
        _number("update_rate_hz", self.update_rate_hz, 0.0, 1e4, lo_open=True)
        if self.warning.min_render_rate_hz() > self.device.servo_rate_hz:
            # the servo must show at least one on and one off sample in every pulse period
            f_max_hz = (
                self.device.servo_rate_hz
                * self.warning.frequency_hz
                / (self.warning.min_render_rate_hz())
            )
            raise ConfigError(
                "warning.frequency_hz",
                self.warning.frequency_hz,
                f"<= {f_max_hz:g} Hz at duty {self.warning.duty} for a "
                f"{self.device.servo_rate_hz:g} Hz servo",
            )

    def replace(self, **changes: Any) -> HapticConfig:
        """A copy with some fields changed (validated again), e.g. replace(sigma_gate_n=0.3)."""
        return dataclasses.replace(self, **changes)


_SECTIONS: dict[str, type] = {
    "warning": PulseTrain,
    "smoother": SmootherConfig,
    "device": Omega7Config,
}


def available_presets() -> list[str]:
    """Names of the presets shipped in haptics/presets (without .toml)."""
    root = resources.files("haptics.presets")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def _fields(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def load_preset(name_or_path: str | Path) -> HapticConfig:
    """A HapticConfig from a shipped preset name ("paper", "default") or a .toml path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise PresetNotFound(str(name_or_path), available_presets())
        source, text = str(path), path.read_text(encoding="utf-8")
    else:
        names = available_presets()
        if str(name_or_path) not in names:
            raise PresetNotFound(str(name_or_path), names)
        source = f"{name_or_path}.toml"
        text = resources.files("haptics.presets").joinpath(source).read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PresetFormatError(source, f"not valid TOML ({exc})") from None
    top_valid = [f for f in _fields(HapticConfig) if f not in _SECTIONS]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key in _SECTIONS:
            cls = _SECTIONS[key]
            if not isinstance(value, dict):
                raise PresetFormatError(source, f"[{key}] must be a table")
            unknown = sorted(set(value) - set(_fields(cls)))
            if unknown:
                raise PresetFormatError(
                    source, f"unknown keys {unknown} in [{key}]", unknown, _fields(cls)
                )
            kwargs[key] = cls(**value)
        elif key in top_valid:
            kwargs[key] = value
        else:
            raise PresetFormatError(
                source, f"unknown key {key!r}", [key], top_valid + [f"[{s}]" for s in _SECTIONS]
            )
    return HapticConfig(**kwargs)
