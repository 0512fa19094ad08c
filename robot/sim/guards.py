"""Run-time guards: MuJoCo warnings, divergence (NaN, exploding force), punch-through."""

from __future__ import annotations

import mujoco
import numpy as np

from robot.errors import MujocoWarning, SimulationDiverged, ToolPunchedThrough

__all__ = [
    "check_finite",
    "check_force",
    "check_punch_through",
    "check_step",
    "check_warnings",
    "warning_counts",
]

_WARNING_NAMES = [
    name.removeprefix("mjWARN_").lower()
    for name, value in sorted(mujoco.mjtWarning.__members__.items(), key=lambda kv: int(kv[1]))
    if name != "mjNWARNING"
]


def warning_counts(data: mujoco.MjData) -> dict[str, int]:
    """MuJoCo's warning counters that are non-zero, by name (e.g. {'badqacc': 3})."""
    numbers = data.warning.number
    return {name: int(numbers[i]) for i, name in enumerate(_WARNING_NAMES) if numbers[i]}


_STATE_WARNINGS = ("badqpos", "badqvel", "badqacc")


def check_warnings(data: mujoco.MjData, time_s: float | None = None) -> None:
    """Raise on any non-zero MuJoCo warning counter.

    MuJoCo resets the state itself when it finds a NaN/inf/huge qpos, qvel or qacc; that is a
    divergence (SimulationDiverged), not something to step on from. Other warnings (contact or
    constraint buffer full, bad ctrl) raise MujocoWarning. `time_s` defaults to data.time.
    """
    if not data.warning.number.any():
        return
    counts = warning_counts(data)
    t = data.time if time_s is None else time_s
    bad = [w for w in _STATE_WARNINGS if w in counts]
    if bad:
        raise SimulationDiverged(
            f"MuJoCo found a NaN/inf/huge {bad[0][3:]} ({bad[0]} warning) and reset the state", t
        )
    raise MujocoWarning(counts, t)


def check_step(data: mujoco.MjData, time_s: float) -> None:
    """All state checks after one mj_step of the state at `time_s` [s]."""
    check_warnings(data, time_s)
    check_finite(data)


def check_finite(data: mujoco.MjData) -> None:
    """Raise SimulationDiverged if the state holds NaN or inf."""
    for name in ("qpos", "qvel", "qacc", "actuator_force"):  # NaN forces hold a robot still
        arr = getattr(data, name)
        if not np.isfinite(arr.sum()):  # one reduction; NaN/inf anywhere poisons the sum
            if not np.all(np.isfinite(arr)):
                raise SimulationDiverged(f"non-finite {name}", data.time)


def check_force(force_n: float, limit_n: float, time_s: float, tool: str) -> None:
    """Raise SimulationDiverged when a contact force explodes past `limit_n` [N]."""
    if not np.isfinite(force_n) or force_n > limit_n:
        raise SimulationDiverged(
            f"exploding contact force on {tool!r} (limit {limit_n:.3g} N)", time_s, float(force_n)
        )


def check_punch_through(
    tool: str,
    tip_low_w: np.ndarray,
    vertices_w: np.ndarray,
    normal_w: np.ndarray,
    surface_offset_m: float,
    limit_m: float,
    time_s: float,
    reach_m: float,
) -> None:
    """Raise ToolPunchedThrough when the tip's lowest point lies below the shell under it.

    `h` is each vertex's height above the tip's lowest point along the undeformed normal. A
    tip resting on the shell has the vertices right under it (within `reach_m` [m] in the
    plane) at h ~ -surface_offset_m (the flex radius); a tip that went through has all of
    them above it. Tips with no vertex within reach (off the shell) are ignored.
    """
    rel = vertices_w - tip_low_w
    h = rel @ normal_w
    lateral = np.linalg.norm(rel - np.outer(h, normal_w), axis=1)
    near = lateral <= reach_m
    if not np.any(near):
        return
    below_m = float(h[near].min()) + surface_offset_m
    if below_m > limit_m:
        raise ToolPunchedThrough(tool, time_s, below_m, limit_m)
