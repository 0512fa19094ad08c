"""The Bounds of the mapping (hypothesis) and the mapper's behaviour over time."""

import math
from typing import NamedTuple

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from haptics import (
    Band,
    ForceSample,
    Gate,
    HapticConfig,
    HapticMapper,
    Mode,
    SmootherConfig,
    load_preset,
    map_force,
    step_lag_bound_s,
)
from haptics.mapping import FilterState

any_float = st.floats(allow_nan=True, allow_infinity=True)
# time stamps: anything, or a few seconds' worth (many in order, some out of order)
stamps = st.one_of(any_float, st.floats(0.0, 5.0))
samples = st.builds(ForceSample, any_float, any_float, stamps)


@st.composite
def configs(draw, kinds=("mean", "kalman", "none")):
    """Configs over the mapping's parameters, band edges and smoothers."""
    green_max_n = draw(st.floats(0.0, 6.0))
    return HapticConfig(
        gain=draw(st.floats(0.1, 20.0)),
        deadband=draw(st.floats(0.0, 0.5)),
        tau_s=draw(st.floats(0.0, 2.0)),
        u_max=draw(st.floats(0.05, 1.0)),
        sigma_half_n=draw(st.floats(0.01, 10.0)),
        sigma_gate_n=draw(st.one_of(st.just(math.inf), st.floats(0.01, 5.0))),
        clip_min_n=draw(st.floats(-2.0, 0.0)),
        green_max_n=green_max_n,
        red_min_n=green_max_n + draw(st.floats(0.1, 4.0)),
        update_rate_hz=draw(st.sampled_from([6.0, 4.0, 30.0])),
        smoother=draw(
            st.sampled_from([SmootherConfig(kind=k, window=w) for k in kinds for w in (1, 5, 12)])
        ),
    )


FINITE_NUMERIC = dict(sigma_gate_n=math.inf)


def _check_bounded(cmd, cfg):
    assert math.isfinite(cmd.amplitude)
    assert -cfg.u_max <= cmd.amplitude <= cfg.u_max
    if cmd.mode is Mode.WARNING:
        assert cmd.amplitude == 0.0 and cmd.force_display_n is None
        assert cmd.vibration == cfg.warning and cmd.gate is not Gate.NONE
    else:
        assert cmd.vibration is None and cmd.gate is Gate.NONE
        assert cmd.force_display_n is not None and math.isfinite(cmd.force_display_n)
        assert cmd.force_display_n < cfg.red_min_n  # never a number in Red


@settings(max_examples=60, deadline=None)
@given(configs(), st.lists(samples, min_size=1, max_size=15))
def test_every_input_sequence_gives_a_bounded_command(cfg, seq):
    mapper = HapticMapper(cfg)
    for s in seq:
        cmd = mapper.update(s)
        _check_bounded(cmd, cfg)
        assert math.isfinite(cmd.t_issued_s)
        if not all(math.isfinite(v) for v in s):
            assert cmd.mode is Mode.WARNING  # NaN/inf never yields a numeric cue


@settings(max_examples=150, deadline=None)
@given(samples, st.one_of(st.none(), st.builds(FilterState, st.floats(-1, 1), any_float)))
def test_pure_map_is_bounded_from_any_state(s, state):
    cfg = HapticConfig()
    step = map_force(s, cfg, state)
    _check_bounded(step.command, cfg)
    assert math.isfinite(step.command.t_issued_s)
    if not all(math.isfinite(v) for v in s):
        assert step.command.mode is Mode.WARNING


@settings(max_examples=150, deadline=None)
@given(
    st.floats(0.0, 1.0, exclude_max=True),
    st.floats(0.0, 1.0, exclude_max=True),
    st.floats(0.0, 3.0),
    configs(),
)
def test_monotone_in_force_within_green_and_yellow(p1, p2, sigma, cfg):
    cfg = cfg.replace(**FINITE_NUMERIC)
    # two forces anywhere in [force_min_valid_n, red_min_n): Green and Yellow
    span_n = cfg.red_min_n - cfg.force_min_valid_n
    lo, hi = sorted(
        min(cfg.force_min_valid_n + p * span_n, math.nextafter(cfg.red_min_n, 0.0))
        for p in (p1, p2)
    )
    u_lo = map_force(ForceSample(lo, sigma, 0.0), cfg).command
    u_hi = map_force(ForceSample(hi, sigma, 0.0), cfg).command
    assert u_lo.band in (Band.GREEN, Band.YELLOW) and u_hi.band in (Band.GREEN, Band.YELLOW)
    assert u_lo.mode is not Mode.WARNING and u_hi.mode is not Mode.WARNING
    assert u_lo.amplitude <= u_hi.amplitude


