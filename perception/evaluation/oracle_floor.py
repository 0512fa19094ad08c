"""The depth-oracle floor: how well ANY estimator that reads indentation depth can know the
force when the tissue's stiffness is drawn per sequence and is not visible.

A depth oracle knows each frame's exact indentation depth but not the specimen's stiffness;
its best guess is the mean force over the stiffness prior at that depth, E[F | depth]. Its
error on true forces is the floor an image-only estimator cannot beat from depth cues alone
(in the `cross-specimen` regime; in `specimen` it is close to 0: 0.008 N on the test frames of
`silsim dataset --scene robot --sequences 96 --seed 0`, 0.27 N on that data set as recorded
before the tissue's fine zone followed the pressing instrument, see docs/physics.md).

Two ways to get E[F | depth], one logic (`DepthOracle`: binned mean force vs depth, made
non-decreasing, interpolated):

- on a data set's own frames (`oracle_floor`): fitted on the training part's (depth, force)
  pairs, scored on the evaluated frames. This is `oracle_floor_mae_n` in metrics.json: the
  floor on the same frames as the model's figures. Needs the `depth_m` column.
- on bench ramps (`stiffness_floor`, `python examples/stiffness_floor.py`): one slow ramp to
  10.5 mm per stiffness draw of the generator's randomiser, the oracle the mean curve, scored
  on forces uniform in 0-5 N.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from perception.errors import InvalidConfig
from perception.evaluation.metrics import Proportion, band_metrics

__all__ = [
    "DEPTH_MAX_M",
    "DepthOracle",
    "OracleFloor",
    "StiffnessFloor",
    "fit_depth_oracle",
    "force_depth_curves",
    "oracle_estimates",
    "oracle_floor",
    "score_oracle",
    "stiffness_floor",
]

DEPTH_MAX_M = 0.0105
"""Deepest point of the bench ramps [m] (past 5 N at the softest draw)."""


class DepthOracle(NamedTuple):
    """E[F | depth]: bin centres [m] and the non-decreasing mean force there [N]."""

    depth_m: np.ndarray
    force_n: np.ndarray

    def predict(self, depth_m: np.ndarray) -> np.ndarray:
        """Force [N] at each depth [m] (flat beyond the fitted range)."""
        return np.interp(np.asarray(depth_m, np.float64), self.depth_m, self.force_n)


def _isotonic(y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted pool-adjacent-violators: the closest non-decreasing sequence."""
    vals, weights, counts = [], [], []
    for yi, wi in zip(y, w, strict=True):
        vals.append(float(yi))
        weights.append(float(wi))
        counts.append(1)
        while len(vals) > 1 and vals[-2] > vals[-1]:
            wsum = weights[-2] + weights[-1]
            merged = (vals[-2] * weights[-2] + vals[-1] * weights[-1]) / wsum
            c = counts[-2] + counts[-1]
            del vals[-1], weights[-1], counts[-1]
            vals[-1], weights[-1], counts[-1] = merged, wsum, c
    return np.repeat(vals, counts)


def fit_depth_oracle(depth_m, force_n, bin_m: float = 0.0002) -> DepthOracle:
    """Binned mean force per `bin_m` of depth [m], made non-decreasing (more depth never
    means less force on average), from (depth [m], force [N]) pairs; NaN depths are skipped."""
    d = np.asarray(depth_m, np.float64)
    f = np.asarray(force_n, np.float64)
    keep = np.isfinite(d) & np.isfinite(f)
    d, f = d[keep], f[keep]
    if d.size < 2:
        raise InvalidConfig("depth_m", int(d.size), ">= 2 finite (depth, force) pairs")
    if not bin_m > 0:
        raise InvalidConfig("bin_m", bin_m, "> 0")
    k = np.floor(d / bin_m).astype(np.int64)
    bins, inverse, counts = np.unique(k, return_inverse=True, return_counts=True)
    sums = np.bincount(inverse, weights=f)
    centres = np.array([np.mean(d[inverse == i]) for i in range(len(bins))])
    return DepthOracle(centres, _isotonic(sums / counts, counts.astype(np.float64)))


class OracleFloor(NamedTuple):
    """The depth oracle's error on the evaluated frames, and its Red-band rates there: a held
    level a hair above 4.5 N is missed by an error of a few hundredths of a newton, so even
    this oracle's Miss-Red is the floor of the model's, not 0."""

    mae_n: float
    rmse_n: float
    n_frames: int
    n_fit_frames: int
    mae_by_1n_bin: dict[str, float]
    method: str
    miss_red: Proportion
    false_red: Proportion


