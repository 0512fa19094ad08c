"""The real-time runner: starts the four workers, watches them, stops them, reports.

Threads: physics (paced stepping with the control stages, snapshots), capture (GL render ->
ring), inference (every Nth frame -> estimate -> haptic mapping -> latest command), haptic
I/O (watchdog -> device at its servo rate). The calling thread only watches: it ends the run
when the wall or simulated duration is reached, a worker fails (its cause goes into the
result), or SIGINT arrives (when called from the main thread, Ctrl-C stops every thread
within `stop_timeout_s`; the workers wait on one stop event, so they see it at once).
Nothing blocks forever: every wait has a timeout, the threads are daemons, and a thread
still alive after the stop timeout is named in `abandoned` (the run still returns).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping

from haptics.device import HapticDevice
from haptics.errors import HapticsError
from haptics.mapper import HapticMapper
from teleop.realtime.capture import CaptureWorker, SnapshotRenderer
from teleop.realtime.config import RealtimeConfig
from teleop.realtime.dilation import DilationMonitor
from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.events import EventLog
from teleop.realtime.frame import CapturedFrame, CommandSet
from teleop.realtime.haptic_io import HapticIoWorker
from teleop.realtime.inference import InferenceWorker
from teleop.realtime.mailbox import Mailbox
from teleop.realtime.physics import PhysicsWorker
from teleop.realtime.records import STAGES, LatencyLog, percentiles
from teleop.realtime.result import FrameCounts, RealtimeResult, WindowStats
from teleop.realtime.ring import FrameRing
from teleop.realtime.stages import EstimatorStage, SimStage
from teleop.realtime.timebase import Timebase, now_s
from teleop.realtime.worker import Worker

__all__ = ["RealtimeRunner", "rss_bytes"]


def rss_bytes() -> int:
    """Resident set size of this process now [bytes] (Linux /proc; else the peak)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


@contextlib.contextmanager
def _switch_interval(interval_s: float) -> Iterator[None]:
    """The interpreter's GIL switch interval set to interval_s [s], restored after."""
    previous = sys.getswitchinterval()
    sys.setswitchinterval(interval_s)
    try:
        yield
    finally:
        sys.setswitchinterval(previous)


def _servo_rate_hz(device: HapticDevice) -> float:
    """A device's servo rate [Hz] (its config's servo_rate_hz; 1 kHz when it has none)."""
    return float(getattr(getattr(device, "config", None), "servo_rate_hz", 1000.0))


