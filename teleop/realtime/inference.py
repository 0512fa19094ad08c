"""The inference worker: every Nth frame from the ring -> estimate -> haptic mapping -> publish.

It sleeps until the ring has frames, pops all of them and infers on the newest frame whose
index reached the next due one (frames 0, N, 2N, ...; if a due frame was dropped, the next
delivered frame stands in). Frames it passes over are `skipped` (not inferred by design);
overwritten ones are the ring's `dropped`.

Faults, each ending in a command set that carries no stale or made-up magnitude:
- a black frame (every pixel <= black_level) or one the preprocessing rejects (NaN/inf,
  wrong shape or dtype): a warning set with the cause; the run goes on;
- the estimator raises: a warning set (cause "inference_error"); after
  `max_consecutive_errors` in a row the run ends with cause "inference_failed";
- a NaN/inf estimate: the guardrails and the haptic gates turn it into a warning;
- a stall (the estimator never returns): the haptic worker's watchdog retires the last
  command (teleop.realtime.watchdog).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Mapping

import numpy as np

from haptics.bands import Band, Gate
from haptics.command import HapticCommand, Mode
from haptics.mapper import HapticMapper
from perception.errors import ImageFormatError, NonFiniteFrame
from teleop.realtime.errors import InvalidRealtimeOption
from teleop.realtime.frame import CapturedFrame, CommandSet
from teleop.realtime.mailbox import Mailbox
from teleop.realtime.records import LatencyLog
from teleop.realtime.ring import FrameRing
from teleop.realtime.stages import EstimatorStage
from teleop.realtime.timebase import now_s
from teleop.realtime.worker import Worker, WorkerFault

__all__ = ["InferenceWorker", "frame_fault", "warning_set"]

FRAME_ERRORS = (ImageFormatError, NonFiniteFrame)
"""What preprocessing raises for a bad frame (warned, the run goes on); any other error,
a checkpoint's say, counts towards max_consecutive_errors like an inference error."""


def frame_fault(image: object, black_level: int = 8) -> str:
    """'' for a usable frame, else why not: 'black_frame' (uint8 max <= black_level, or a
    float frame whose max <= black_level / 255) or 'nonfinite_frame' (NaN/inf pixels)."""
    if not isinstance(image, np.ndarray) or image.size == 0:
        return ""  # shape and type problems are the preprocessing's to name
    if image.dtype.kind == "f":
        if not np.isfinite(image).all():
            return "nonfinite_frame"
        return "black_frame" if float(image.max()) <= black_level / 255.0 else ""
    return "black_frame" if int(image.max()) <= black_level else ""


def warning_set(
    mappers: Mapping[str, HapticMapper], frame: CapturedFrame | None, t_issued_s: float, cause: str
) -> CommandSet:
    """Warning commands (no magnitude, the warning pattern) for every side."""
    commands = {
        side: HapticCommand(
            0.0, Mode.WARNING, m.config.warning, t_issued_s, Band.UNKNOWN, Gate.INVALID, None
        )
        for side, m in mappers.items()
    }
    if frame is None:
        return CommandSet(commands, -1, math.nan, t_issued_s, cause)
    return CommandSet(commands, frame.index, frame.t_exposure_s, t_issued_s, cause)


