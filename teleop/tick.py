"""What the loop hands its observers once per control tick (recorders, the meshcat view).

The loop fills a `TickState` after each control tick; observers (the trace writer, the replay
recorder, the live view) read it and must not keep references to its arrays.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

__all__ = ["InstrumentTick", "TickObserver", "TickState"]


class InstrumentTick(NamedTuple):
    """One instrument at one tick: true and shown force [N], sigma [N], band and cue."""

    force_true_n: float  # the simulator's tip-tissue contact force magnitude [N]
    force_est_n: float  # the estimate in effect [N]; nan before the first one
    sigma_n: float  # its uncertainty [N]; nan when none
    band: str  # "green" | "yellow" | "red" | "unknown"
    withheld: bool  # the number is withheld (High/Unknown): show no value
    haptic_cmd_n: float  # force rendered on the virtual Omega 7 [N]
    warning: bool  # the warning pattern is active
    tip_pos_m: tuple[float, float, float]  # tool-tip position in the world frame [m]


class TickState(NamedTuple):
    """The loop's state after one control tick."""

    t_s: float  # simulated time [s]
    q: np.ndarray  # Pinocchio configuration of the robot model, shape (nq,)
    tissue_vertices_m: np.ndarray  # deformed tissue surface, world frame, shape (n, 3) [m]
    instruments: dict[str, InstrumentTick]  # "left", "right"
    events: tuple[str, ...]  # clamp / collision events raised during this tick, one line each


class TickObserver(Protocol):
    """Anything the loop calls once per tick; `close` is called once when the run ends."""

    def on_tick(self, state: TickState) -> None: ...

    def close(self) -> None: ...
