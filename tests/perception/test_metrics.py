"""Metrics against values computed by hand on tiny arrays."""

import math

import numpy as np
import pytest

from perception.evaluation.metrics import (
    band_metrics,
    bland_altman,
    calibration_deciles,
    cross_correlation,
    crossing_lags,
    per_bin_errors,
    per_sequence_metrics,
    regression_metrics,
    warning_rates,
    wilson_interval,
)

Y = [1.0, 2.0, 3.0, 4.0]
P = [1.5, 2.0, 2.0, 5.0]  # errors +0.5, 0, -1, +1


def test_regression_metrics_by_hand():
    m = regression_metrics(Y, P)
    assert m.n == 4
    assert m.mse == pytest.approx(2.25 / 4)
    assert m.mae == pytest.approx(0.625)
    assert m.rmse == pytest.approx(0.75)
    assert m.mdae == pytest.approx(0.75)  # median of 0, 0.5, 1, 1
    assert m.r2 == pytest.approx(1 - 2.25 / 5.0)
    msle = (
        (math.log(2) - math.log(2.5)) ** 2
        + 0
        + (math.log(4) - math.log(3)) ** 2
        + (math.log(5) - math.log(6)) ** 2
    ) / 4
    assert m.msle == pytest.approx(msle)
    assert math.isnan(regression_metrics([2, 2], [1, 3]).r2)
    # a constant truth whose mean rounds (a held plateau) is constant too, not R2 ~ -1e31
    assert math.isnan(regression_metrics([0.1] * 60, [0.2] * 60).r2)
    assert math.isnan(regression_metrics([4.7] * 7, [4.6] * 7).r2)


def test_wilson_known_values():
    p = wilson_interval(0, 10)
    assert (p.rate, p.ci_low) == (0.0, 0.0)
    assert p.ci_high == pytest.approx(0.2775, abs=1e-4)
    p = wilson_interval(5, 10)
    assert (p.ci_low, p.ci_high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert math.isnan(wilson_interval(0, 0).rate)


def test_band_confusion_and_red_rates():
    y = [1.0, 3.5, 4.6, 4.8, 2.0]
    p = [1.2, 4.6, 4.4, 4.9, 3.1]
    b = band_metrics(y, p)
    assert b.confusion == [[1, 1, 0], [0, 0, 1], [0, 1, 1]]
    assert (b.miss_red.k, b.miss_red.n, b.miss_red.rate) == (1, 2, 0.5)
    assert (b.false_red.k, b.false_red.n) == (1, 3)
    assert b.false_red.rate == pytest.approx(1 / 3)
    assert b.accuracy == pytest.approx(2 / 5)
    edge = band_metrics([3.0, 4.5, 4.50001], [2.999, 4.5, 4.6])  # 3.0 yellow, 4.5 red
    assert edge.confusion == [[0, 0, 0], [1, 0, 0], [0, 0, 2]]
    with pytest.raises(ValueError, match="NaN/inf"):
        band_metrics([1.0], [math.nan])


def test_warning_rates_count_a_withheld_number_as_the_warning():
    y = [1.0, 3.5, 4.6, 4.8, 4.5, 2.0]
    withheld = [False, True, False, True, True, True]
    w = warning_rates(y, withheld)
    assert (w.miss_red.k, w.miss_red.n) == (1, 3)  # 4.6 N shown as a number
    assert (w.false_warning.k, w.false_warning.n) == (2, 3)  # 3.5 and 2.0 N warned
    assert math.isnan(warning_rates([1.0], [True]).miss_red.rate)  # no Red frame
    with pytest.raises(ValueError, match="differ in length"):
        warning_rates(y, withheld[:-1])


def test_crossing_lags_per_sequence():
    t = [0, 1, 2, 3] * 3
    y = [*[0, 2, 3.2, 4], *[0, 1, 2, 2.5], *[0, 2, 3.5, 4]]  # sequences a, b, c
    p = [*[0, 1, 2.5, 3.5], *[0, 1, 3.1, 2], *[0, 1, 2, 2]]
    seq = ["a"] * 4 + ["b"] * 4 + ["c"] * 4
    c = crossing_lags(t, y, p, seq, 3.0)
    assert c.lags_s == [1.0]  # a: truth at 2 s, estimate at 3 s
    assert (c.n_sequences_crossing, c.n_missed, c.n_spurious) == (2, 1, 1)
    assert c.median_lag_s == 1.0


def test_calibration_slope_intercept():
    p = np.arange(20.0) / 4
    c = calibration_deciles(2 * p + 1, p)
    assert len(c.pred_mean_n) == 10 and sum(c.count) == 20
    assert (c.slope, c.intercept_n) == pytest.approx((2.0, 1.0))
    c = calibration_deciles(p, p)
    assert (c.slope, c.intercept_n) == pytest.approx((1.0, 0.0), abs=1e-12)


def test_bland_altman_by_hand():
    ba = bland_altman(Y, P)
    sd = math.sqrt(2.1875 / 3)
    assert ba.bias_n == pytest.approx(0.125)
    assert ba.sd_n == pytest.approx(sd)
    assert (ba.loa_low_n, ba.loa_high_n) == pytest.approx(
        (0.125 - 1.96 * sd, 0.125 + 1.96 * sd), abs=1e-4
    )
    y = np.linspace(0, 5, 30)
    prop = bland_altman(y, 1.1 * y)  # 10 % proportional error: d = 0.1 y, m = 1.05 y
    assert prop.prop_slope == pytest.approx(0.1 / 1.05)
    assert prop.prop_slope_ci_low > 0


def test_cross_correlation_lag_sign():
    t = np.arange(60)
    y = np.sin(t / 5.0) + 0.1 * t / 60
    p = np.r_[y[:2], y[:-2]]  # estimate = truth 2 samples late
    cc = cross_correlation(y, p, dt_s=0.1)
    assert cc.lag_s == pytest.approx(0.2)
    assert cc.peak_r == pytest.approx(1.0, abs=1e-9)
    assert cross_correlation(y, y, 0.1).lag_s == 0.0


def test_per_bin_and_per_sequence():
    bins = per_bin_errors([0.2, 0.7, 0.8, 1.0], [0.3, 0.5, 1.0, 1.5], edges_n=(0, 0.5, 1.0))
    assert (bins[0].n, bins[1].n) == (1, 3)  # last bin closed at its top (1.0 included)
    assert bins[0].mae_n == pytest.approx(0.1)
    assert bins[1].mae_n == pytest.approx(0.3)
    assert bins[1].rmse_n == pytest.approx(math.sqrt((0.04 + 0.04 + 0.25) / 3))
    # signed: -0.2, +0.2, +0.5 -> +0.5 / 3, where the MAE is 0.3
    assert (bins[0].bias_n, bins[1].bias_n) == (pytest.approx(0.1), pytest.approx(0.5 / 3))
    empty = per_bin_errors([0.2], [0.2], edges_n=(0, 0.5, 1.0))[1]
    assert empty.n == 0 and math.isnan(empty.bias_n)
    per = per_sequence_metrics([1, 2, 3, 4], [1, 2, 4, 6], ["a", "a", "b", "b"])
    assert per["a"].mae == 0.0 and per["b"].mae == pytest.approx(1.5)
