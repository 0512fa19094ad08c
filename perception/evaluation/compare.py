"""Comparing two estimators on the same held-out sequences (the study's section 3.2).

The unit is the sequence, not the frame (frames of a sequence are correlated): the paired
Wilcoxon signed-rank test on per-sequence MAE (CNN vs comparator), with its effect size
r = |Z| / sqrt(n) from the normal approximation, and the median of the paired differences.
scipy's exact distribution gives the p-value for small n (no ties), the normal
approximation otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np

from perception.errors import InvalidConfig

__all__ = ["PairedTest", "paired_wilcoxon"]


class PairedTest(NamedTuple):
    """Paired Wilcoxon signed-rank test of per-sequence MAE, a vs b."""

    n_sequences: int
    median_a_n: float
    median_b_n: float
    median_difference_n: float
    """Median of (a - b) over sequences [N]: < 0 means a errs less."""
    statistic: float
    p_value: float
    effect_r: float
    """|Z| / sqrt(n): 0.1 small, 0.3 medium, 0.5 large."""


def paired_wilcoxon(mae_a: Mapping[str, float], mae_b: Mapping[str, float]) -> PairedTest:
    """Test per-sequence MAE of estimator a against b over the sequences both scored."""
    from scipy.stats import wilcoxon

    common = [s for s in mae_a if s in mae_b and np.isfinite(mae_a[s]) and np.isfinite(mae_b[s])]
    if len(common) < 2:
        raise InvalidConfig("sequences", len(common), ">= 2 sequences scored by both")
    a = np.array([mae_a[s] for s in common], np.float64)
    b = np.array([mae_b[s] for s in common], np.float64)
    d = a - b
    med_a, med_b, med_d = float(np.median(a)), float(np.median(b)), float(np.median(d))
    if not np.any(d != 0):
        return PairedTest(len(common), med_a, med_b, med_d, math.nan, 1.0, 0.0)
    exact = wilcoxon(a, b)
    approx = wilcoxon(a, b, method="approx")
    z = float(getattr(approx, "zstatistic", math.nan))
    return PairedTest(
        len(common),
        med_a,
        med_b,
        med_d,
        float(exact.statistic),
        float(exact.pvalue),
        abs(z) / math.sqrt(len(common)) if math.isfinite(z) else math.nan,
    )
