"""The real-time runner on fake stages, one injected fault at a time.

Every run is bounded in simulated time (or ends on the fault), with a generous wall cap; the
checks are semantic: causes, counts, which cue the haptic worker rendered, that every thread
ended. The fakes take microseconds, so the machine's speed only changes how long a test takes.
"""

import math
import sys
import threading
import time

import pytest

from haptics.command import Mode
from haptics.mapper import HapticMapper
from haptics.omega7 import VirtualOmega7
from teleop.realtime.config import RealtimeConfig
from teleop.realtime.dilation import DilationPolicy
from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.fakes import FakeEstimator, FakeRenderer, FakeSim
from teleop.realtime.runner import RealtimeRunner

WALL_CAP_S = 120.0


def make(sim=None, renderer=None, estimator=None, devices=None, **cfg):
    estimator = estimator or FakeEstimator()
    mappers = {s: HapticMapper() for s in estimator.sides}
    devices = devices if devices is not None else {s: VirtualOmega7() for s in estimator.sides}
    return RealtimeRunner(
        sim or FakeSim(),
        renderer or FakeRenderer(),
        estimator,
        mappers,
        devices,
        RealtimeConfig(**cfg),
    )


def assert_all_stopped(runner, result):
    assert result.abandoned == []
    assert not any(w.is_alive() for w in runner.workers)


def test_clean_run_conserves_frame_counts_and_renders_fresh_cues():
    runner = make()
    result = runner.run(sim_s=1.5, wall_s=WALL_CAP_S)
    assert result.cause == "completed", result.detail
    assert result.sim_s == pytest.approx(1.5)
    f = result.frames
    assert f.due == 90  # 60 FPS x 1.5 s (frame 0 is the initial state, before any step)
    assert f.due == f.captured + f.missed + f.superseded + f.in_flight
    assert f.in_flight <= 3  # at most the capture buffers, handed over as the run stopped
    assert f.captured == runner.ring.delivered + f.ring_dropped + runner.ring.queued
    assert f.inferred + f.skipped == runner.ring.delivered
    assert f.inferred >= 1 and len(runner.log) == f.inferred
    # inference picked frames on the every-10th grid (or the next one delivered)
    assert result.latency.n == f.inferred and result.latency.median_ms >= 0.0
    assert math.isclose(
        sum(result.stages[s].n for s in result.stages) / len(result.stages), f.inferred
    )
    rendered = list(runner.haptic.history)
    assert any(r.state == "fresh" and r.mode == Mode.NUMERIC.value for r in rendered)
    assert result.haptic["device_losses"] == {"left": 0}
    assert result.events[0].kind == "start" and result.events[-1].kind == "stop"
    assert result.held_real_time
    assert result.to_json()["frames"]["dropped"] == f.dropped
    assert_all_stopped(runner, result)


def test_inference_stall_switches_the_cue_to_warning_and_never_renders_a_stale_magnitude():
    estimator = FakeEstimator(stall=lambda k: 20 <= k < 30)
    runner = make(estimator=estimator, stale_after_s=0.2)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=60.0, wall_s=WALL_CAP_S)))
    t.start()
    assert estimator.stalled.wait(60.0)
    # wait (bounded) until the watchdog has retired the last command
    for _ in range(600):
        if runner.haptic.watchdog_trips:
            break
        threading.Event().wait(0.05)
    estimator.release.set()
    # then numeric cues again
    for _ in range(600):
        hist = list(runner.haptic.history)
        if any(r.state == "fresh" and r.t_s > _first_stale(hist) for r in hist):
            break
        threading.Event().wait(0.05)
    runner.request_stop("test", "enough")
    t.join(30.0)
    result = out["r"]
    hist = list(runner.haptic.history)
    assert runner.haptic.watchdog_trips >= 1
    t_stale = _first_stale(hist)
    stale = [r for r in hist if r.state == "stale"]
    assert stale and all(r.mode == Mode.WARNING.value and r.amplitude == 0.0 for r in stale)
    # no magnitude older than the limit was ever rendered
    assert all(r.age_s <= 0.2 for r in hist if r.mode == Mode.NUMERIC.value)
    # the switch came within the limit + a bounded scheduling delay of the last fresh exposure
    last_fresh = max(r for r in hist if r.state == "fresh" and r.t_s < t_stale)
    assert t_stale - (last_fresh.t_s - last_fresh.age_s) <= 0.2 + 1.0
    assert any(r.state == "fresh" and r.t_s > t_stale for r in hist), "no recovery"
    assert [e.kind for e in result.events].count("watchdog") >= 2  # tripped, resumed
    assert result.cause == "test"
    assert_all_stopped(runner, result)