class InferenceWorker(Worker):
    """Pops frames, infers on every Nth, maps to haptic commands, publishes the latest set."""

    failure_cause = "inference_failed"

    def __init__(
        self,
        ring: FrameRing[CapturedFrame],
        estimator: EstimatorStage,
        mappers: Mapping[str, HapticMapper],
        mailbox: Mailbox[CommandSet],
        stop: threading.Event,
        *,
        every_n: int = 10,
        max_consecutive_errors: int = 3,
        black_level: int = 8,
        log: LatencyLog | None = None,
        on_publish: Callable[[CapturedFrame, CommandSet], None] | None = None,
    ) -> None:
        super().__init__("inference", stop)
        if isinstance(every_n, bool) or not isinstance(every_n, int) or not 1 <= every_n <= 1000:
            raise InvalidRealtimeOption("infer every", every_n, "an integer in [1, 1000]")
        if (
            isinstance(max_consecutive_errors, bool)
            or not isinstance(max_consecutive_errors, int)
            or max_consecutive_errors < 1
        ):
            raise InvalidRealtimeOption(
                "max consecutive inference errors", max_consecutive_errors, "an integer >= 1"
            )
        missing = sorted(set(estimator.sides) - set(mappers))
        if missing:
            raise InvalidRealtimeOption("mappers", sorted(mappers), f"a mapper for {missing}")
        self.ring, self.estimator, self.mappers, self.mailbox = ring, estimator, mappers, mailbox
        self.every_n = every_n
        self.max_consecutive_errors = max_consecutive_errors
        self.black_level = black_level
        self.log = log if log is not None else LatencyLog()
        self.on_publish = on_publish
        self.next_due = 0
        self.inferred = 0
        self.skipped = 0
        self.faults: dict[str, int] = {}
        self.consecutive_errors = 0
        self.last_error = ""
        self.busy_s = 0.0

    def _count(self, cause: str) -> None:
        self.faults[cause] = self.faults.get(cause, 0) + 1

    def _select(self, frames: list[CapturedFrame]) -> CapturedFrame | None:
        due = [f for f in frames if f.index >= self.next_due]
        self.skipped += len(frames) - min(len(due), 1)
        if not due:
            return None
        frame = due[-1]
        self.next_due = (frame.index // self.every_n + 1) * self.every_n
        return frame

    def loop(self) -> None:
        while not self.stop.is_set():
            if not self.ring.wait(0.05):
                continue
            frame = self._select(self.ring.pop_all())
            if frame is not None and not self.stop.is_set():
                self.process(frame)

    def _warn(self, frame: CapturedFrame, cause: str) -> None:
        self._count(cause)
        self.mailbox.publish(warning_set(self.mappers, frame, now_s(), cause))

    def _error(self, exc: Exception, frame: CapturedFrame) -> None:
        detail = f"{type(exc).__name__}: {exc}".splitlines()[0][:300]
        self.consecutive_errors += 1
        self.last_error = detail
        self._warn(frame, "inference_error")
        if self.consecutive_errors >= self.max_consecutive_errors:
            raise WorkerFault(
                "inference_failed",
                f"{self.consecutive_errors} inference errors in a row; last: {detail}",
            ) from exc

    def process(self, frame: CapturedFrame) -> None:
        """Estimate one frame and publish its command set (or a warning set)."""
        t_popped = now_s()
        fault = frame_fault(frame.image, self.black_level)
        if fault:
            self._warn(frame, fault)
            return
        try:
            prepared = self.estimator.preprocess(frame)
        except FRAME_ERRORS:  # the preprocessing rejected the frame itself
            self._warn(frame, "bad_frame")
            return
        except Exception as exc:
            self._error(exc, frame)
            return
        t_pre = now_s()
        try:
            estimates = self.estimator.infer(prepared, frame)
        except Exception as exc:
            self._error(exc, frame)
            return
        t_net = now_s()
        self.consecutive_errors = 0
        commands = {}
        for side, estimate in estimates.items():
            if not (math.isfinite(estimate.force_n) and math.isfinite(estimate.sigma_n)):
                self._count("nonfinite_estimate")
            commands[side] = self.mappers[side].update(estimate, t_net)
        t_issued = now_s()
        commands = {s: c._replace(t_issued_s=t_issued) for s, c in commands.items()}
        published = CommandSet(
            commands, frame.index, frame.t_exposure_s, t_issued, estimates=estimates
        )
        self.mailbox.publish(published)
        self.log.add(
            frame.index, frame.t_exposure_s, frame.t_ready_s, t_popped, t_pre, t_net, t_issued
        )
        self.inferred += 1
        self.busy_s += t_issued - t_popped
        if self.on_publish is not None:
            self.on_publish(frame, published)
