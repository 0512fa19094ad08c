"""Pure logic of the real-time mode: the timebase, the dilation monitor, the watchdog's cue,
frame faults, the timing records and the config checks (no threads, no clock)."""

import io
import math

import numpy as np
import pytest

from haptics.command import HapticCommand, Mode
from haptics.warning import PulseTrain
from teleop.realtime.config import RealtimeConfig
from teleop.realtime.dilation import DilationMonitor, DilationPolicy
from teleop.realtime.errors import InvalidRealtimeOption, RealtimeError
from teleop.realtime.events import EventLog
from teleop.realtime.frame import CommandSet
from teleop.realtime.inference import frame_fault
from teleop.realtime.records import STAGES, LatencyLog, percentiles
from teleop.realtime.timebase import Timebase
from teleop.realtime.watchdog import select_cue

# --- timebase and dilation ---------------------------------------------------------------


def test_timebase_maps_both_ways_and_stays_continuous_when_dilated():
    tb = Timebase(100.0)
    assert tb.wall_of(2.0) == 102.0 and tb.sim_of(103.0) == 3.0
    tb.declare(2.0, t_sim_s=3.0, t_wall_s=104.0)  # 1 s of lag declared at sim 3 s
    assert tb.wall_of(3.0) == 104.0
    assert tb.wall_of(4.0) == 106.0
    assert tb.sim_of(105.0) == pytest.approx(3.5)
    with pytest.raises(InvalidRealtimeOption, match="dilation"):
        tb.declare(0.0, 0.0, 0.0)


def _feed(monitor, t_wall, t_sim, busy, rate, busy_frac, seconds, dt=0.02):
    """Samples every dt of wall time, sim advancing at `rate`; returns the changes."""
    changes = []
    for _ in range(round(seconds / dt)):
        t_wall += dt
        t_sim += rate * dt
        busy += busy_frac * dt
        c = monitor.update(t_wall, t_sim, busy)
        if c is not None:
            changes.append(c)
            t_sim = monitor.timebase.sim_of(t_wall)  # the state is now due at the anchor
    return changes, t_wall, t_sim, busy


def test_a_slow_machine_gets_a_measured_dilation_declared_once():
    tb = Timebase(0.0)
    monitor = DilationMonitor(tb, DilationPolicy(lag_limit_s=0.1, window_s=1.0, headroom=1.15))
    changes, t_wall, t_sim, busy = _feed(monitor, 0.0, 0.0, 0.0, 0.5, 1.0, 3.0)
    assert len(changes) == 1
    c = changes[0]
    assert c.reason == "too_slow" and c.old == 1.0
    assert c.measured_rate == pytest.approx(0.5, rel=0.05)
    assert c.new == pytest.approx(1.15 / 0.5, rel=0.05)
    assert "cannot hold real time" in c.message() and "dilation" in c.message()
    assert tb.dilation == c.new
    # at the declared pace the physics keeps up: no second declaration
    more, *_ = _feed(monitor, t_wall, t_sim, busy, 1.0 / tb.dilation, 0.9, 3.0)
    assert more == []


def test_a_short_hiccup_that_catches_up_declares_nothing():
    tb = Timebase(0.0)
    monitor = DilationMonitor(tb)
    # 0.15 s behind, but running at 1.2x over the window: catching up
    changes = []
    for i in range(1, 200):
        t_wall = i * 0.02
        t_sim = min(t_wall - 0.15 + 0.2 * t_wall, t_wall)
        c = monitor.update(t_wall, t_sim, 0.5 * t_wall)
        if c is not None:
            changes.append(c)
    assert changes == []


def test_the_dilation_relaxes_when_the_physics_has_room_again():
    tb = Timebase(0.0)
    policy = DilationPolicy(relax_busy=0.5, relax_after_s=2.0, relax_target_busy=0.75)
    monitor = DilationMonitor(tb, policy)
    tb.declare(3.0, 0.0, 0.0)
    changes = []
    for i in range(1, 301):  # 6 s, the physics on schedule and busy 30 % of the time
        t_wall = i * 0.02
        c = monitor.update(t_wall, tb.sim_of(t_wall), 0.3 * t_wall)
        if c is not None:
            changes.append(c)
    assert changes and {c.reason for c in changes} == {"relaxed"}
    assert changes[0].new == pytest.approx(0.75 * 3.0)  # at most a quarter per step
    assert tb.dilation >= 1.0 and all(c.new < c.old for c in changes)
    assert "lowered" in changes[0].message()


def test_a_relax_that_proves_too_far_doubles_the_wait_before_the_next():
    tb = Timebase(0.0)
    monitor = DilationMonitor(tb, DilationPolicy(relax_after_s=1.0, window_s=0.5))
    tb.declare(2.0, 0.0, 0.0)
    t, relax_at = 0.0, None
    while relax_at is None:  # on schedule, hardly busy: relaxes after ~1 s
        t += 0.02
        c = monitor.update(t, tb.sim_of(t), 0.1 * t)
        if c is not None:
            relax_at = t
    # now too slow at once: physics at 0.3x, busy
    sim = tb.sim_of(t)
    changes = []
    for _ in range(100):
        t += 0.02
        sim += 0.3 * 0.02
        c = monitor.update(t, sim, t)
        if c is not None:
            changes.append(c)
            sim = tb.sim_of(t)
    assert changes[0].reason == "too_slow"
    assert monitor._relax_after_s == 2.0


