"""Force-depth curves of the bench indentation and how far one is from another.

The ground truth is the 2 mm reference shell (tissue preset ``shell_2mm``): its loading curve
at the bench scene's contact site, stored in robot/sim/presets/shell_2mm_force_depth.json
(`python examples/bench_indent.py --physics shell_2mm --sweep --save-curve PATH` writes it,
~40 s; a slow test checks it is current). A faster shell is sound when its curve stays within
3 % of that one over 0.5-5 N and its loading and unloading agree within 2 %.

Usage::

    from robot.sim.bench_scene import BenchScene
    from robot.sim.force_depth import indentation_sweep, reference_curve

    sweep = indentation_sweep(BenchScene(), depth_m=0.0108)   # load to 10.8 mm and back
    sweep.deviation_from(reference_curve())                   # max |dF| / F_ref over 0.5-5 N
    sweep.hysteresis()                                        # max |F_unload - F_load| / F_load
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from robot.errors import InvalidSimOption

if TYPE_CHECKING:
    from robot.sim.bench_scene import BenchScene

__all__ = [
    "REFERENCE_CURVE_PATH",
    "ForceDepthCurve",
    "IndentationSweep",
    "indentation_sweep",
    "reference_curve",
    "save_reference_curve",
]

REFERENCE_CURVE_PATH = Path(__file__).with_name("presets") / "shell_2mm_force_depth.json"
"""The 2 mm reference shell's loading curve at the bench contact site."""


class ForceDepthCurve(NamedTuple):
    """Force [N] against depth [m] along the tool axis, depth increasing."""

    depth_m: np.ndarray
    force_n: np.ndarray

    def force_at(self, depth_m: np.ndarray) -> np.ndarray:
        """Force at the given depths [N] (linear interpolation)."""
        return np.interp(depth_m, self.depth_m, self.force_n)

    def depth_at(self, force_n: np.ndarray) -> np.ndarray:
        """Depth where the curve first reaches each force [m] (on its running maximum)."""
        peak = np.maximum.accumulate(self.force_n)
        rising = np.r_[True, np.diff(peak) > 0]
        return np.interp(force_n, peak[rising], self.depth_m[rising])

    def deviation_from(
        self, reference: ForceDepthCurve, lo_n: float = 0.5, hi_n: float = 5.0
    ) -> float:
        """Largest |F - F_ref| / F_ref at the reference's depths where lo_n <= F_ref <= hi_n."""
        sel = (reference.force_n >= lo_n) & (reference.force_n <= hi_n)
        if not sel.any():
            raise InvalidSimOption("reference curve", f"{lo_n}-{hi_n} N", "forces in the range")
        f_ref = reference.force_n[sel]
        if self.depth_m[-1] < reference.depth_m[sel][-1]:
            raise InvalidSimOption(
                "curve depth",
                float(self.depth_m[-1]),
                f">= {reference.depth_m[sel][-1]:.4f} m (the reference's at {hi_n} N)",
            )
        return float(np.max(np.abs(self.force_at(reference.depth_m[sel]) - f_ref) / f_ref))

    def resampled(self, step_m: float = 5e-5) -> ForceDepthCurve:
        """The curve at depths 0, step, 2 step, ... up to its deepest sample."""
        depth = np.arange(0.0, self.depth_m[-1], step_m)
        return ForceDepthCurve(depth, self.force_at(depth))

    def to_json(self) -> dict:
        return {
            "depth_m": [round(float(x), 8) for x in self.depth_m],
            "force_n": [round(float(x), 6) for x in self.force_n],
        }


def _curve(depth_m: np.ndarray, force_n: np.ndarray) -> ForceDepthCurve:
    order = np.argsort(depth_m, kind="stable")
    return ForceDepthCurve(np.asarray(depth_m)[order], np.asarray(force_n)[order])


class IndentationSweep(NamedTuple):
    """One ramped load to a depth and the unload back (per-step samples, measured depth)."""

    load: ForceDepthCurve
    unload: ForceDepthCurve
    ramp_min_step_n: float
    """Smallest step-to-step force change while the loading command still moved [N]
    (< 0: the force dropped once while the tool went deeper)."""
    steps: int
    sim_time_s: float

    def deviation_from(
        self, reference: ForceDepthCurve, lo_n: float = 0.5, hi_n: float = 5.0
    ) -> float:
        """The loading curve's largest relative force deviation from `reference`."""
        return self.load.deviation_from(reference, lo_n, hi_n)

    def hysteresis(self, min_force_n: float = 0.5) -> float:
        """Largest |F_unload - F_load| / F_load at the loading depths where F_load >= min."""
        f_un = self.unload.force_at(self.load.depth_m)
        sel = self.load.force_n >= min_force_n
        return float(np.max(np.abs(f_un[sel] - self.load.force_n[sel]) / self.load.force_n[sel]))


def indentation_sweep(scene: BenchScene, depth_m: float = 0.0108) -> IndentationSweep:
    """Load `scene` (fresh, tool above the tissue) to `depth_m` [m] at its ramp speed, then
    unload to its start clearance; each phase runs until settled."""
    scene.set_target(depth_m=depth_m)
    load = scene.run_until_settled()
    scene.set_target(depth_m=-scene.config.clearance_m)
    unload = scene.run_until_settled()
    rows = [np.array([(s.depth_m, s.force_n, s.depth_cmd_m) for s in ss]) for ss in (load, unload)]
    ramping = np.r_[True, np.diff(rows[0][:, 2]) > 0]
    return IndentationSweep(
        _curve(rows[0][:, 0], rows[0][:, 1]),
        _curve(rows[1][:, 0], rows[1][:, 1]),
        float(np.diff(rows[0][ramping, 1]).min()),
        len(load) + len(unload),
        scene.time_s,
    )


def save_reference_curve(curve: ForceDepthCurve, path: Path, preset: str) -> None:
    """Write a loading curve, resampled every 0.05 mm, as the reference JSON (`preset`: the
    tissue it came from)."""
    data = {
        "preset": preset,
        "site": "bench scene (robot.sim.bench_scene), fine-zone centre, 20 deg tool tilt",
        **curve.resampled().to_json(),
    }
    Path(path).write_text(json.dumps(data) + "\n")


def reference_curve(path: Path = REFERENCE_CURVE_PATH) -> ForceDepthCurve:
    """The stored loading curve of the 2 mm reference shell."""
    data = json.loads(Path(path).read_text())
    return ForceDepthCurve(np.array(data["depth_m"]), np.array(data["force_n"]))
