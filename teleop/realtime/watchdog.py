"""The haptic watchdog: which command the haptic I/O worker may render now.

The worker renders the latest published command (zero-order hold) only while the estimate it
came from is fresh: its frame's exposure is at most `stale_after_s` x dilation old. Past
that (the inference thread stalled, or nothing came yet) it renders the warning cue: no
magnitude, the warning pulse train. So a stale magnitude is never rendered, and the switch
happens at the first I/O tick after the deadline: within stale_after_s x dilation + one I/O
period of the last fresh exposure. Before the first estimate, for one stale period after the
start, the cue is neutral (nothing rendered, no warning); after that, the warning.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from haptics.bands import Band, Gate
from haptics.command import HapticCommand, Mode
from haptics.warning import PulseTrain
from teleop.realtime.frame import CommandSet

__all__ = ["Cue", "select_cue"]


class Cue(NamedTuple):
    command: HapticCommand
    state: str  # "fresh" | "stale" | "starting" | "no_estimate"
    age_s: float  # now - exposure of the estimate behind it [s] (nan: none)


def select_cue(
    latest: CommandSet | None,
    side: str,
    now_s: float,
    stale_after_s: float,
    warning: PulseTrain,
    t_start_s: float,
) -> Cue:
    """The command to render for `side` at wall time now_s [s] (see the module docstring)."""
    if latest is None or side not in latest.commands:
        if now_s - t_start_s <= stale_after_s:
            return Cue(HapticCommand(0.0, Mode.IDLE, None, now_s), "starting", math.nan)
        return Cue(_warning(warning, now_s), "no_estimate", math.nan)
    age_s = now_s - latest.t_exposure_s
    if not (age_s <= stale_after_s):  # also catches a NaN exposure
        return Cue(_warning(warning, now_s), "stale", age_s)
    return Cue(latest.commands[side], "fresh", age_s)


def _warning(pattern: PulseTrain, t_s: float) -> HapticCommand:
    return HapticCommand(0.0, Mode.WARNING, pattern, t_s, Band.UNKNOWN, Gate.INVALID, None)