@settings(max_examples=150, deadline=None)
@given(st.floats(-0.5, 10.0), st.floats(0.0, 1e3), st.floats(0.0, 1e3), configs())
def test_amplitude_never_rises_when_sigma_rises(force_n, s1, s2, cfg):
    lo, hi = sorted((s1, s2))
    a_lo = map_force(ForceSample(force_n, lo, 0.0), cfg).command.amplitude
    a_hi = map_force(ForceSample(force_n, hi, 0.0), cfg).command.amplitude
    assert abs(a_hi) <= abs(a_lo)  # |command|: clip_min_n < 0 gives negative commands


def test_monotone_over_a_fine_sweep_with_smoothing_state():
    """Steady state through the mapper (mean-5 + first order) is monotone too."""
    cfg = load_preset("paper")
    finals = []
    for f in np.linspace(-0.5, 4.49, 60):
        m = HapticMapper(cfg)
        for k in range(12):
            c = m.update(ForceSample(float(f), 0.1, k / 6))
        finals.append(c.amplitude)
    assert np.all(np.diff(finals) >= 0.0)
    assert finals[0] == 0.0 and finals[-1] > 0.8


@pytest.mark.parametrize("red_min_n", [4.5, 4.0, 3.5])
def test_warning_fires_exactly_at_red_threshold(red_min_n):
    cfg = HapticConfig(red_min_n=red_min_n)
    below = map_force(ForceSample(math.nextafter(red_min_n, 0.0), 0.1, 0.0), cfg).command
    at = map_force(ForceSample(red_min_n, 0.1, 0.0), cfg).command
    assert below.mode is Mode.NUMERIC and below.force_display_n is not None
    assert at.mode is Mode.WARNING and at.band is Band.RED and at.force_display_n is None