def _first_stale(hist):
    return min((r.t_s for r in hist if r.state == "stale"), default=math.inf)


def test_inference_that_keeps_raising_ends_the_run_cleanly_with_the_cause():
    runner = make(estimator=FakeEstimator(fail=lambda k: k >= 30), max_consecutive_errors=3)
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "inference_failed"
    assert "3 inference errors in a row" in result.detail
    assert "injected inference failure" in result.detail
    assert result.faults["inference_error"] == 3
    assert result.sim_s < 60.0
    last = runner.mailbox.read().value
    assert last.cause == "inference_error"
    assert all(c.mode is Mode.WARNING and c.amplitude == 0.0 for c in last.commands.values())
    assert result.to_json()["failures"][0]["cause"] == "inference_failed"
    assert_all_stopped(runner, result)
    assert result.failure.startswith("inference_failed: 3 inference errors in a row")


def test_one_inference_error_is_counted_and_the_run_goes_on():
    runner = make(estimator=FakeEstimator(fail=lambda k: k == 30))
    result = runner.run(sim_s=1.5, wall_s=WALL_CAP_S)
    assert result.cause == "completed"
    assert result.faults == {"inference_error": 1}
    assert result.failure == ""  # a clean end


class _CheckpointGone(FakeEstimator):
    """Preprocessing that fails for a reason that is not the frame's (a checkpoint error)."""

    def preprocess(self, frame):
        from perception.errors import CheckpointError

        raise CheckpointError("model.pt", "file does not exist")


def test_a_preprocessing_error_that_is_not_the_frame_s_ends_the_run():
    """Only a bad frame (its format, NaN) is warned and passed over; a checkpoint error in
    preprocessing is an inference error, and repeated ends the run (it read as 'completed'
    with every frame a bad frame)."""
    runner = make(estimator=_CheckpointGone(), max_consecutive_errors=3)
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "inference_failed" and "file does not exist" in result.detail
    assert "bad_frame" not in result.faults
    assert_all_stopped(runner, result)


def test_nan_and_black_frames_and_nan_estimates_give_warnings_not_numbers():
    """Black frames around due frame 20, NaN frames around 40, NaN estimates around 60 (wide
    ranges: a late inference takes the newest due frame, which stays inside them)."""
    estimator = FakeEstimator(nan=lambda k: 55 <= k < 70)
    renderer = FakeRenderer(black=set(range(15, 27)), nonfinite=set(range(33, 47)))
    runner = make(estimator=estimator, renderer=renderer)
    published = []
    original = runner.mailbox.publish
    runner.mailbox.publish = lambda v: (published.append(v), original(v))[1]
    result = runner.run(sim_s=1.5, wall_s=WALL_CAP_S)
    summary = [(p.frame_index, p.cause) for p in published]
    assert result.cause == "completed"
    assert result.faults.get("black_frame", 0) >= 1, summary
    assert result.faults.get("nonfinite_frame", 0) >= 1, summary
    assert result.faults.get("nonfinite_estimate", 0) >= 1, summary
    bad_frames = {p.frame_index for p in published if p.cause}
    assert not bad_frames & set(estimator.seen)  # a bad frame never reaches the estimator
    for p in published:
        if p.cause or 55 <= p.frame_index < 70:
            assert all(c.mode is Mode.WARNING and c.amplitude == 0.0 for c in p.commands.values())
    assert any(not p.cause and p.commands["left"].mode is not Mode.WARNING for p in published)


def test_capture_falling_behind_counts_drops_and_never_queues_without_bound():
    renderer = FakeRenderer(hold=lambda k: k == 10)  # the 11th render blocks until released
    runner = make(renderer=renderer, capture_buffers=3)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=3.0, wall_s=WALL_CAP_S)))
    t.start()
    for _ in range(1200):  # physics goes on while capture is stuck
        if runner.capture.missed >= 20:
            break
        assert len(runner.capture._filled) <= 3
        threading.Event().wait(0.01)
    assert runner.capture.missed >= 20
    renderer.release.set()
    t.join(WALL_CAP_S)
    result = out["r"]
    assert result.cause == "completed"
    f = result.frames
    assert f.due == 180 and f.due == f.captured + f.missed + f.superseded + f.in_flight
    assert f.missed >= 20 and f.superseded >= 1  # the buffers filled during the hold
    assert f.dropped == f.missed + f.superseded + f.ring_dropped
    assert result.frames.captured > 11  # capture resumed after the hold


