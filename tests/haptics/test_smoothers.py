"""The smoothers: the paper's mean of 5 and the sigma-weighted Kalman filter."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from haptics import KalmanSmoother, MeanSmoother, PassThrough, Smoother, SmootherConfig
from haptics.smoothers import make_smoother

DT = 1 / 6


def test_factory_and_protocol():
    for kind, cls in (("mean", MeanSmoother), ("kalman", KalmanSmoother), ("none", PassThrough)):
        s = make_smoother(SmootherConfig(kind=kind))
        assert isinstance(s, cls) and isinstance(s, Smoother)


def test_mean_of_last_five():
    s = MeanSmoother(5)
    out = [s.update(v, 0.1, k * DT) for k, v in enumerate([1, 2, 3, 4, 5, 6, 7])]
    assert out == pytest.approx([1, 1.5, 2, 2.5, 3, 4, 5])


def test_mean_skips_missing_and_stale():
    s = MeanSmoother(5)
    s.update(1.0, 0.1, 0.0)
    assert s.update(math.nan, 0.1, DT) == 1.0
    assert s.update(3.0, 0.1, 2 * DT) == 2.0
    assert s.update(100.0, 0.1, DT) == 2.0  # out of order: ignored
    assert s.update(100.0, 0.1, 2 * DT) == 2.0  # duplicate: ignored
    s.reset()
    assert math.isnan(s.update(math.inf, 0.1, 0.0))


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6), st.integers(1, 100))
def test_mean_of_a_constant_is_that_constant(value, window):
    s = MeanSmoother(window)
    for k in range(window + 1):
        assert s.update(value, 0.1, k * DT) == value


def test_passthrough_holds_last_valid():
    s = PassThrough()
    assert s.update(2.0, 0.1, 0.0) == 2.0
    assert s.update(math.nan, 0.1, DT) == 2.0


def _kalman(model="constant_velocity", q=0.05):
    return KalmanSmoother(SmootherConfig(kind="kalman", kalman_model=model, kalman_q=q))


@pytest.mark.parametrize("model", ["constant_velocity", "random_walk"])
def test_kalman_tracks_constant_and_converges(model):
    k = _kalman(model)
    rng = np.random.default_rng(1)
    out = [k.update(2.0 + rng.normal(0, 0.1), 0.1, i * DT) for i in range(300)]
    assert abs(np.mean(out[50:]) - 2.0) < 0.02
    assert np.std(out[50:]) < 0.1  # less than the raw noise
    assert k.variance_n2 < 0.1**2


def test_kalman_weighs_samples_by_sigma():
    """An outlier with a large sigma moves the estimate less than the same one with small."""
    moves = []
    for sigma in (0.05, 1.0):
        k = _kalman()
        for i in range(40):
            k.update(2.0, 0.05, i * DT)
        moves.append(k.update(4.0, sigma, 40 * DT) - 2.0)
    assert moves[1] < 0.2 * moves[0]


def test_kalman_missing_samples_predict_only():
    k = _kalman("constant_velocity", q=1.0)
    for i in range(30):  # a ramp of 1 N/s
        k.update(i * DT, 0.05, i * DT)
    p_before = k.variance_n2
    coast = [k.update(math.nan, 0.1, (30 + j) * DT) for j in range(3)]
    # it keeps moving along the ramp, and its uncertainty grows
    assert coast == pytest.approx([(30 + j) * DT for j in range(3)], abs=0.05)
    assert k.variance_n2 > p_before
    for j, bad_sigma in enumerate((math.nan, -1.0, math.inf)):
        before = k.variance_n2
        out = k.update(100.0, bad_sigma, (40 + j) * DT)  # no valid sigma: a missing sample
        assert k.variance_n2 > before and out < 10.0


def test_kalman_starts_at_first_valid_sample_and_ignores_stale():
    k = _kalman()
    assert math.isnan(k.update(math.nan, 0.1, 0.0))
    assert math.isnan(k.variance_n2)
    assert k.update(3.0, 0.1, DT) == 3.0
    assert k.update(0.0, 0.1, DT) == 3.0
    assert k.update(0.0, 0.1, 0.5 * DT) == 3.0


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True), st.floats(allow_nan=True)),
        max_size=20,
    ),
    st.sampled_from(["mean", "kalman", "none"]),
)
def test_smoothers_never_raise(seq, kind):
    """Any floats (huge ones too): NaN only until the first valid sample, then finite."""
    s = make_smoother(SmootherConfig(kind=kind))
    started = False
    for f, sig, t in seq:
        out = s.update(f, sig, t)
        assert math.isfinite(out) if started else (math.isnan(out) or math.isfinite(out))
        started = started or math.isfinite(out)


def test_huge_forces_do_not_overflow():
    m = MeanSmoother(5)
    m.update(1e308, 0.1, 0.0)
    assert m.update(1e308, 0.1, DT) == pytest.approx(1e308)
    k = _kalman()
    assert k.update(2.0, 0.1, 0.0) == 2.0
    assert k.update(-1e308, 0.1, DT) == pytest.approx(2.0)  # no measurement: coasts
    assert math.isfinite(k.update(1e308, 0.1, 2 * DT))
