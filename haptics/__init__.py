"""Force-to-haptic-command mapping, band gating, warnings and the virtual Omega 7."""

from haptics.bands import (
    BAND_NAMES,
    FORCE_RANGE_MAX_N,
    GREEN_MAX_N,
    RED_MIN_N,
    Band,
    Gate,
    Gating,
    band_indices,
    band_of,
    classify,
)
from haptics.command import ForceEstimateLike, ForceSample, HapticCommand, Mode
from haptics.config import (
    HapticConfig,
    Omega7Config,
    SmootherConfig,
    available_presets,
    load_preset,
)
from haptics.device import DeviceState, HapticDevice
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
from haptics.mapper import HapticMapper, step_lag_bound_s
from haptics.mapping import FilterState, MappingStep, map_force
from haptics.omega7 import RenderLog, VirtualOmega7
from haptics.smoothers import KalmanSmoother, MeanSmoother, PassThrough, Smoother, make_smoother
from haptics.warning import PulseTrain

__all__ = [
    "BAND_NAMES",
    "FORCE_RANGE_MAX_N",
    "GREEN_MAX_N",
    "RED_MIN_N",
    "Band",
    "ConfigError",
    "DeviceAlreadyConnected",
    "DeviceCommandError",
    "DeviceNotConnected",
    "DeviceState",
    "FilterState",
    "ForceEstimateLike",
    "ForceSample",
    "Gate",
    "Gating",
    "HapticCommand",
    "HapticConfig",
    "HapticDevice",
    "HapticMapper",
    "HapticsError",
    "InvalidForce",
    "KalmanSmoother",
    "MappingStep",
    "MeanSmoother",
    "Mode",
    "Omega7Config",
    "PassThrough",
    "PresetFormatError",
    "PresetNotFound",
    "PulseTrain",
    "RenderLog",
    "SimTimeError",
    "Smoother",
    "SmootherConfig",
    "VirtualOmega7",
    "available_presets",
    "band_indices",
    "band_of",
    "classify",
    "load_preset",
    "make_smoother",
    "map_force",
    "step_lag_bound_s",
]