def test_inference_falling_behind_drops_oldest_frames_in_the_ring():
    estimator = FakeEstimator(stall=lambda k: k == 10)  # the 2nd inferred frame holds it
    runner = make(estimator=estimator, ring_depth=8)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=3.0, wall_s=WALL_CAP_S)))
    t.start()
    assert estimator.stalled.wait(60.0)
    for _ in range(1200):  # let 30 more frames arrive while inference is held
        if runner.capture.captured >= 45:
            break
        assert runner.ring.queued <= 8
        threading.Event().wait(0.01)
    estimator.release.set()
    t.join(WALL_CAP_S)
    result = out["r"]
    assert result.cause == "completed"
    assert result.frames.ring_dropped >= 45 - 11 - 8  # all but the newest 8 were overwritten
    assert runner.ring.delivered + runner.ring.dropped + runner.ring.queued == runner.ring.produced


class FlakyOmega7(VirtualOmega7):
    """A virtual Omega 7 that can be unplugged: while unplugged every I/O raises (OSError)
    and connect() fails."""

    def __init__(self):
        super().__init__()
        self.unplugged = threading.Event()
        self.renders = 0

    def _send_force(self, force_n, gripper_force_n):
        if self.unplugged.is_set():
            raise OSError("USB device gone")
        self.renders += 1
        super()._send_force(force_n, gripper_force_n)

    def _open(self):
        if self.unplugged.is_set():
            raise OSError("no such device")
        super()._open()

    def _close(self):
        pass


def test_haptic_device_disconnects_and_comes_back():
    device = FlakyOmega7()
    runner = make(devices={"left": device}, device_retry_s=0.02, device_timeout_s=60.0)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=60.0, wall_s=WALL_CAP_S)))
    t.start()
    for _ in range(1200):
        if device.renders >= 20:
            break
        threading.Event().wait(0.01)
    device.unplugged.set()
    for _ in range(1200):
        if runner.haptic.device_losses.get("left"):
            break
        threading.Event().wait(0.01)
    renders_while_lost = device.renders
    threading.Event().wait(0.2)
    assert device.renders == renders_while_lost  # nothing reaches a lost device
    device.unplugged.clear()
    for _ in range(1200):
        if device.renders > renders_while_lost + 10:
            break
        threading.Event().wait(0.01)
    runner.request_stop("test", "enough")
    t.join(30.0)
    result = out["r"]
    assert result.cause == "test"
    assert result.haptic["device_losses"] == {"left": 1}
    assert result.haptic["device_down_s"]["left"] > 0.0
    msgs = [e.message for e in result.events if e.kind == "device"]
    assert any("lost" in m for m in msgs) and any("back after" in m for m in msgs)
    assert device.renders > renders_while_lost + 10
    assert_all_stopped(runner, result)


def test_a_device_that_stays_lost_ends_the_run_with_device_lost():
    device = FlakyOmega7()
    runner = make(devices={"left": device}, device_retry_s=0.02, device_timeout_s=0.3)
    device.unplugged.set()  # absent from the start: the run does not start, and says why
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "device_unavailable"
    assert "did not connect: OSError: no such device" in result.detail
    assert result.sim_s == 0.0 and not runner.physics.is_alive()
    device.unplugged.clear()
    runner = make(devices={"left": device}, device_retry_s=0.02, device_timeout_s=0.3)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=60.0, wall_s=WALL_CAP_S)))
    t.start()
    for _ in range(1200):
        if device.renders >= 5:
            break
        threading.Event().wait(0.01)
    device.unplugged.set()
    t.join(WALL_CAP_S)
    result = out["r"]
    assert result.cause == "device_lost"
    assert "did not come back within 0.3 s" in result.detail
    assert_all_stopped(runner, result)


def test_a_physics_error_ends_the_run_with_its_cause():
    runner = make(sim=FakeSim(fail_at_step=50))
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "physics_failed"
    assert "FakeSimError: injected physics failure at step 50" in result.detail
    assert result.sim_s < 1.0
    assert_all_stopped(runner, result)


def test_a_machine_too_slow_declares_a_dilation_and_runs_on():
    """Each 5 ms step sleeps 12 ms: no machine keeps up. The run declares a dilation (an
    event, echoed to stderr by the CLI) and completes its simulated time at that pace."""
    sim = FakeSim(step_cost_s=0.012)
    runner = make(sim=sim, dilation=DilationPolicy(lag_limit_s=0.05, window_s=0.5))
    result = runner.run(sim_s=1.0, wall_s=WALL_CAP_S)
    assert result.cause == "completed"
    assert not result.held_real_time and result.to_json()["held_real_time"] is False
    assert result.dilation > 1.5
    assert result.real_time_factor < 1.0 / 1.5
    changes = result.dilation_changes
    assert changes and changes[0].reason == "too_slow"
    assert any(e.kind == "dilation" and "cannot hold real time" in e.message for e in result.events)
    assert result.to_json()["dilation_changes"][0]["new"] == pytest.approx(changes[0].new)


