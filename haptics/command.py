"""What goes into and out of the mapping: a force estimate and a haptic command."""

from __future__ import annotations

from enum import Enum
from typing import NamedTuple, Protocol, runtime_checkable

from haptics.bands import Band, Gate
from haptics.warning import PulseTrain

__all__ = ["ForceEstimateLike", "ForceSample", "HapticCommand", "Mode"]


@runtime_checkable
class ForceEstimateLike(Protocol):
    """Anything with these attributes (perception's ForceEstimate fits; haptics imports nothing
    from perception): force_n [N], sigma_n [N] (1-sigma uncertainty), t_exposure_s [s]."""

    @property
    def force_n(self) -> float: ...

    @property
    def sigma_n(self) -> float: ...

    @property
    def t_exposure_s(self) -> float: ...


class ForceSample(NamedTuple):
    """A minimal force estimate: force_n [N], sigma_n [N], t_exposure_s [s] (mid-exposure)."""

    force_n: float
    sigma_n: float
    t_exposure_s: float


class Mode(Enum):
    NUMERIC = "numeric"  # a magnitude cue is rendered and the number shown
    WARNING = "warning"  # number withheld ("High/Unknown"): visual flag + pulse train
    IDLE = "idle"  # valid estimate inside the dead band: nothing rendered, number shown


class HapticCommand(NamedTuple):
    """One command to the haptic device.

    amplitude: unitless magnitude cue in [-u_max, u_max] (0 in WARNING; the device renders
        amplitude * its force range). mode: Mode. vibration: the pulse train to play (WARNING)
        or None. t_issued_s: when the command was issued [s]. band: the estimate's Band.
    gate: why the number is withheld (Gate.NONE when shown). force_display_n: the (smoothed,
        clipped) force to show [N], None when withheld.
    """

    amplitude: float
    mode: Mode
    vibration: PulseTrain | None
    t_issued_s: float
    band: Band = Band.UNKNOWN
    gate: Gate = Gate.NONE
    force_display_n: float | None = None

    @property
    def warning(self) -> bool:
        """True when the numeric value is withheld and the warning pattern plays."""
        return self.mode is Mode.WARNING
