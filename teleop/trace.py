"""The trace: one row per control tick (trace.csv) and one record per estimate (estimates.csv).

Columns carry their unit (SI): `_n` newtons, `_m` metres, `_rad` radians, `_s` seconds;
flags are 0/1; bands are green | yellow | red | unknown ("none" before the first estimate).
Per instrument (`left`, `right`): the true contact force, the estimate in effect, its
sigma, whether its number is shown (not withheld), the shown band and the true band, the
warning flag, the force the virtual Omega 7 renders and the haptic mode (numeric | warning
| idle | none), the measured tip position, the tip target, the jaw target, the dynamic RCM
error and the port clearance (> 0: the shaft is inside the port). For the camera: its RCM
error, port clearance, position and optical axis. Then the slave each master drives
(`mode_<master>`), the shaft clearance of the accepted solution, the clamp and collision
counts of the tick and its event lines (';'-separated).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from robot.geometry import SIDES

if TYPE_CHECKING:
    from robot.sim.simulation import SimReading
    from teleop.clamp import ClampResult
    from teleop.mapping import MappingStep

__all__ = ["ESTIMATE_COLUMNS", "TRACE_COLUMNS", "EstimateRecord", "TraceRow", "format_value"]

_PER_SIDE = (
    "force_true_{s}_n", "force_est_{s}_n", "sigma_{s}_n", "shown_{s}", "band_{s}",
    "band_true_{s}", "warning_{s}", "haptic_cmd_{s}_n", "haptic_mode_{s}",
    "tip_{s}_x_m", "tip_{s}_y_m", "tip_{s}_z_m",
    "target_{s}_x_m", "target_{s}_y_m", "target_{s}_z_m", "jaw_{s}_rad",
    "rcm_error_{s}_m", "port_clearance_{s}_m",
)  # fmt: skip
TRACE_COLUMNS: tuple[str, ...] = (
    "t_s",
    *(c.format(s=s) for s in SIDES for c in _PER_SIDE),
    "rcm_error_camera_m", "port_clearance_camera_m",
    "camera_x_m", "camera_y_m", "camera_z_m", "view_x", "view_y", "view_z",
    "mode_left", "mode_right",
    "shaft_clearance_min_m", "clamps", "collisions", "events",
)  # fmt: skip
"""The trace.csv header, in order."""

ESTIMATE_COLUMNS = (
    "side", "t_exposure_s", "t_effect_s", "force_est_n", "sigma_n", "withheld", "in_view",
    "force_true_n",
)  # fmt: skip


class EstimateRecord(NamedTuple):
    """One estimate: side, exposure and effect times [s], the estimate [N], sigma [N],
    withheld / in-view flags, and the true force at the exposure [N]."""

    side: str
    t_exposure_s: float
    t_effect_s: float
    force_est_n: float
    sigma_n: float
    withheld: bool
    in_view: bool
    force_true_n: float


def true_band(force_n: float, green_max_n: float, red_min_n: float) -> str:
    """The band of a true force [N] (the same edges as the haptic bands)."""
    if force_n >= red_min_n:
        return "red"
    return "yellow" if force_n >= green_max_n else "green"


def format_value(v: object) -> str:
    """How a value is written in the CSV (floats with 9 significant digits)."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else format(v, ".9g")
    return str(v)


class TraceRow:
    """Builds one row (a tuple in TRACE_COLUMNS order)."""

    @staticmethod
    def build(
        t_s: float,
        reading: SimReading,
        res: ClampResult,
        step: MappingStep,
        channels: dict,
        events: list[str],
        loop: object,
    ) -> tuple:
        cfg = loop.haptic_config  # type: ignore[attr-defined]
        out: list[object] = [float(t_s)]
        targets = res.targets
        for k, s in enumerate(SIDES):
            ch = channels[s]
            tool = reading.tools[s]
            est, cmd = ch.estimate, ch.command
            f_true = float(tool.contact.force_n)
            tip = tool.T_world_tip[:3, 3]
            tgt = targets.tip_left_w if s == "left" else targets.tip_right_w
            out += [
                f_true,
                float(est.force_n) if est else math.nan,
                float(est.sigma_n) if est else math.nan,
                bool(cmd is not None and cmd.force_display_n is not None),
                cmd.band.value if cmd else "none",
                true_band(f_true, cfg.green_max_n, cfg.red_min_n),
                bool(cmd is not None and cmd.warning),
                float(np.linalg.norm(ch.device.rendered_force_n)),
                cmd.mode.value if cmd else "none",
                float(tip[0]), float(tip[1]), float(tip[2]),
                float(tgt[0]), float(tgt[1]), float(tgt[2]),
                float(targets.jaw_rad[k]),
                float(tool.shaft.rcm_error_m),
                float(tool.shaft.port_clearance_m),
            ]  # fmt: skip
        cam = reading.T_world_camera
        collisions = len(getattr(reading, "shaft_contacts", ()) or ())
        clamps = sum(1 for e in events if not e.startswith(("mode:", "gripper:", "start_")))
        out += [
            float(reading.camera_shaft.rcm_error_m),
            float(reading.camera_shaft.port_clearance_m),
            float(cam[0, 3]), float(cam[1, 3]), float(cam[2, 3]),
            float(-cam[0, 2]), float(-cam[1, 2]), float(-cam[2, 2]),
            step.modes.get("left", ""), step.modes.get("right", ""),
            float(res.clearance_min_m),
            clamps,
            collisions,
            ";".join(events),
        ]  # fmt: skip
        return tuple(out)