def test_the_dilation_limit_ends_the_run_as_too_slow():
    sim = FakeSim(step_cost_s=0.03)
    runner = make(sim=sim, dilation=DilationPolicy(lag_limit_s=0.05, window_s=0.3, max_dilation=2))
    result = runner.run(sim_s=30.0, wall_s=WALL_CAP_S)
    assert result.cause == "too_slow"
    assert_all_stopped(runner, result)


def test_a_stalled_thread_cannot_hang_the_stop():
    """An estimator that never returns (stuck in native code) cannot be interrupted; the run
    still ends within the stop timeout and names the thread it left behind."""
    estimator = FakeEstimator(stall=lambda k: k >= 10)
    runner = make(estimator=estimator, stop_timeout_s=0.3)
    out = {}
    t = threading.Thread(target=lambda: out.update(r=runner.run(sim_s=60.0, wall_s=WALL_CAP_S)))
    t.start()
    assert estimator.stalled.wait(60.0)
    runner.request_stop("test", "stop while stalled")
    t.join(30.0)
    assert not t.is_alive()
    result = out["r"]
    assert result.abandoned == ["inference"]
    assert result.stop_s < 0.3 + 0.5
    estimator.release.set()
    # a stalled thread is a failure whatever the cause says: a live command exits 1 with it
    from teleop.realtime.result import exit_status

    assert "stalled thread(s) inference" in result.failure
    assert exit_status(result, "silsim bench latency") == 1


def test_a_runner_runs_once_and_checks_its_durations():
    runner = make()
    with pytest.raises(InvalidRealtimeOption, match="wall_s"):
        runner.run(wall_s=0.0)
    runner = make()
    runner.run(sim_s=0.1, wall_s=WALL_CAP_S)
    with pytest.raises(InvalidRealtimeOption, match="one run per RealtimeRunner"):
        runner.run(sim_s=0.1)


def test_the_run_shortens_the_gil_switch_interval_and_restores_it():
    class Recording(FakeEstimator):
        def infer(self, prepared, frame):
            self.intervals.append(sys.getswitchinterval())
            return super().infer(prepared, frame)

    estimator = Recording()
    estimator.intervals = []
    before = sys.getswitchinterval()
    result = make(estimator=estimator, gil_switch_interval_s=0.0002).run(
        sim_s=0.5, wall_s=WALL_CAP_S
    )
    assert result.cause == "completed", result.detail
    assert estimator.intervals and estimator.intervals == pytest.approx(
        [0.0002] * len(estimator.intervals)
    )
    assert sys.getswitchinterval() == before
    with pytest.raises(InvalidRealtimeOption, match="gil_switch_interval_s"):
        RealtimeConfig(gil_switch_interval_s=0.0)


def test_runner_rejects_devices_without_a_mapper():
    with pytest.raises(InvalidRealtimeOption, match="devices"):
        make(devices={"right": VirtualOmega7()})


class _SlowToOpen(FakeRenderer):
    """A renderer whose open() takes `open_s` (a hung EGL context, say)."""

    def __init__(self, open_s: float) -> None:
        super().__init__()
        self.open_s = open_s

    def open(self) -> None:
        time.sleep(self.open_s)
        super().open()


def test_a_stop_while_the_renderer_opens_ends_the_wait_at_once():
    """Ctrl-C (a stop request) while the renderer opens: the run ends then, not when the
    renderer has opened or the startup timeout (60 s) has passed."""
    renderer = _SlowToOpen(10.0)
    runner = make(renderer=renderer)
    threading.Timer(0.3, lambda: runner.request_stop("interrupted", "Ctrl-C")).start()
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "interrupted"
    assert renderer.opened_on is None  # it returned while the renderer was still opening


def test_a_renderer_that_never_opens_in_time_ends_the_run_as_capture_failed():
    runner = make(renderer=_SlowToOpen(1.5), startup_timeout_s=0.2)
    result = runner.run(sim_s=60.0, wall_s=WALL_CAP_S)
    assert result.cause == "capture_failed" and "did not open in time" in result.detail
    assert result.failure.startswith("capture_failed")