@settings(max_examples=150, deadline=None)
@given(configs(), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_warning_fires_exactly_at_the_configured_thresholds(cfg, p, q):
    """For any band edges and sigma gate: the last float below red_min_n (sigma at the gate)
    shows a number, red_min_n warns; a sigma one ulp above the gate warns. Through the
    mapper too, after a history at the value just below."""
    below_n = math.nextafter(cfg.red_min_n, -math.inf)
    sigma_gate_n = cfg.sigma_gate_n if math.isfinite(cfg.sigma_gate_n) else 1.0 + q
    cfg = cfg.replace(sigma_gate_n=sigma_gate_n)
    ok_n = min(cfg.force_min_valid_n + p * (below_n - cfg.force_min_valid_n), below_n)
    shown = map_force(ForceSample(below_n, sigma_gate_n, 0.0), cfg).command
    assert shown.mode is not Mode.WARNING and shown.gate is Gate.NONE
    at = map_force(ForceSample(cfg.red_min_n, 0.0, 0.0), cfg).command
    assert at.mode is Mode.WARNING and at.gate is Gate.RED and at.band is Band.RED
    above = map_force(ForceSample(ok_n, math.nextafter(sigma_gate_n, math.inf), 0.0), cfg)
    assert above.command.mode is Mode.WARNING and above.command.gate is Gate.SIGMA
    if cfg.smoother.kind != "kalman":  # the Kalman filter may overshoot: it warns earlier
        mapper = HapticMapper(cfg)
        for k in range(cfg.smoother.window + 2):
            assert mapper.update(ForceSample(below_n, sigma_gate_n, k)).mode is not Mode.WARNING
        at_m = mapper.update(ForceSample(cfg.red_min_n, 0.0, 100.0))
        assert at_m.mode is Mode.WARNING and at_m.gate is Gate.RED


def test_warning_fires_exactly_above_sigma_gate():
    cfg = HapticConfig(sigma_gate_n=0.25)
    at = map_force(ForceSample(2.0, 0.25, 0.0), cfg).command
    above = map_force(ForceSample(2.0, math.nextafter(0.25, 1.0), 0.0), cfg).command
    assert at.mode is Mode.NUMERIC
    assert above.mode is Mode.WARNING and above.gate is Gate.SIGMA


def test_warning_lasts_while_the_smoothed_value_is_red():
    mapper = HapticMapper(load_preset("paper"))
    modes = [
        mapper.update(ForceSample(f, 0.1, k / 6)).mode for k, f in enumerate([5.0] * 6 + [4.0] * 6)
    ]
    # raw 4 N is Yellow, but the mean of 5 is 4.8, 4.6, then 4.4 N: two more warnings
    assert modes[:8] == [Mode.WARNING] * 8
    assert modes[8:] == [Mode.NUMERIC] * 4


def test_red_warning_is_immediate_even_behind_the_mean_smoother():
    mapper = HapticMapper(load_preset("paper"))
    for k in range(5):
        assert mapper.update(ForceSample(1.0, 0.1, k / 6)).mode is Mode.NUMERIC
    assert mapper.update(ForceSample(9.0, 0.1, 5 / 6)).mode is Mode.WARNING
    # back in range: the number is shown again, smoothed over the 9 N clipped to 5 N
    back = mapper.update(ForceSample(1.0, 0.1, 6 / 6))
    assert back.mode is Mode.NUMERIC and back.force_display_n == pytest.approx((4 + 5) / 5)


@pytest.mark.parametrize("preset", ["paper", "default"])
@pytest.mark.parametrize("kind", ["mean", "none"])
def test_one_newton_step_reaches_90_percent_within_documented_lag(preset, kind):
    cfg = load_preset(preset)
    cfg = cfg.replace(smoother=SmootherConfig(kind=kind))
    bound_s = step_lag_bound_s(cfg)
    dt_s = 1.0 / cfg.update_rate_hz
    for f0 in (0.0, 1.0, 2.0):  # 0->1, 1->2, 2->3 N
        mapper = HapticMapper(cfg)
        t = [k * dt_s for k in range(30)]
        u = [
            mapper.update(ForceSample(f0 + (k >= 10), 0.1, tk)).amplitude for k, tk in enumerate(t)
        ]
        u0, u1 = u[9], u[-1]
        assert u1 > u0
        reached = next(t[k] - t[10] for k in range(10, 30) if u[k] - u0 >= 0.9 * (u1 - u0))
        assert reached <= bound_s + 1e-9


@settings(max_examples=120, deadline=None)
@given(configs(kinds=("mean", "none")), st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_one_newton_step_within_documented_lag_for_any_config(cfg, p, q):
    """A 1 N step anywhere inside Green/Yellow, at the nominal cadence, reaches 90 % of its
    command step within step_lag_bound_s for every gain, dead band, tau, u_max, window."""
    cfg = cfg.replace(**FINITE_NUMERIC)
    hi_n = cfg.red_min_n - 1.0 - 1e-6  # f0 + 1 stays below red_min_n
    assume(hi_n >= cfg.force_min_valid_n)
    f0 = cfg.force_min_valid_n + p * (hi_n - cfg.force_min_valid_n)
    sigma_n = 3.0 * q
    u0 = map_force(ForceSample(f0, sigma_n, 0.0), cfg).command.amplitude
    u1 = map_force(ForceSample(f0 + 1.0, sigma_n, 0.0), cfg).command.amplitude
    assume(u1 > u0)  # a step the dead band or the saturation leaves unchanged has no lag
    bound_s = step_lag_bound_s(cfg)
    dt_s = 1.0 / cfg.update_rate_hz
    mapper = HapticMapper(cfg)
    for k in range(10):
        assert mapper.update(ForceSample(f0, sigma_n, k * dt_s)).amplitude == pytest.approx(u0)
    n_after = round(bound_s / dt_s) + 1  # the updates at t_step + 0 ... + bound
    u = [
        mapper.update(ForceSample(f0 + 1.0, sigma_n, (10 + k) * dt_s)).amplitude
        for k in range(n_after)
    ]
    assert u[-1] - u0 >= 0.9 * (u1 - u0)


def test_documented_lag_of_the_paper_preset():
    # mean of 5 at 6 Hz (4 updates) + first order tau 0.05 s (1 update): 4 / 6 s
    assert step_lag_bound_s(load_preset("paper")) == pytest.approx(4 / 6)
    assert step_lag_bound_s(HapticConfig(smoother=SmootherConfig(kind="kalman"))) is None


def test_stale_time_stamps_hold_the_amplitude():
    cfg = HapticConfig(smoother=SmootherConfig(kind="none"), tau_s=0.0)
    m = HapticMapper(cfg)
    a1 = m.update(ForceSample(2.0, 0.1, 1.0)).amplitude
    dup = m.update(ForceSample(4.0, 0.1, 1.0))  # duplicate time stamp: ignored
    old = m.update(ForceSample(0.0, 0.1, 0.5))  # out of order: ignored
    assert dup.amplitude == a1 and old.amplitude == a1 and old.mode is Mode.NUMERIC
    assert m.update(ForceSample(3.0, 0.1, 1.1)).amplitude > a1  # fresh: accepted
    # a stale estimate that trips a gate still warns
    assert m.update(ForceSample(4.8, 0.1, 0.2)).mode is Mode.WARNING


def test_nan_sample_warns_and_then_numeric_resumes_from_held_state():
    cfg = HapticConfig(smoother=SmootherConfig(kind="none"))
    m = HapticMapper(cfg)
    a = m.update(ForceSample(2.0, 0.1, 0.0)).amplitude
    w = m.update(ForceSample(math.nan, 0.1, 1 / 6))
    assert w.mode is Mode.WARNING and w.band is Band.UNKNOWN and w.gate is Gate.INVALID
    assert m.state.y == a and m.state.t_s == 1 / 6
    assert m.update(ForceSample(2.0, 0.1, 2 / 6)).amplitude == pytest.approx(a)


def test_idle_inside_dead_band_and_display():
    cfg = HapticConfig(deadband=0.05)
    c = map_force(ForceSample(0.2, 0.0, 0.0), cfg).command  # x = 0.04 < 0.05
    assert c.mode is Mode.IDLE and c.amplitude == 0.0 and c.force_display_n == 0.2


def test_command_contract_and_t_issued():
    c = map_force(ForceSample(1.0, 0.1, 2.0), HapticConfig(), t_issued_s=2.04).command
    amplitude, mode, vibration, t_issued_s = c[:4]
    assert (mode, vibration, t_issued_s) == (Mode.NUMERIC, None, 2.04)
    assert amplitude == pytest.approx(1.0 / 5.0 / (1 + (0.1 / 0.5) ** 2) - 0.02)
    assert not c.warning
    assert map_force(ForceSample(1.0, 0.1, math.nan), HapticConfig()).command.t_issued_s == 0.0
    for t_state_s in (math.nan, math.inf):  # no valid time anywhere: 0, never NaN/inf
        step = map_force(
            ForceSample(1.0, 0.1, math.nan), HapticConfig(), FilterState(0.0, t_state_s)
        )
        assert step.command.t_issued_s == 0.0


def test_accepts_any_estimate_like_object():
    class Est:
        force_n = np.float32(1.0)
        sigma_n = np.float64(0.1)
        t_exposure_s = 0.5
        extra = "ignored"

    c = HapticMapper().update(Est())
    assert c.mode is Mode.NUMERIC and isinstance(c.amplitude, float)

    class Bad:
        force_n = "one"
        sigma_n = None
        t_exposure_s = object()

    assert HapticMapper().update(Bad()).mode is Mode.WARNING


def test_upstream_withheld_flag_warns():
    class Est(NamedTuple):
        force_n: float
        sigma_n: float
        t_exposure_s: float
        withheld: bool

    m = HapticMapper()
    assert m.update(Est(1.0, 0.1, 0.0, False)).mode is Mode.NUMERIC
    w = m.update(Est(1.0, 0.1, 0.2, True))
    assert w.mode is Mode.WARNING and w.gate is Gate.UPSTREAM and w.band is Band.GREEN


@pytest.mark.parametrize("kind", ["mean", "kalman", "none"])
@pytest.mark.parametrize(
    ("force_n", "sigma_n"), [(-10.0, 0.1), (0.0, math.nan), (0.0, -0.1), (math.inf, 0.1)]
)
def test_invalid_estimate_is_a_missing_sample_for_the_smoother(kind, force_n, sigma_n):
    """An estimate gated INVALID warns, and does not drag the numbers shown after it."""
    m = HapticMapper(load_preset("paper").replace(smoother=SmootherConfig(kind=kind)))
    for k in range(6):
        m.update(ForceSample(2.0, 0.1, k / 6))
    bad = m.update(ForceSample(force_n, sigma_n, 6 / 6))
    assert bad.mode is Mode.WARNING and bad.gate is Gate.INVALID
    after = m.update(ForceSample(2.0, 0.1, 7 / 6))
    assert after.mode is Mode.NUMERIC and after.force_display_n == pytest.approx(2.0, abs=1e-9)


def test_a_withheld_flag_of_any_true_kind_withholds_the_number():
    """numpy's bool (what `sigma > gate` gives when the gate is a numpy float) withholds too:
    `is True` let a withheld number through as a numeric cue."""
    cfg = load_preset("paper")

    class Withheld(NamedTuple):
        force_n: float
        sigma_n: float
        t_exposure_s: float
        withheld: object

    for flag in (True, np.True_, 1):
        cmd, _ = map_force(Withheld(1.0, 0.05, 1.0, flag), cfg)
        assert cmd.mode is Mode.WARNING and cmd.amplitude == 0.0, flag
    cmd, _ = map_force(Withheld(1.0, 0.05, 1.0, np.False_), cfg)
    assert cmd.mode is Mode.NUMERIC


def test_what_is_not_an_estimate_or_a_number_is_refused_or_warned():
    from haptics import ConfigError, HapticMapper, InvalidForce, band_indices, band_of
    from haptics.bands import Gate, classify

    cfg = load_preset("paper")
    for call in (lambda: map_force(None, cfg), lambda: HapticMapper().update(None)):
        with pytest.raises(ConfigError, match="estimate"):
            call()
    for bad in ("abc", None):
        with pytest.raises(InvalidForce, match="not a number"):
            band_of(bad)
    with pytest.raises(InvalidForce):  # a ValueError too, as before
        band_indices(["x"])
    assert classify("abc", 0.1, cfg).gate is Gate.INVALID  # warned, never shown