def test_the_dilation_limit_is_reported_as_such():
    tb = Timebase(0.0)
    monitor = DilationMonitor(tb, DilationPolicy(max_dilation=1.5))
    changes, *_ = _feed(monitor, 0.0, 0.0, 0.0, 0.1, 1.0, 2.0)
    assert changes[0].reason == "limit" and changes[0].new == 1.5
    assert "ending the run" in changes[0].message()


@pytest.mark.parametrize(
    "field,value",
    [("lag_limit_s", 0.0), ("window_s", -1), ("headroom", 0.5), ("max_dilation", math.nan)],
)
def test_bad_dilation_policy_is_a_named_error(field, value):
    with pytest.raises(InvalidRealtimeOption, match=f"dilation.{field}"):
        DilationPolicy(**{field: value})


# --- the watchdog's cue ------------------------------------------------------------------

WARN = PulseTrain()


def _set(t_exposure, amplitude=0.4):
    cmd = HapticCommand(amplitude, Mode.NUMERIC, None, t_exposure + 0.02)
    return CommandSet({"left": cmd}, 7, t_exposure, t_exposure + 0.02)


def test_fresh_command_is_rendered_as_published():
    cue = select_cue(_set(10.0), "left", 10.3, 0.5, WARN, 0.0)
    assert cue.state == "fresh" and cue.command.amplitude == 0.4
    assert cue.age_s == pytest.approx(0.3)


def test_stale_command_becomes_the_warning_without_magnitude():
    cue = select_cue(_set(10.0), "left", 10.51, 0.5, WARN, 0.0)
    assert cue.state == "stale"
    assert cue.command.mode is Mode.WARNING and cue.command.amplitude == 0.0
    assert cue.command.vibration == WARN


def test_nan_exposure_is_never_fresh():
    cue = select_cue(_set(math.nan), "left", 10.0, 0.5, WARN, 0.0)
    assert cue.state == "stale" and cue.command.amplitude == 0.0


def test_before_the_first_estimate_neutral_then_warning():
    start = select_cue(None, "left", 0.2, 0.5, WARN, 0.0)
    assert start.state == "starting" and start.command.mode is Mode.IDLE
    assert start.command.amplitude == 0.0 and start.command.vibration is None
    late = select_cue(None, "left", 0.6, 0.5, WARN, 0.0)
    assert late.state == "no_estimate" and late.command.mode is Mode.WARNING


# --- frame faults and records ------------------------------------------------------------


def test_frame_fault_names_black_and_nonfinite_frames():
    ok = np.full((4, 4, 3), 90, np.uint8)
    assert frame_fault(ok) == ""
    assert frame_fault(np.zeros((4, 4, 3), np.uint8)) == "black_frame"
    assert frame_fault(np.full((4, 4, 3), 8, np.uint8)) == "black_frame"
    assert frame_fault(np.full((4, 4, 3), 9, np.uint8)) == ""
    f = np.full((4, 4, 3), 0.5, np.float32)
    assert frame_fault(f) == ""
    f[1, 2, 0] = np.inf
    assert frame_fault(f) == "nonfinite_frame"
    assert frame_fault(np.zeros((4, 4, 3), np.float32)) == "black_frame"


def test_stages_tile_the_latency_exactly():
    log = LatencyLog()
    log.add(0, 1.000, 1.004, 1.006, 1.007, 1.017, 1.018)
    log.add(10, 2.000, 2.003, 2.009, 2.010, 2.022, 2.0225)
    stages = log.stages_s()
    assert list(stages) == list(STAGES)
    total = sum(stages.values())
    np.testing.assert_allclose(total, log.latency_s(), atol=1e-12)
    np.testing.assert_allclose(stages["network"], [0.010, 0.012], atol=1e-12)
    assert len(log) == 2 and list(log.latency_s(1)) == pytest.approx([0.0225])


def test_percentiles_of_nothing_are_nan():
    p = percentiles([])
    assert p.n == 0 and math.isnan(p.median_ms)
    q = percentiles([0.01, 0.02, 0.03, math.nan])
    assert q.n == 3 and q.median_ms == pytest.approx(20.0)


def test_event_log_echoes_and_is_bounded():
    out = io.StringIO()
    log = EventLog(10.0, out, max_events=2)
    log.add(11.5, "dilation", "slow")
    log.add(12.0, "watchdog", "stale")
    log.add(13.0, "x", "dropped")
    assert [e.kind for e in log.events] == ["dilation", "watchdog"]
    assert log.suppressed == 1
    assert "[   1.50 s] slow" in out.getvalue()


# --- config --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field,value",
    [
        ("infer_every", 0),
        ("ring_depth", 1.5),
        ("stale_after_s", 0.0),
        ("haptic_rate_max_hz", math.inf),
        ("black_level", 255),
        ("max_consecutive_errors", True),
        ("dilation", 2.0),
    ],
)
def test_bad_realtime_config_is_a_named_error(field, value):
    with pytest.raises(InvalidRealtimeOption, match=field) as info:
        RealtimeConfig(**{field: value})
    assert isinstance(info.value, RealtimeError)
    assert info.value.value == value


def test_haptic_rate_is_the_servo_rate_capped():
    cfg = RealtimeConfig(haptic_rate_max_hz=250.0)
    assert cfg.haptic_rate_hz(1000.0) == 250.0
    assert cfg.haptic_rate_hz(4.0) == 4.0
