"""The scalar mapping laws, the bands/gates and the warning pulse train."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from haptics import Band, Gate, HapticConfig, PulseTrain, classify
from haptics.laws import (
    dead_band,
    effective_gain,
    first_order,
    saturate,
    scale_to_unit,
    steps_to_90_percent,
)

CFG = HapticConfig()
sigmas = st.floats(0.0, 1e6, allow_nan=False)


def test_scale_is_linear_and_clipped():
    assert scale_to_unit(2.5, 5.0) == 0.5
    assert scale_to_unit(5.0, 5.0) == 1.0
    assert scale_to_unit(50.0, 5.0) == 1.0
    assert scale_to_unit(-1.0, 5.0) == 0.0
    assert math.isnan(scale_to_unit(math.nan, 5.0))
    assert scale_to_unit(5.0, 5.0, full_scale=0.5) == 0.5  # 5 N -> 6 N of a 12 N device


def test_gain_law():
    assert effective_gain(0.0, 2.0, 0.5) == 2.0
    assert effective_gain(0.5, 2.0, 0.5) == pytest.approx(1.0)
    assert effective_gain(math.inf, 2.0, 0.5) == 0.0
    assert effective_gain(math.nan, 2.0, 0.5) == 0.0
    assert effective_gain(-0.1, 2.0, 0.5) == 0.0
    assert effective_gain(3.0, 2.0, math.inf) == 2.0


@settings(max_examples=200, deadline=None)
@given(sigmas, sigmas, st.floats(0.01, 100.0), st.floats(1e-3, 1e3))
def test_gain_never_rises_when_sigma_rises(s1, s2, gain, half):
    lo, hi = sorted((s1, s2))
    assert effective_gain(hi, gain, half) <= effective_gain(lo, gain, half)
    assert 0.0 <= effective_gain(hi, gain, half) <= gain


def test_dead_band_is_continuous_threshold():
    assert dead_band(0.01, 0.02) == 0.0
    assert dead_band(0.02, 0.02) == 0.0
    assert dead_band(0.5, 0.02) == pytest.approx(0.48)
    assert dead_band(-0.5, 0.02) == pytest.approx(-0.48)


def test_first_order_step_and_time_constant():
    assert first_order(0.0, 1.0, 0.1, 0.0) == 1.0
    assert first_order(0.0, 1.0, 0.1, 0.1) == pytest.approx(1 - math.exp(-1))
    assert first_order(0.3, 1.0, 0.0, 0.1) == 0.3  # dt = 0: no change


def test_saturate():
    assert saturate(2.0, 0.8) == 0.8
    assert saturate(-2.0, 0.8) == -0.8
    assert saturate(math.nan, 0.8) == 0.0


def test_steps_to_90_percent_matches_simulation():
    for dt_s, tau_s in [(1 / 6, 0.05), (1 / 6, 0.3), (0.01, 0.1), (0.1, 1.0)]:
        n = steps_to_90_percent(dt_s, tau_s)
        y, k = 0.0, 0
        while y < 0.9 - 1e-12:
            y, k = first_order(y, 1.0, dt_s, tau_s), k + 1
        assert k == n


def test_band_edges_are_exact():
    assert classify(2.999999, 0.1, CFG) == (Band.GREEN, Gate.NONE)
    assert classify(3.0, 0.1, CFG) == (Band.YELLOW, Gate.NONE)
    assert classify(4.499999, 0.1, CFG) == (Band.YELLOW, Gate.NONE)
    assert classify(4.5, 0.1, CFG) == (Band.RED, Gate.RED)
    assert classify(1e9, 0.1, CFG) == (Band.RED, Gate.RED)


def test_configured_thresholds_move_the_edges():
    cfg = HapticConfig(green_max_n=2.0, red_min_n=4.0)
    assert classify(1.99, 0.0, cfg).band is Band.GREEN
    assert classify(2.0, 0.0, cfg).band is Band.YELLOW
    assert classify(3.99, 0.0, cfg).gate is Gate.NONE
    assert classify(4.0, 0.0, cfg).gate is Gate.RED


def test_sigma_gate_fires_strictly_above():
    cfg = HapticConfig(sigma_gate_n=0.3)
    assert classify(1.0, 0.3, cfg).gate is Gate.NONE
    assert classify(1.0, 0.300001, cfg) == (Band.GREEN, Gate.SIGMA)


@pytest.mark.parametrize(
    ("force_n", "sigma_n", "t_s", "band"),
    [
        (math.nan, 0.1, 0.0, Band.UNKNOWN),
        (math.inf, 0.1, 0.0, Band.UNKNOWN),
        (-math.inf, 0.1, 0.0, Band.UNKNOWN),
        (-1.0, 0.1, 0.0, Band.UNKNOWN),
        (1.0, math.nan, 0.0, Band.GREEN),
        (1.0, -0.1, 0.0, Band.GREEN),
        (1.0, math.inf, 0.0, Band.GREEN),
        (1.0, 0.1, math.nan, Band.GREEN),
    ],
)
def test_invalid_inputs_gate(force_n, sigma_n, t_s, band):
    assert classify(force_n, sigma_n, CFG, t_s) == (band, Gate.INVALID)


def test_small_negative_noise_is_still_green():
    assert classify(-0.2, 0.1, CFG) == (Band.GREEN, Gate.NONE)


def test_pulse_train_law():
    p = PulseTrain(frequency_hz=4.0, duty=0.5, amplitude=0.3)
    assert p.amplitude_at(0.0) == 0.3
    assert p.amplitude_at(0.124) == 0.3
    assert p.amplitude_at(0.125) == 0.0
    assert p.amplitude_at(0.249) == 0.0
    assert p.amplitude_at(0.25) == 0.3
    assert p.amplitude_at(1.0, t_start_s=2.0) == 0.0
    assert p.amplitude_at(math.nan) == 0.0
    # duty over one second, sampled finely
    on = sum(p.amplitude_at(k / 1000.0) > 0 for k in range(1000))
    assert on == 500


@settings(max_examples=100, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e6, 1e6))
def test_pulse_train_is_bounded(t_s, t0_s):
    a = PulseTrain().amplitude_at(t_s, t0_s)
    assert a in (0.0, PulseTrain().amplitude)
