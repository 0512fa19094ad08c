"""Bounds that must hold for every input (hypothesis): guardrails and preprocessing."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from perception.runtime.guardrails import Band, GuardrailConfig, apply_guardrails
from perception.runtime.preprocess import preprocess_frame

GATE = GuardrailConfig(sigma_gate_n=0.15)


@given(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.floats(min_value=0, allow_nan=False, allow_infinity=True, width=32) | st.just(math.nan),
)
def test_guarded_force_in_range_and_gated_or_unknown(raw, sigma):
    e = apply_guardrails(raw, sigma, 0.0, GATE)
    if not (math.isfinite(raw) and math.isfinite(sigma)):  # Unknown, as a hidden tip: no number
        assert e.withheld and e.band == Band.HIGH_UNKNOWN
        assert math.isnan(e.force_n) and math.isnan(e.sigma_n)
        return
    assert 0.0 <= e.force_n <= 5.0
    if e.force_n >= 4.5 or not (sigma <= 0.15):
        assert e.withheld and e.band == Band.HIGH_UNKNOWN
    else:
        assert not e.withheld and e.band in (Band.GREEN, Band.YELLOW)
        assert e.force_n == min(max(raw, 0.0), 5.0)


@settings(max_examples=30, deadline=None)
@given(
    arrays(np.uint8, st.tuples(st.integers(1, 40), st.integers(1, 40), st.just(3))),
    st.sampled_from([16, 32]),
)
def test_preprocess_any_uint8_frame_in_unit_range(frame, size):
    x = preprocess_frame(frame, size)
    assert x.shape == (3, size, size) and x.dtype == np.float32
    assert np.isfinite(x).all() and x.min() >= 0.0 and x.max() <= 1.0
