"""Confidence intervals that respect autocorrelation: the study's 1 s block bootstrap.

Frames of one sequence are correlated in time, so resampling single frames understates the
uncertainty. Each sequence is cut into consecutive, non-overlapping blocks of `block_s` of
its own time stamps; a bootstrap replicate draws as many blocks as there are, with
replacement, from all sequences, and recomputes the statistic on the frames of the drawn
blocks. The interval is the percentile interval of the replicates (seeded, so it repeats).

The statistics (MAE, RMSE, R2, bias, and the Bland-Altman proportional-bias slope: the least
squares slope of the difference on the mean) are sums over frames, so a replicate is a
weighted sum of per-block sums: 2,000 replicates of a few thousand frames take milliseconds.
The slope's interval here is the honest one for correlated frames; the normal-approximation
interval beside the slope in perception.evaluation.metrics.bland_altman treats every frame as
independent and is far narrower. `block_bootstrap_ratio` gives the ratio of two sums over the
same frames (the model's MAE over the depth oracle's) with both drawn from the same blocks,
so their correlation stays in the interval. `sequence_bootstrap_ratio` draws whole sequences
instead: where each sequence draws its own condition (a stiffness the model cannot see), the
ratio moves from one set of sequences to the next more than its frames' noise moves it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from perception.errors import InvalidConfig

__all__ = [
    "STATISTICS",
    "BootstrapCI",
    "block_bootstrap_ci",
    "block_bootstrap_ratio",
    "block_ids",
    "sequence_bootstrap_ratio",
]

STATISTICS = ("mae_n", "rmse_n", "r2", "bias_n", "prop_slope")

_CONSTANT_RTOL = 1e-10
"""Spread below this share of the sum of squares reads as a constant truth (R2 undefined)."""


class BootstrapCI(NamedTuple):
    """A statistic on all frames and its percentile interval over block-bootstrap replicates."""

    estimate: float
    low: float
    high: float
    level: float
    n_blocks: int
    n_boot: int
    block_s: float


def block_ids(t_s, sequence_ids, block_s: float = 1.0) -> np.ndarray:
    """Block index of every frame: consecutive `block_s` windows of each sequence's time."""
    if not block_s > 0:
        raise InvalidConfig("block_s", block_s, "> 0 [s]")
    t = np.asarray(t_s, np.float64)
    seq = np.asarray(sequence_ids)
    if t.shape != seq.shape:
        raise InvalidConfig("sequence_ids", f"{seq.size} id(s)", f"one per time stamp ({t.size})")
    out = np.empty(t.size, np.int64)
    next_id = 0
    for s in dict.fromkeys(seq.tolist()):
        m = seq == s
        local = np.floor((t[m] - t[m].min()) / block_s).astype(np.int64)
        _, dense = np.unique(local, return_inverse=True)
        out[m] = dense + next_id
        next_id += int(dense.max()) + 1
    return out


def _stats(sums: np.ndarray) -> dict[str, np.ndarray]:
    n, abs_e, sq_e, e, y, y2, m, m2, em = (sums[..., k] for k in range(9))
    n1 = np.maximum(n, 1)
    ss_tot = y2 - y * y / n1
    ss_m = m2 - m * m / n1  # spread of the Bland-Altman mean (p + y) / 2
    # relative to the sum of squares: a constant y leaves round-off there, not 0 (R2 ~ -1e16)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {
            "mae_n": abs_e / n,
            "rmse_n": np.sqrt(sq_e / n),
            "r2": np.where(ss_tot > _CONSTANT_RTOL * y2, 1.0 - sq_e / ss_tot, np.nan),
            "bias_n": e / n,
            "prop_slope": np.where(ss_m > _CONSTANT_RTOL * m2, (em - e * m / n1) / ss_m, np.nan),
        }


def _checked(name: str, values) -> np.ndarray:
    v = np.asarray(values, np.float64).ravel()
    # one NaN would drop every replicate that drew its block: a biased, finite-looking CI
    if not np.isfinite(v).all():
        bad = int(np.count_nonzero(~np.isfinite(v)))
        raise InvalidConfig(name, f"{bad} non-finite value(s)", "finite values only")
    return v


