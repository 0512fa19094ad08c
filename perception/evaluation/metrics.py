"""Evaluation metrics (the paper's sections 3 and 3.1), pure numpy.

Regression: MSE, MAE, RMSE, MdAE, MSLE, R2. Bands (haptics.bands, the project's one
definition: Green f < 3.0 N, Yellow 3.0 <= f < 4.5 N, Red f >= 4.5 N): confusion matrix,
Miss-Red (true Red, predicted not Red) and False-Red (predicted Red, true not Red) rates with
Wilson score 95 % intervals, and the same two rates as the interface reads them (a withheld
number warns: `warning_rates`, as the loop's summary counts them). Threshold-crossing lag at
the two band edges per sequence (positive = estimate late). Calibration by prediction
deciles (slope, intercept of mean true vs mean predicted). Bland-Altman bias, 95 % limits of
agreement and the proportional-bias slope (difference vs mean; 95 % CI by the normal
approximation, which takes the frames as independent: the block-bootstrap interval of the
same slope, perception.evaluation.bootstrap, is the one to test it by). Cross-correlation
peak and lag per sequence (positive = estimate delayed). Per-bin MAE/RMSE.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from haptics.bands import BAND_NAMES
from haptics.bands import band_indices as _band_indices

__all__ = [
    "BAND_NAMES",
    "BandMetrics",
    "BinError",
    "BlandAltman",
    "Calibration",
    "CrossCorrelation",
    "CrossingLag",
    "Proportion",
    "RegressionMetrics",
    "WarningRates",
    "band_indices",
    "band_metrics",
    "bland_altman",
    "calibration_deciles",
    "cross_correlation",
    "crossing_lags",
    "per_bin_errors",
    "per_sequence_metrics",
    "regression_metrics",
    "warning_rates",
    "wilson_interval",
]

_Z95 = 1.959963984540054


def _arrays(y_true, y_pred) -> tuple[np.ndarray, np.ndarray]:
    y = np.asarray(y_true, np.float64).ravel()
    p = np.asarray(y_pred, np.float64).ravel()
    if y.shape != p.shape:
        raise ValueError(f"y_true {y.shape} and y_pred {p.shape} differ in length")
    return y, p


class RegressionMetrics(NamedTuple):
    """n, MSE [N^2], MAE [N], RMSE [N], MdAE [N], MSLE [-], R2 [-]."""

    n: int
    mse: float
    mae: float
    rmse: float
    mdae: float
    msle: float
    r2: float


def regression_metrics(y_true, y_pred) -> RegressionMetrics:
    """The paper's six metrics. MSLE clips negatives to 0 (as Keras); R2 is NaN if y is constant."""
    y, p = _arrays(y_true, y_pred)
    if y.size == 0:
        nan = math.nan
        return RegressionMetrics(0, nan, nan, nan, nan, nan, nan)
    err = p - y
    mse = float(np.mean(err**2))
    msle = float(np.mean((np.log1p(np.maximum(y, 0)) - np.log1p(np.maximum(p, 0))) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    # a constant y whose mean rounds (0.1, 4.7) leaves ss_tot ~1e-31, not 0: R2 ~ -1e31
    r2 = 1.0 - float(np.sum(err**2)) / ss_tot if y.max() > y.min() else math.nan
    return RegressionMetrics(
        int(y.size),
        mse,
        float(np.mean(np.abs(err))),
        math.sqrt(mse),
        float(np.median(np.abs(err))),
        msle,
        r2,
    )


def band_indices(force_n) -> np.ndarray:
    """0 Green (< 3.0 N), 1 Yellow (3.0 <= f < 4.5 N), 2 Red (>= 4.5 N): haptics.bands.
    A NaN/inf force has no band (ValueError)."""
    return _band_indices(force_n)


class Proportion(NamedTuple):
    """k of n, the rate k/n (NaN if n = 0) and its 95 % Wilson score interval."""

    k: int
    n: int
    rate: float
    ci_low: float
    ci_high: float


def wilson_interval(k: int, n: int, z: float = _Z95) -> Proportion:
    """Wilson score interval of a binomial proportion (good at k = 0 and small n)."""
    if n == 0:
        return Proportion(k, n, math.nan, math.nan, math.nan)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return Proportion(k, n, p, max(0.0, centre - half), min(1.0, centre + half))


class BandMetrics(NamedTuple):
    """Confusion (rows true, columns predicted; green, yellow, red), Miss-Red, False-Red."""

    confusion: list[list[int]]
    miss_red: Proportion
    false_red: Proportion
    accuracy: float


def band_metrics(y_true, y_pred) -> BandMetrics:
    y, p = _arrays(y_true, y_pred)
    bt, bp = band_indices(y), band_indices(p)
    conf = np.zeros((3, 3), int)
    np.add.at(conf, (bt, bp), 1)
    red_true = bt == 2
    miss = wilson_interval(int(np.sum(red_true & (bp != 2))), int(np.sum(red_true)))
    false = wilson_interval(int(np.sum(~red_true & (bp == 2))), int(np.sum(~red_true)))
    acc = float(np.trace(conf) / conf.sum()) if conf.sum() else math.nan
    return BandMetrics(conf.tolist(), miss, false, acc)


class WarningRates(NamedTuple):
    """The bands as the surgeon meets them: a withheld number (Red estimate, or the gate)
    shows High/Unknown and warns. Miss-Red: true Red without the warning; false warning: not
    Red, warned (teleop.metrics' miss_red_rate and false_red_rate, offline)."""

    miss_red: Proportion
    false_warning: Proportion


def warning_rates(y_true, withheld) -> WarningRates:
    """`withheld`: per frame, whether the runtime withheld the number (guardrails)."""
    y, w = _arrays(y_true, withheld)
    w = w.astype(bool)
    red_true = band_indices(y) == 2
    miss = wilson_interval(int(np.sum(red_true & ~w)), int(np.sum(red_true)))
    false = wilson_interval(int(np.sum(~red_true & w)), int(np.sum(~red_true)))
    return WarningRates(miss, false)


def _first_crossing(t: np.ndarray, f: np.ndarray, thr: float) -> float | None:
    """Time of the first sample at/above thr that follows a sample below it."""
    above = f >= thr
    idx = np.nonzero(above[1:] & ~above[:-1])[0]
    return float(t[idx[0] + 1]) if idx.size else None


class CrossingLag(NamedTuple):
    """Lags [s] of the first upward crossing per sequence (estimate - truth; + = late)."""

    threshold_n: float
    lags_s: list[float]
    n_sequences_crossing: int
    n_missed: int  # truth crossed, estimate never did
    n_spurious: int  # estimate crossed, truth never did
    median_lag_s: float


def crossing_lags(
    t_s, y_true, y_pred, sequence_ids: Sequence[str], threshold_n: float
) -> CrossingLag:
    y, p = _arrays(y_true, y_pred)
    t = np.asarray(t_s, np.float64)
    seq = np.asarray(sequence_ids)
    lags, missed, spurious, crossing = [], 0, 0, 0
    for s in dict.fromkeys(seq.tolist()):
        m = seq == s
        order = np.argsort(t[m], kind="stable")
        ts, ys, ps = t[m][order], y[m][order], p[m][order]
        ct, cp = _first_crossing(ts, ys, threshold_n), _first_crossing(ts, ps, threshold_n)
        if ct is not None:
            crossing += 1
            if cp is None:
                missed += 1
            else:
                lags.append(cp - ct)
        elif cp is not None:
            spurious += 1
    med = float(np.median(lags)) if lags else math.nan
    return CrossingLag(threshold_n, lags, crossing, missed, spurious, med)


class Calibration(NamedTuple):
    """Per decile of the prediction: mean predicted and mean true [N]; fit true = a*pred + b."""

    pred_mean_n: list[float]
    true_mean_n: list[float]
    count: list[int]
    slope: float
    intercept_n: float


def calibration_deciles(y_true, y_pred, bins: int = 10) -> Calibration:
    y, p = _arrays(y_true, y_pred)
    edges = np.quantile(p, np.linspace(0, 1, bins + 1))
    which = np.clip(np.searchsorted(edges, p, side="right") - 1, 0, bins - 1)
    pm, tm, cnt = [], [], []
    for b in range(bins):
        m = which == b
        if m.any():
            pm.append(float(p[m].mean()))
            tm.append(float(y[m].mean()))
            cnt.append(int(m.sum()))
    if len(pm) >= 2 and np.ptp(pm) > 0:
        slope, intercept = np.polyfit(pm, tm, 1)
    else:
        slope, intercept = math.nan, math.nan
    return Calibration(pm, tm, cnt, float(slope), float(intercept))


class BlandAltman(NamedTuple):
    """Difference (pred - true) vs mean: bias, SD, 95 % LoA [N]; proportional-bias slope [N/N]."""

    bias_n: float
    sd_n: float
    loa_low_n: float
    loa_high_n: float
    prop_slope: float
    prop_slope_ci_low: float
    prop_slope_ci_high: float
    prop_intercept_n: float


def bland_altman(y_true, y_pred) -> BlandAltman:
    y, p = _arrays(y_true, y_pred)
    d, m = p - y, (p + y) / 2.0
    bias = float(d.mean())
    sd = float(d.std(ddof=1)) if d.size > 1 else math.nan
    slope = intercept = lo = hi = math.nan
    if d.size > 2 and np.ptp(m) > 0:
        slope, intercept = (float(v) for v in np.polyfit(m, d, 1))
        resid = d - (slope * m + intercept)
        se = math.sqrt(float(np.sum(resid**2)) / (d.size - 2) / float(np.sum((m - m.mean()) ** 2)))
        lo, hi = slope - _Z95 * se, slope + _Z95 * se
    return BlandAltman(bias, sd, bias - _Z95 * sd, bias + _Z95 * sd, slope, lo, hi, intercept)


class CrossCorrelation(NamedTuple):
    """Peak normalised cross-correlation and its lag [s] (+ = estimate delayed)."""

    peak_r: float
    lag_s: float


def cross_correlation(y_true, y_pred, dt_s: float, max_lag: int | None = None) -> CrossCorrelation:
    """r(k) = corr(y[i], yhat[i + k]) over the overlap, k in [-max_lag, max_lag] samples."""
    y, p = _arrays(y_true, y_pred)
    n = y.size
    max_lag = min(n - 2, n // 4 if max_lag is None else max_lag)
    best_r, best_k = -math.inf, 0
    for k in range(-max(0, max_lag), max(0, max_lag) + 1):
        a, b = (y[: n - k], p[k:]) if k >= 0 else (y[-k:], p[: n + k])
        if a.size < 2 or np.std(a) == 0 or np.std(b) == 0:
            continue
        r = float(np.corrcoef(a, b)[0, 1])
        if r > best_r or (r == best_r and abs(k) < abs(best_k)):
            best_r, best_k = r, k
    if best_r == -math.inf:
        return CrossCorrelation(math.nan, math.nan)
    return CrossCorrelation(best_r, best_k * dt_s)


class BinError(NamedTuple):
    """Error within a true-force bin [lo, hi) [N]; `bias_n` is the mean signed error
    (estimate - truth), which MAE hides: a model can over-read one range and under-read the
    next while its overall bias is near zero."""

    lo_n: float
    hi_n: float
    n: int
    mae_n: float
    rmse_n: float
    bias_n: float


def per_bin_errors(
    y_true, y_pred, edges_n: Sequence[float] = tuple(np.arange(0.0, 5.51, 0.5))
) -> list[BinError]:
    """MAE/RMSE/bias per bin of the true force; the last bin is closed at its top."""
    y, p = _arrays(y_true, y_pred)
    out = []
    for i, (lo, hi) in enumerate(itertools.pairwise(edges_n)):
        m = (y >= lo) & ((y < hi) if i < len(edges_n) - 2 else (y <= hi))
        e = p[m] - y[m]
        mae = float(np.abs(e).mean()) if m.any() else math.nan
        rmse = float(np.sqrt((e**2).mean())) if m.any() else math.nan
        bias = float(e.mean()) if m.any() else math.nan
        out.append(BinError(float(lo), float(hi), int(m.sum()), mae, rmse, bias))
    return out


def per_sequence_metrics(
    y_true, y_pred, sequence_ids: Sequence[str]
) -> dict[str, RegressionMetrics]:
    """Regression metrics of each sequence (the paper reports their median)."""
    y, p = _arrays(y_true, y_pred)
    seq = np.asarray(sequence_ids)
    return {s: regression_metrics(y[seq == s], p[seq == s]) for s in dict.fromkeys(seq.tolist())}
