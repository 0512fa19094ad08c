"""One force-band definition (haptics.bands): every module classifies every float the same.

Green f < 3.0 N, Yellow 3.0 <= f < 4.5 N, Red f >= 4.5 N (the guardrail's edge), UNKNOWN for
NaN/inf. Checked for haptics (band_of, band_indices, classify, map_force), perception's
guardrails (band_of, apply_guardrails: withheld exactly in Red), its metrics (band_indices)
and its plots' shading, on arbitrary floats and on the edges to the last ulp.
"""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from haptics import ForceSample, HapticConfig, Mode, classify, map_force
from haptics.bands import (
    BAND_NAMES,
    FORCE_RANGE_MAX_N,
    GREEN_MAX_N,
    RED_MIN_N,
    Band,
    Gate,
    band_indices,
    band_of,
)
from perception.evaluation import metrics, plots
from perception.runtime import guardrails

HAPTIC = HapticConfig()
GUARD = guardrails.GuardrailConfig()  # no sigma gate: only the force withholds


def _edges() -> list[float]:
    out = []
    for e in (0.0, GREEN_MAX_N, RED_MIN_N, FORCE_RANGE_MAX_N):
        out += [math.nextafter(e, -math.inf), e, math.nextafter(e, math.inf)]
    return [*out, -0.0, math.inf, -math.inf, math.nan, 1e308, -1e308, 5e-324]


def _expected(f: float) -> str:
    """The definition written out, independently of the code under test."""
    if math.isnan(f) or math.isinf(f):
        return "unknown"
    return "green" if f < 3.0 else ("yellow" if f < 4.5 else "red")


def _check_every_module_agrees(f: float) -> None:
    want = _expected(f)
    assert band_of(f).value == want
    # perception's numeric band: its unknown is HIGH_UNKNOWN
    p = guardrails.band_of(f)
    assert (p.value if p is not guardrails.Band.HIGH_UNKNOWN else "unknown") == want
    # the array forms (metrics, confusion matrices): a NaN/inf force has no band there
    if want == "unknown":
        for fn in (band_indices, metrics.band_indices):
            with pytest.raises(ValueError, match="NaN/inf"):
                fn([f])
    else:
        assert BAND_NAMES[int(band_indices([f])[0])] == want
        assert metrics.BAND_NAMES[int(metrics.band_indices([f])[0])] == want
    # the haptic gating: its own validity gate (below force_min_valid_n) apart, the same band,
    # and the warning exactly in Red
    g = classify(f, 0.0, HAPTIC)
    if want != "unknown" and f >= HAPTIC.force_min_valid_n:
        assert g.band.value == want
        assert (g.gate is Gate.RED) == (want == "red")
        cmd = map_force(ForceSample(f, 0.0, 1.0), HAPTIC).command
        assert (cmd.mode is Mode.WARNING) == (want == "red")
    else:
        assert g.band is Band.UNKNOWN and g.gate is Gate.INVALID
    # the guardrail withholds exactly the Red band of the clipped number, and the haptic side
    # fed with perception's estimate warns exactly then
    e = guardrails.apply_guardrails(f, 0.0, 1.0, GUARD)
    if math.isfinite(f):
        clipped = min(max(f, 0.0), FORCE_RANGE_MAX_N)
        assert e.force_n == clipped
        assert e.withheld == (_expected(clipped) == "red")
        if not e.withheld:
            assert e.band.value == _expected(clipped)
        cmd = map_force(e, HAPTIC).command
        assert (cmd.mode is Mode.WARNING) == e.withheld
        assert cmd.band.value == _expected(clipped)
    else:  # Unknown, not Red: the haptic side warns and its band (the trace's) is unknown
        assert e.withheld and e.band is guardrails.Band.HIGH_UNKNOWN
        cmd = map_force(e, HAPTIC).command
        assert cmd.mode is Mode.WARNING and cmd.band is Band.UNKNOWN
        assert cmd.force_display_n is None
    # the plots shade [lo, hi) spans: the one holding f is the band's
    if 0.0 <= f < plots._BANDS[-1][1]:
        (name,) = [n for lo, hi, _, n in plots._BANDS if lo <= f < hi]
        assert name.lower() == want


@pytest.mark.parametrize("f", _edges())
def test_every_module_classifies_the_edges_exactly(f):
    _check_every_module_agrees(f)


@given(st.floats(allow_nan=True, allow_infinity=True) | st.floats(-1.0, 6.0))
def test_every_module_classifies_every_float_identically(f):
    _check_every_module_agrees(f)


def test_the_definition_is_the_documented_one():
    assert (GREEN_MAX_N, RED_MIN_N, FORCE_RANGE_MAX_N) == (3.0, 4.5, 5.0)
    assert (HAPTIC.green_max_n, HAPTIC.red_min_n, HAPTIC.force_max_pred_n) == (3.0, 4.5, 5.0)
    assert (GUARD.high_force_n, GUARD.max_force_n) == (RED_MIN_N, FORCE_RANGE_MAX_N)
    assert (guardrails.GREEN_MAX_N, guardrails.RED_MIN_N) == (GREEN_MAX_N, RED_MIN_N)