def _replicates(t, sequence_ids, per_frame, block_s, n_boot, level, seed):
    """(sums over all frames, sums over each replicate's drawn blocks, number of blocks)."""
    if not 0 < level < 1 or n_boot < 10:
        raise InvalidConfig("level/n_boot", (level, n_boot), "in (0, 1) / >= 10")
    if len(t) != len(per_frame):
        raise InvalidConfig("t_s", f"{len(t)} time stamp(s)", f"one per value ({len(per_frame)})")
    blocks = block_ids(t, sequence_ids, block_s)
    n_blocks = int(blocks.max()) + 1
    block_sums = np.zeros((n_blocks, per_frame.shape[1]))
    np.add.at(block_sums, blocks, per_frame)
    draws = np.random.default_rng(seed).integers(0, n_blocks, size=(n_boot, n_blocks))
    return block_sums.sum(axis=0), block_sums[draws].sum(axis=1), n_blocks


def _interval(point, replicate, level, n_blocks, n_boot, block_s) -> BootstrapCI:
    r = replicate[np.isfinite(replicate)]
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(r, [a, 1.0 - a]) if r.size else (math.nan, math.nan)
    return BootstrapCI(float(point), float(lo), float(hi), level, n_blocks, n_boot, block_s)


def block_bootstrap_ci(
    t_s,
    sequence_ids,
    y_true,
    y_pred,
    block_s: float = 1.0,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> dict[str, BootstrapCI]:
    """MAE, RMSE [N], R2, bias [N] and the proportional-bias slope [N/N] with block-bootstrap
    percentile intervals."""
    t, y, p = _checked("t_s", t_s), _checked("y_true", y_true), _checked("y_pred", y_pred)
    if y.shape != p.shape or y.size == 0:
        raise InvalidConfig("y_pred", p.shape, f"the shape of y_true {y.shape}, non-empty")
    e, m = p - y, (p + y) / 2.0
    per_frame = np.column_stack([np.ones_like(y), np.abs(e), e * e, e, y, y * y, m, m * m, e * m])
    point, reps, n_blocks = _replicates(t, sequence_ids, per_frame, block_s, n_boot, level, seed)
    point, reps = _stats(point), _stats(reps)
    return {
        name: _interval(point[name], reps[name], level, n_blocks, n_boot, block_s)
        for name in STATISTICS
    }


def block_bootstrap_ratio(
    t_s,
    sequence_ids,
    numerator,
    denominator,
    block_s: float = 1.0,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> BootstrapCI:
    """sum(numerator) / sum(denominator) over the same frames (e.g. the model's absolute errors
    over the depth oracle's: the ratio of their MAEs) with its block-bootstrap interval; each
    replicate draws the same blocks for both, so it keeps what the two share (a sequence hard
    for both moves both)."""
    num, den = _checked("numerator", numerator), _checked("denominator", denominator)
    if num.shape != den.shape or num.size == 0:
        raise InvalidConfig("denominator", den.shape, f"the shape of numerator {num.shape}")
    if not den.sum() > 0:
        raise InvalidConfig("denominator", float(den.sum()), "a positive sum")
    t = _checked("t_s", t_s)
    per_frame = np.column_stack([num, den])
    point, reps, n_blocks = _replicates(t, sequence_ids, per_frame, block_s, n_boot, level, seed)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = reps[:, 0] / reps[:, 1]
    return _interval(point[0] / point[1], ratio, level, n_blocks, n_boot, block_s)


def sequence_bootstrap_ratio(
    t_s,
    sequence_ids,
    numerator,
    denominator,
    n_boot: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> BootstrapCI:
    """`block_bootstrap_ratio` with whole sequences as the blocks: its interval carries how much
    the ratio depends on which sequences were drawn (in cross-specimen, which stiffnesses).
    Its `block_s` is the longest time span plus 1 s, a block no sequence outlasts."""
    span_s = float(np.ptp(_checked("t_s", t_s))) if np.size(t_s) else 0.0
    return block_bootstrap_ratio(
        t_s, sequence_ids, numerator, denominator, span_s + 1.0, n_boot, level, seed
    )