def _by_bin(y: np.ndarray, err: np.ndarray) -> dict[str, float]:
    out = {}
    for lo in range(5):
        m = (y >= lo) & ((y < lo + 1) if lo < 4 else (y <= 5.5))
        if m.any():
            out[f"{lo}-{lo + 1}"] = round(float(np.mean(np.abs(err[m]))), 4)
    return out


def oracle_estimates(fit_depth_m, fit_force_n, eval_depth_m) -> np.ndarray:
    """The oracle fitted on one part's frames (training): its force [N] at each depth of
    another's, NaN where that depth is unknown."""
    oracle = fit_depth_oracle(fit_depth_m, fit_force_n)
    d = np.asarray(eval_depth_m, np.float64)
    if not np.isfinite(d).any():
        raise InvalidConfig("eval_depth_m", "all NaN", "finite depths for the evaluated frames")
    return np.where(np.isfinite(d), oracle.predict(np.nan_to_num(d)), np.nan)


def score_oracle(estimates, eval_force_n, n_fit_frames: int) -> OracleFloor:
    """The floor from the oracle's estimates on the evaluated frames (`oracle_estimates`;
    a NaN estimate, an unknown depth, is not scored)."""
    every = np.asarray(estimates, np.float64)
    y = np.asarray(eval_force_n, np.float64)
    keep = np.isfinite(every)
    estimate = every[keep]
    err = estimate - y[keep]
    bands = band_metrics(y[keep], estimate)
    return OracleFloor(
        float(np.mean(np.abs(err))),
        float(math.sqrt(np.mean(err**2))),
        int(keep.sum()),
        int(n_fit_frames),
        _by_bin(y[keep], err),
        "E[force | depth] from the training part (0.2 mm bins, non-decreasing), on these frames",
        bands.miss_red,
        bands.false_red,
    )


def oracle_floor(fit_depth_m, fit_force_n, eval_depth_m, eval_force_n) -> OracleFloor:
    """Fit the oracle on one part's frames (training) and score it on another's [N]."""
    n_fit = int(np.isfinite(np.asarray(fit_depth_m, np.float64)).sum())
    estimates = oracle_estimates(fit_depth_m, fit_force_n, eval_depth_m)
    return score_oracle(estimates, eval_force_n, n_fit)


# -- the bench-ramp version (examples/stiffness_floor.py) -------------------------------------


class StiffnessFloor(NamedTuple):
    draws: int
    force_at_6mm_n: list[float]
    """Force at 6 mm depth for each draw [N]: the spread the image cannot see."""
    depth_oracle_mae_n: float
    depth_oracle_mae_by_1n_bin: dict[str, float]


def force_depth_curves(draws: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(depth [m], force [N]) of one slow bench ramp per stiffness draw."""
    from robot.sim.bench_scene import BenchConfig, BenchScene

    curves = []
    for k in range(draws):
        with BenchScene(BenchConfig(size_px=32)) as scene:
            scene.randomizer().apply(seed + k)
            scene.set_target(depth_m=DEPTH_MAX_M)
            samples = scene.step(round(6.0 / scene.model.opt.timestep))
        curves.append(
            (np.array([s.depth_m for s in samples]), np.array([s.force_n for s in samples]))
        )
    return curves


def stiffness_floor(draws: int = 12, seed: int = 1000) -> StiffnessFloor:
    """The oracle (mean ramp curve over draws) scored on forces uniform in 0-5 N."""
    curves = force_depth_curves(draws, seed)
    grid = np.linspace(0.0, DEPTH_MAX_M, 400)
    forces = np.array([np.maximum.accumulate(np.interp(grid, d, f)) for d, f in curves])
    oracle = DepthOracle(grid, forces.mean(axis=0))  # equal weight per stiffness draw
    errors: dict[int, list[float]] = {}
    for curve in forces:
        for f_true in np.linspace(0.05, 4.95, 99):
            if curve[-1] >= f_true:
                depth = grid[int(np.searchsorted(curve, f_true))]
                errors.setdefault(int(f_true), []).append(abs(oracle.predict(depth) - f_true))
    every = [e for v in errors.values() for e in v]
    return StiffnessFloor(
        draws=draws,
        force_at_6mm_n=[round(float(np.interp(0.006, grid, c)), 3) for c in forces],
        depth_oracle_mae_n=float(np.mean(every)),
        depth_oracle_mae_by_1n_bin={
            f"{k}-{k + 1}": round(float(np.mean(v)), 3) for k, v in sorted(errors.items())
        },
    )
