"""What flows between the real-time workers: captured frames and published command sets.

Time stamps are wall-clock seconds (perf_counter) unless the name says `sim`. A frame's
`t_exposure_s` is its mid-exposure time: the instant the physics state it shows was captured
(the simulated camera's exposure is instantaneous); a command set's `t_issued_s` is when the
mapping published it. Latency = t_issued_s - t_exposure_s.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from haptics.command import HapticCommand

__all__ = ["CapturedFrame", "CommandSet"]


class CapturedFrame(NamedTuple):
    """One endoscope frame as it leaves capture."""

    image: np.ndarray  # RGB uint8 (H, W, 3)
    index: int  # frame number since the start (frame k shows simulated time ~k / 60 s)
    t_sim_s: float  # simulated time of the state shown [s]
    t_exposure_s: float  # wall time of the capture: mid-exposure [s]
    t_ready_s: float  # wall time the image was ready (rendered, read back) [s]
    truth: Mapping[str, Any]  # ground truth at exposure (e.g. true tip forces [N] per side)


class CommandSet(NamedTuple):
    """The haptic commands made from one frame, one per instrument (side)."""

    commands: Mapping[str, HapticCommand]
    frame_index: int  # the frame they were made from (-1: none)
    t_exposure_s: float  # that frame's mid-exposure time [s]
    t_issued_s: float  # when they were published [s]
    cause: str = ""  # why a neutral/warning set was issued instead of an estimate ("" if not)
    estimates: Mapping[str, Any] | None = None  # the estimates behind the commands, by side