class RealtimeRunner:
    """One real-time run of the loop's stages; `run()` returns a RealtimeResult."""

    def __init__(
        self,
        sim: SimStage,
        renderer: SnapshotRenderer,
        estimator: EstimatorStage,
        mappers: Mapping[str, HapticMapper],
        devices: Mapping[str, HapticDevice],
        config: RealtimeConfig | None = None,
        *,
        events: EventLog | None = None,
        window_s: float = math.inf,
        on_window: Callable[[WindowStats], None] | None = None,
        on_publish: Callable[[CapturedFrame, CommandSet], None] | None = None,
    ) -> None:
        self.config = cfg = config or RealtimeConfig()
        if not (window_s == math.inf or (isinstance(window_s, int | float) and window_s > 0)):
            raise InvalidRealtimeOption("window_s", window_s, "a number > 0 (inf: no windows)")
        unknown = sorted(set(devices) - set(mappers))
        if unknown:
            raise InvalidRealtimeOption("devices", sorted(devices), f"sides of {sorted(mappers)}")
        self.sim, self.renderer, self.estimator = sim, renderer, estimator
        self.mappers, self.devices = dict(mappers), dict(devices)
        self.events = events or EventLog()
        self.window_s, self.on_window = window_s, on_window
        self.stop_event = threading.Event()
        self.done_event = threading.Event()
        self.ring: FrameRing[CapturedFrame] = FrameRing(cfg.ring_depth)
        self.mailbox: Mailbox[CommandSet] = Mailbox()
        self.log = LatencyLog()
        self.timebase = Timebase(now_s())
        self.monitor = DilationMonitor(self.timebase, cfg.dilation)
        self.capture = CaptureWorker(renderer, self.ring, self.stop_event, cfg.capture_buffers)
        self.physics = PhysicsWorker(
            sim,
            self.capture,
            self.monitor,
            self.stop_event,
            max_batch=cfg.max_batch_steps,
            done=self.done_event,
            events=self.events,
        )
        self.inference = InferenceWorker(
            self.ring,
            estimator,
            self.mappers,
            self.mailbox,
            self.stop_event,
            every_n=cfg.infer_every,
            max_consecutive_errors=cfg.max_consecutive_errors,
            black_level=cfg.black_level,
            log=self.log,
            on_publish=on_publish,
        )
        servo = min((_servo_rate_hz(d) for d in devices.values()), default=1000.0)
        warning = next(iter(self.mappers.values())).config.warning if self.mappers else None
        if warning is None:
            raise InvalidRealtimeOption("mappers", {}, "at least one side")
        self.haptic = HapticIoWorker(
            self.devices,
            self.mailbox,
            self.stop_event,
            warning,
            rate_hz=cfg.haptic_rate_hz(servo),
            stale_after_s=cfg.stale_after_s,
            dilation=lambda: self.timebase.dilation,
            retry_s=cfg.device_retry_s,
            timeout_s=cfg.device_timeout_s,
            events=self.events,
        )
        self.workers: list[Worker] = [self.capture, self.physics, self.inference, self.haptic]
        self._cause = ""
        self._detail = ""
        self._started = False
        self.t_start_s = math.nan

    # control from other threads ---------------------------------------------------------
    def request_stop(self, cause: str = "stopped", detail: str = "") -> None:
        """End the run from any thread (the first cause given wins)."""
        if not self._cause:
            self._cause, self._detail = cause, detail
        self.stop_event.set()

    @contextlib.contextmanager
    def _sigint(self, enabled: bool) -> Iterator[None]:
        if not enabled or threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum: int, frame: object) -> None:
            self.request_stop("interrupted", "SIGINT (Ctrl-C)")

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)

    # the run ----------------------------------------------------------------------------
    def run(
        self, *, wall_s: float = math.inf, sim_s: float = math.inf, handle_sigint: bool = True
    ) -> RealtimeResult:
        """Run until wall_s [s] of wall time or sim_s [s] of simulated time (first reached),
        a failure, request_stop() or SIGINT."""
        for name, v in (("wall_s", wall_s), ("sim_s", sim_s)):
            if not (isinstance(v, int | float) and v > 0):
                raise InvalidRealtimeOption(name, v, "a number > 0 (inf: no limit)")
        if self._started:
            raise InvalidRealtimeOption("run", "twice", "one run per RealtimeRunner")
        self._started = True
        self.physics.until_steps = (
            math.inf if math.isinf(sim_s) else max(1, round(sim_s / self.sim.dt_s))
        )
        with self._sigint(handle_sigint), _switch_interval(self.config.gil_switch_interval_s):
            return self._run(wall_s)

    def _run(self, wall_s: float) -> RealtimeResult:
        cfg = self.config
        connected = []
        try:
            for side, device in self.devices.items():
                if device.is_connected:
                    continue
                try:
                    device.connect()
                except (HapticsError, OSError) as exc:
                    self.request_stop(
                        "device_unavailable",
                        f"haptic device {side} did not connect: {type(exc).__name__}: {exc}",
                    )
                    break
                connected.append(device)
            if not self.stop_event.is_set():
                self.capture.start()
                self._await_capture(cfg.startup_timeout_s)
            t0 = now_s()
            self.timebase.declare(1.0, 0.0, t0)
            self.t_start_s = self.events.t0_s = t0
            cpu0 = time.process_time()
            if not self.stop_event.is_set():
                for w in (self.physics, self.inference, self.haptic):
                    w.start()
                self.events.add(
                    t0,
                    "start",
                    f"real-time loop started: physics {self.sim.dt_s * 1e3:g} ms steps, "
                    f"inference every {cfg.infer_every} frames, haptic I/O "
                    f"{1.0 / self.haptic.period_s:g} Hz",
                )
            windows = self._watch(t0, wall_s)
            t_stop = now_s()
            wall = t_stop - t0
            cpu = time.process_time() - cpu0
            self.stop_event.set()
            abandoned = self._join(t_stop + cfg.stop_timeout_s)
            stop_s = now_s() - t_stop
        finally:
            self.stop_event.set()
            for device in connected:
                if not self.haptic.is_alive():
                    with contextlib.suppress(Exception):
                        device.disconnect()
        self.events.add(now_s(), "stop", f"run ended: {self._cause} {self._detail}".strip())
        return self._result(wall, cpu, stop_s, abandoned, windows)

    def _watch(self, t0: float, wall_s: float) -> list[WindowStats]:
        windows: list[WindowStats] = []
        next_window = t0 + self.window_s
        mark = (0, 0, 0)
        while not self.stop_event.wait(0.05):
            now = now_s()
            if self.done_event.is_set():
                self.request_stop("completed", "simulated duration reached")
            elif now - t0 >= wall_s:
                self.request_stop("completed", "wall duration reached")
            if now >= next_window:
                w, mark = self._window(now - t0, mark)
                windows.append(w)
                if self.on_window is not None:
                    self.on_window(w)
                next_window += self.window_s
        failures = [w.failure for w in self.workers if w.failure is not None]
        if failures and self._cause in ("", "stopped"):
            self._cause, self._detail = failures[0].cause, failures[0].detail
        if not self._cause:
            self._cause = "stopped"
        return windows

    def _window(self, t_s: float, mark: tuple[int, int, int]) -> tuple[WindowStats, tuple]:
        n = len(self.log)
        due = self.capture.offered + self.capture.missed
        dropped = self.capture.dropped + self.ring.dropped
        lat = percentiles(self.log.latency_s(mark[0], n))
        stats = WindowStats(
            t_s,
            rss_bytes(),
            lat.p95_ms,
            lat.median_ms,
            n - mark[0],
            due - mark[1],
            dropped - mark[2],
            self.timebase.dilation,
        )
        return stats, (n, due, dropped)

    def _await_capture(self, timeout_s: float) -> None:
        """Wait for the renderer to open, in short waits: a stop (Ctrl-C) while it opens ends
        the wait at once, not after the startup timeout."""
        deadline = now_s() + timeout_s
        while not self.capture.opened.wait(0.05):
            if self.stop_event.is_set():
                return
            if now_s() >= deadline:
                self.request_stop("capture_failed", "the renderer did not open in time")
                return

    def _join(self, deadline: float) -> list[str]:
        self.ring.wake()
        self.capture.wake()
        for w in self.workers:
            if w.is_alive():
                w.join(max(0.0, deadline - now_s()))
        return [w.name for w in self.workers if w.is_alive()]

    def _result(
        self, wall: float, cpu: float, stop_s: float, abandoned: list[str], windows: list
    ) -> RealtimeResult:
        cap, inf, hap = self.capture, self.inference, self.haptic
        frames = FrameCounts(
            due=cap.offered + cap.missed,
            captured=cap.captured,
            missed=cap.missed,
            superseded=cap.superseded,
            ring_dropped=self.ring.dropped,
            skipped=inf.skipped,
            inferred=inf.inferred,
            in_flight=len(cap._filled),  # the threads have ended: nothing changes it now
        )
        stages = {k: percentiles(v) for k, v in self.log.stages_s().items()}
        sim_s = self.physics.sim_s
        wall = max(wall, 1e-9)
        return RealtimeResult(
            cause=self._cause,
            detail=self._detail,
            wall_s=wall,
            sim_s=sim_s,
            real_time_factor=sim_s / wall,
            dilation=self.timebase.dilation,
            dilation_changes=list(self.monitor.changes),
            max_lag_s=self.monitor.max_lag_s,
            frames=frames,
            capture_hz=cap.captured / wall,
            inference_hz=inf.inferred / wall,
            latency=percentiles(self.log.latency_s()),
            stages={s: stages[s] for s in STAGES},
            cpu_use=cpu / wall,
            thread_cpu_s={w.name: w.cpu_s for w in self.workers},
            haptic={
                "rate_hz": 1.0 / hap.period_s,
                "ticks": hap.ticks,
                "cue_states": dict(hap.counts),
                "watchdog_trips": hap.watchdog_trips,
                "device_losses": hap.device_losses,
                "device_down_s": hap.device_down_s,
                "max_numeric_age_s": hap.max_numeric_age_s(),
                "stale_after_s": self.config.stale_after_s,
                "stale_after_max_s": hap.stale_after_max_s,
            },
            faults=dict(inf.faults),
            events=list(self.events.events),
            stop_s=stop_s,
            abandoned=abandoned,
            windows=windows,
            failures=[
                {"worker": f.worker, "cause": f.cause, "detail": f.detail}
                for w in self.workers
                if (f := w.failure) is not None
            ],
        )
