"""Stand-in stages: the real-time runtime without MuJoCo, GL or a network.

Used by the fault-injection tests and by `silsim bench latency --fake` (the runtime's own
overhead on this machine). Each fake has hooks to inject one fault: a slow or failing
physics step, a renderer that stalls or yields black/NaN frames, an estimator that stalls,
raises or returns NaN. Their work takes microseconds, so what a test checks is semantics
(counts, order, which cue was rendered), not speed.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from haptics.command import ForceSample
from teleop.realtime.frame import CapturedFrame

__all__ = ["FakeEstimator", "FakeRenderer", "FakeSim", "FakeSimError"]


class FakeSimError(RuntimeError):
    """The failure FakeSim injects."""


class FakeSim:
    """A 5 ms 'physics' whose state is just a step count; frames at 60 FPS of sim time.

    step_cost_s: wall time each step sleeps [s] (> dt_s: it cannot keep up). fail_at_step:
    raise FakeSimError on reaching that step. force_n(t): the true force per side [N].
    """

    def __init__(
        self,
        *,
        dt_s: float = 0.005,
        frame_rate_hz: float = 60.0,
        control_every: int = 2,
        step_cost_s: float = 0.0,
        fail_at_step: int | None = None,
        sides: tuple[str, ...] = ("left",),
        force_n: Callable[[float], float] = lambda t: 1.0 + math.sin(t),
    ) -> None:
        self._dt = dt_s
        self.frame_rate_hz = frame_rate_hz
        self.control_every = control_every
        self.step_cost_s = step_cost_s
        self.fail_at_step = fail_at_step
        self.sides = sides
        self.force_n = force_n
        self.steps = 0
        self.controls = 0
        self.fills = 0

    @property
    def dt_s(self) -> float:
        return self._dt

    @property
    def time_s(self) -> float:
        return self.steps * self._dt

    def _step_of_frame(self, k: int) -> int:
        return math.ceil(k / (self.frame_rate_hz * self._dt) - 1e-9)

    def frame_index(self) -> int | None:
        k = math.floor(self.steps * self.frame_rate_hz * self._dt + 1e-9)
        return k if self._step_of_frame(k) == self.steps else None

    def steps_until_event(self) -> int:
        return self.control_every - self.steps % self.control_every

    def advance(self, n: int, on_frame: Callable[[int], None]) -> None:
        for _ in range(n):
            if self.steps % self.control_every == 0:
                self.controls += 1
            if self.step_cost_s:
                time.sleep(self.step_cost_s)
            self.steps += 1
            if self.fail_at_step is not None and self.steps >= self.fail_at_step:
                raise FakeSimError(f"injected physics failure at step {self.steps}")
            k = self.frame_index()
            if k is not None:
                on_frame(k)

    def fill(self, buffer: Any) -> Mapping[str, Any]:
        self.fills += 1
        buffer["t_s"] = self.time_s
        return {"force_n": {s: self.force_n(self.time_s) for s in self.sides}}


class FakeRenderer:
    """Renders a small flat-grey image; frames can be black, NaN, or held back.

    black / nonfinite: sets of frame numbers (by render order, 0-based) drawn black / as a
    float image with a NaN. hold: a predicate on the render count; while it holds, render
    waits on `release` (capture falling behind). The render count is `rendered`.
    """

    def __init__(
        self,
        size_px: int = 8,
        *,
        black: set[int] | None = None,
        nonfinite: set[int] | None = None,
        hold: Callable[[int], bool] | None = None,
    ) -> None:
        self.size_px = size_px
        self.black = black or set()
        self.nonfinite = nonfinite or set()
        self.hold = hold
        self.release = threading.Event()
        self.rendered = 0
        self.opened_on: int | None = None
        self.closed = False

    def new_buffer(self) -> dict[str, float]:
        return {}

    def open(self) -> None:
        self.opened_on = threading.get_ident()

    def render(self, buffer: Any) -> np.ndarray:
        k = self.rendered
        if self.hold is not None and self.hold(k):
            self.release.wait(30.0)
        self.rendered += 1
        if k in self.nonfinite:
            img = np.full((self.size_px, self.size_px, 3), 0.5, dtype=np.float32)
            img[0, 0, 0] = np.nan
            return img
        value = 0 if k in self.black else 120
        return np.full((self.size_px, self.size_px, 3), value, dtype=np.uint8)

    def close(self) -> None:
        self.closed = True


class FakeEstimator:
    """Reads the true force from the frame's truth. Hooks, each a predicate on the frame
    index: stall (wait on `release`), fail (raise RuntimeError), nan (return NaN)."""

    def __init__(
        self,
        sides: tuple[str, ...] = ("left",),
        *,
        sigma_n: float = 0.05,
        stall: Callable[[int], bool] | None = None,
        fail: Callable[[int], bool] | None = None,
        nan: Callable[[int], bool] | None = None,
    ) -> None:
        self._sides = sides
        self.sigma_n = sigma_n
        self.stall, self.fail, self.nan = stall, fail, nan
        self.release = threading.Event()
        self.stalled = threading.Event()
        self.seen: list[int] = []

    @property
    def sides(self) -> tuple[str, ...]:
        return self._sides

    def preprocess(self, frame: CapturedFrame) -> Any:
        return frame.image

    def infer(self, prepared: Any, frame: CapturedFrame) -> Mapping[str, ForceSample]:
        k = frame.index
        self.seen.append(k)
        if self.stall is not None and self.stall(k):
            self.stalled.set()
            self.release.wait(30.0)
        if self.fail is not None and self.fail(k):
            raise RuntimeError(f"injected inference failure at frame {k}")
        forces = frame.truth.get("force_n", {}) if frame.truth else {}
        out = {}
        for s in self._sides:
            f = math.nan if self.nan is not None and self.nan(k) else float(forces.get(s, 0.0))
            out[s] = ForceSample(f, self.sigma_n, frame.t_exposure_s)
        return out


def main(argv: list[str] | None = None) -> int:
    """Run the runtime on the fakes (`python -m teleop.realtime.fakes --seconds S`): one JSON
    summary on stdout, events on stderr. Used by the Ctrl-C test."""
    import argparse
    import json

    from haptics.mapper import HapticMapper
    from haptics.omega7 import VirtualOmega7
    from teleop.realtime.events import EventLog
    from teleop.realtime.runner import RealtimeRunner

    parser = argparse.ArgumentParser(prog="python -m teleop.realtime.fakes")
    parser.add_argument("--seconds", type=float, default=60.0, help="wall seconds [s]")
    parser.add_argument("--stall", action="store_true", help="stall inference from frame 20")
    args = parser.parse_args(argv)
    estimator = FakeEstimator(stall=(lambda k: k >= 20) if args.stall else None)
    runner = RealtimeRunner(
        FakeSim(),
        FakeRenderer(),
        estimator,
        {"left": HapticMapper()},
        {"left": VirtualOmega7()},
        events=EventLog.to_stderr(),
    )
    result = runner.run(wall_s=args.seconds)
    print(json.dumps(result.to_json()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
